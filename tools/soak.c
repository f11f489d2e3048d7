/* soak: bhlsim serve under random valid and invalid input for a long time (default 10 min);
 * reports the server's resident memory over time (growth after the first minute must stay
 * under 1 MB) and its step statistics (overruns, jitter) from server.json.
 *
 *   soak [--bhlsim PATH] [--duration S] [--port P] [--out DIR] [--rt PRIO] [--spin-us US]
 *
 * --rt and --spin-us are passed to the server as --rt-priority and --spin-us (the settings
 * docs/training.md recommends for a training simulator).
 *
 * Exit status: 0 memory flat, 1 memory grew, 2 usage, 4 could not run. */
#include "bhl/net.h"
#include "common/util.h"

#include <signal.h>
#include <spawn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

/* resident set of a process, kB (-1: gone) */
static long rss_kb(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%ld/status", (long)pid);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    long kb = -1;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "VmRSS:", 6)) kb = strtol(line + 6, NULL, 10);
    fclose(f);
    return kb;
}

/* a deterministic pseudo-random sequence (xorshift64*) */
static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint64_t next_u64(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}
static double uniform(double lo, double hi)
{
    return lo + (hi - lo) * (double)(next_u64() >> 11) / 9007199254740992.0;
}

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (long)s) * 1e9)};
    nanosleep(&ts, NULL);
}

/* a number from server.json ("key": value), -1 when absent */
static double json_number(const char *text, const char *key)
{
    char pat[128];
    snprintf(pat, sizeof pat, "\"%s\": ", key);
    const char *p = strstr(text, pat);
    return p ? strtod(p + strlen(pat), NULL) : -1;
}

