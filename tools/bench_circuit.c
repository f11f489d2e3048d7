/* bench_circuit: the hydraulic circuit alone through the thesis' 10 s inputs with a prescribed
 * lift motion; prints us per exchange step (median of runs) and the real-time factor.
 *
 *   bench_circuit [--machine FILE] [--runs N] [--csv FILE]
 */
#include "bhl/hydraulics.h"
#include "common/util.h"
#include "hydraulics/hbench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct dump {
    FILE *csv;
    int every;
    long k;
} dump;

static void sample(const bhl_hbench_sample *s, void *user)
{
    dump *d = user;
    if (!d->csv || (d->k++ % d->every) != 0) return;
    const bhl_circuit_output *o = s->out;
    fprintf(d->csv, "%.4f,%.4f,%.3f,%.2f,%.1f,%.2f,%.2f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f\n", s->t,
            s->throttle, s->spool_lift * 1e3, s->x_lift * 1e3, o->engine_speed * 30 / M_PI,
            o->engine_torque, o->p[BHL_N_PUMP] / 1e5, o->p[BHL_N_INLET] / 1e5,
            o->p[BHL_N_LIFT_HEAD] / 1e5, o->p[BHL_N_LIFT_ROD] / 1e5, o->p[BHL_N_CARRY] / 1e5,
            o->pump_flow * 60000, o->relief_flow * 60000);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    const char *machine = "assets/machines/hmk102b.json", *csv = NULL;
    int runs = 5;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--machine") && i + 1 < argc)
            machine = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
            csv = argv[++i];
        else {
            fprintf(stderr, "usage: bench_circuit [--machine FILE] [--runs N] [--csv FILE]\n");
            return 2;
        }
    }
    if (runs < 1 || runs > 1000) runs = 5;
    char err[512];
    bhl_model *m = bhl_model_load(machine, err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    bhl_hbench_opts o = bhl_hbench_default(m);
    long steps = lround(o.duration / o.step);
    double times[1000];
    for (int r = 0; r < runs; r++) {
        dump d = {NULL, 10, 0};
        if (csv && r == 0) {
            d.csv = fopen(csv, "w");
            if (d.csv)
                fprintf(d.csv, "t_s,throttle,spool_mm,x_mm,engine_rpm,engine_Nm,pump_bar,"
                               "inlet_bar,head_bar,rod_bar,carry_bar,pump_lpm,relief_lpm\n");
        }
        double t0 = bhl_now();
        int rc = bhl_hbench_run(m, &o, sample, &d, err, sizeof err);
        times[r] = bhl_now() - t0;
        if (d.csv) fclose(d.csv);
        if (rc != BHL_OK) {
            fprintf(stderr, "bench_circuit: %s\n", err);
            bhl_model_free(m);
            return 3;
        }
    }
    qsort(times, (size_t)runs, sizeof times[0], cmp);
    double med = times[runs / 2];
    printf("circuit: %ld exchange steps of %.3g ms, %d runs\n", steps, o.step * 1e3, runs);
    printf("  median wall time %.4f s (min %.4f, max %.4f)\n", med, times[0], times[runs - 1]);
    printf("  %.2f us per exchange step, real-time factor %.1f x\n", med / steps * 1e6,
           o.duration / med);
    bhl_model_free(m);
    return 0;
}
