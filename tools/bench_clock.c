/* bench_clock: how often this machine takes the CPU away from a real-time thread.  A thread
 * at SCHED_FIFO (when granted; otherwise normal scheduling, said in the output) reads
 * CLOCK_MONOTONIC in a tight loop for the duration and counts the gaps between two reads:
 * time in which it did not run (hypervisor steal, interrupts, SMIs).  A gap longer than the
 * server's step makes that step late whatever the step costs, so the share of 1 ms periods
 * that hold a gap > 1 ms is the floor under `bhlsim serve`'s overrun figure on this machine
 * (tools/bench prints it beside bench_serve's).
 *
 *   bench_clock [--duration S] [--rt PRIO] [--step-ms MS] [--json FILE]
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static long long now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1000000000LL + t.tv_nsec;
}

int main(int argc, char **argv)
{
    double duration = 20, step_ms = 1;
    int rt = 50;
    const char *json = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--duration") && i + 1 < argc)
            duration = atof(argv[++i]);
        else if (!strcmp(argv[i], "--rt") && i + 1 < argc)
            rt = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--step-ms") && i + 1 < argc)
            step_ms = atof(argv[++i]);
        else if (!strcmp(argv[i], "--json") && i + 1 < argc)
            json = argv[++i];
        else {
            fprintf(stderr, "usage: bench_clock [--duration S] [--rt PRIO] [--step-ms MS] "
                            "[--json FILE]\n");
            return 2;
        }
    }
    if (!(duration > 0 && duration <= 3600) || !(step_ms > 0) || rt < 0 || rt > 99) {
        fprintf(stderr, "bench_clock: --duration 0..3600 s, --step-ms > 0, --rt 0..99\n");
        return 2;
    }
    char sched[128] = "normal scheduling";
    if (rt > 0) {
        struct sched_param sp = {.sched_priority = rt};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
            snprintf(sched, sizeof sched, "SCHED_FIFO %d", rt);
        else
            snprintf(sched, sizeof sched, "normal scheduling (SCHED_FIFO %d refused: %s)", rt,
                     strerror(errno));
    }
    const long long step = (long long)(step_ms * 1e6);
    long long t0 = now_ns(), last = t0, end = t0 + (long long)(duration * 1e9), worst = 0;
    long long lost = 0; /* ns not run in gaps > 0.1 ms */
    long g01 = 0, g05 = 0, gstep = 0;
    for (;;) {
        long long t = now_ns(), d = t - last;
        last = t;
        if (t > end) break;
        if (d > 100000) g01++, lost += d;
        if (d > 500000) g05++;
        if (d > step) gstep++;
        if (d > worst) worst = d;
    }
    double periods = duration * 1e3 / step_ms, floor_pct = 100.0 * (double)gstep / periods;
    printf("bench_clock: %.0f s spinning, %s\n", duration, sched);
    printf("  gaps > 0.1 ms %ld, > 0.5 ms %ld, > %.2g ms %ld; longest %.3f ms; %.3f %% of the "
           "time not run\n",
           g01, g05, step_ms, gstep, worst / 1e6, 100.0 * (double)lost / (duration * 1e9));
    printf("  overrun floor: %.4f %% of %.2g ms steps (a gap longer than the step)\n", floor_pct,
           step_ms);
    if (json) {
        char tmp[1100];
        snprintf(tmp, sizeof tmp, "%s.tmp", json);
        FILE *f = fopen(tmp, "w");
        int bad = !f;
        if (f) {
            bad |= fprintf(f,
                           "{\"duration_s\": %g, \"scheduling\": \"%s\", \"gaps_over_0_1ms\": "
                           "%ld, \"gaps_over_0_5ms\": %ld, \"gaps_over_step\": %ld, "
                           "\"longest_ms\": %.3f, \"overrun_floor_percent\": %.4f}\n",
                           duration, strncmp(sched, "SCHED", 5) ? "normal" : sched, g01, g05,
                           gstep, worst / 1e6, floor_pct) < 0;
            bad |= fclose(f) != 0;
        }
        if (bad || rename(tmp, json) != 0) {
            fprintf(stderr, "bench_clock: %s: cannot write: %s\n", json, strerror(errno));
            remove(tmp);
            return 4;
        }
    }
    return 0;
}