int main(int argc, char **argv)
{
    const char *bhlsim = "build/bhlsim", *out = "out/soak";
    double duration = 600;
    int port = 7771, rt = 0, spin_us = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--bhlsim") && i + 1 < argc)
            bhlsim = argv[++i];
        else if (!strcmp(argv[i], "--duration") && i + 1 < argc)
            duration = atof(argv[++i]);
        else if (!strcmp(argv[i], "--port") && i + 1 < argc)
            port = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--out") && i + 1 < argc)
            out = argv[++i];
        else if (!strcmp(argv[i], "--rt") && i + 1 < argc)
            rt = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--spin-us") && i + 1 < argc)
            spin_us = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: soak [--bhlsim PATH] [--duration S] [--port P] [--out DIR] "
                            "[--rt PRIO] [--spin-us US]\n");
            return 2;
        }
    }
    if (duration < 70) duration = 70;
    char ports[16];
    snprintf(ports, sizeof ports, "%d", port);
    char rec[1100];
    snprintf(rec, sizeof rec, "%s.rec", out);
    char rts[16], spins[16];
    snprintf(rts, sizeof rts, "%d", rt < 0 ? 0 : rt > 99 ? 99 : rt);
    snprintf(spins, sizeof spins, "%d", spin_us < 0 ? 0 : spin_us > 900 ? 900 : spin_us);
    char *sargv[] = {(char *)bhlsim, "serve", "--port",        ports, "--out",     (char *)out,
                     "--record",     rec,     "--rt-priority", rts,   "--spin-us", spins,
                     "--quiet",      NULL};
    pid_t pid;
    if (posix_spawn(&pid, bhlsim, NULL, NULL, sargv, environ) != 0) {
        perror(bhlsim);
        return 4;
    }
    sleep_s(0.5);
    char err[512];
    bhl_client *c = bhl_client_open("127.0.0.1", port, err, sizeof err);
    if (!c) {
        fprintf(stderr, "soak: %s\n", err);
        kill(pid, SIGTERM);
        return 4;
    }
    printf("soak: bhlsim serve (pid %ld) for %.0f s, random valid and invalid input at ~200 Hz\n",
           (long)pid, duration);
    double t0 = bhl_now(), next_report = 10, lift = 0, bucket = 0, thr = 0.5;
    long rss_1min = -1, rss_max = 0, rss = 0;
    unsigned long valid = 0, invalid = 0;
    uint8_t junk[1500];
    while (bhl_now() - t0 < duration) {
        double r = uniform(0, 1);
        if (r < 0.7) {
            /* a wandering operator: levers drift, buttons now and then */
            lift = lift + uniform(-0.1, 0.1);
            bucket = bucket + uniform(-0.1, 0.1);
            thr = thr + uniform(-0.05, 0.05);
            lift = lift > 1 ? 1 : lift < -1 ? -1 : lift;
            bucket = bucket > 1 ? 1 : bucket < -1 ? -1 : bucket;
            thr = thr > 1 ? 1 : thr < 0 ? 0 : thr;
            uint32_t b = uniform(0, 1) < 0.002 ? BHL_BTN_RESET : 0;
            bhl_client_send(c, lift, bucket, thr, b);
            valid++;
        } else if (r < 0.9) {
            /* a corrupted valid datagram */
            bhl_input_msg in;
            memset(&in, 0, sizeof in);
            in.client_id = bhl_client_id(c);
            in.lift = lift;
            in.throttle = thr;
            uint8_t zero[BHL_NET_KEY_SIZE] = {0}, k[BHL_NET_KEY_SIZE];
            bhl_client_status cs;
            bhl_client_status_get(c, &cs);
            in.challenge = cs.challenge;
            bhl_net_derive_key(zero, BHL_NET_C2S, in.client_id, in.challenge, k);
            size_t n = bhl_net_encode_input(&in, k, junk);
            junk[next_u64() % n] ^= (uint8_t)(1u << (next_u64() % 8));
            bhl_client_send_raw(c, junk, n - (next_u64() % 3));
            invalid++;
        } else {
            /* noise of any length */
            size_t n = next_u64() % sizeof junk;
            for (size_t k = 0; k < n; k++) junk[k] = (uint8_t)next_u64();
            bhl_client_send_raw(c, junk, n);
            invalid++;
        }
        bhl_state_msg st;
        while (bhl_client_recv(c, &st, 0) == 1) {
        }
        sleep_s(0.005);
        double t = bhl_now() - t0;
        if (t >= next_report) {
            rss = rss_kb(pid);
            if (rss < 0) {
                fprintf(stderr, "soak: the server is gone at t = %.0f s\n", t);
                bhl_client_close(c);
                return 4;
            }
            if (rss_1min < 0 && t >= 60) rss_1min = rss;
            if (rss > rss_max) rss_max = rss;
            printf("  t = %4.0f s  rss %6ld kB  sent %lu valid, %lu invalid\n", t, rss, valid,
                   invalid);
            fflush(stdout);
            next_report += 10;
        }
    }
    bhl_client_close(c);
    kill(pid, SIGTERM);
    int st;
    waitpid(pid, &st, 0);
    char path[1100];
    snprintf(path, sizeof path, "%s/server.json", out);
    FILE *f = fopen(path, "r");
    static char text[1 << 20];
    size_t n = f ? fread(text, 1, sizeof text - 1, f) : 0;
    if (f) fclose(f);
    text[n] = '\0';
    long growth = rss_max - rss_1min;
    printf("soak: rss %ld kB after 1 min, %ld kB max: growth %ld kB (limit 1024 kB) -> %s\n",
           rss_1min, rss_max, growth, growth < 1024 ? "flat" : "GREW");
    const char *jit = strstr(text, "\"jitter\"");
    const char *work = strstr(text, "\"work\"");
    printf("soak: server exited %d; overruns %.4f %% of steps, jitter p99 %.3f ms, step work "
           "p50 / p99 %.3f / %.3f ms (%s)\n",
           WIFEXITED(st) ? WEXITSTATUS(st) : -1, json_number(text, "overrun_percent"),
           jit ? json_number(jit, "p99_ms") : -1, work ? json_number(work, "p50_ms") : -1,
           work ? json_number(work, "p99_ms") : -1, path);
    return growth < 1024 ? 0 : 1;
}
