/* bench_mech: the ODE mechanism alone on the real machine; prints us per mechanism step (median
 * of the runs; wall time, and the thread's CPU time, which a shared machine's other load
 * disturbs less) and the real-time factor.  Each run: a fresh mechanism at the initial position
 * with a payload, friction and end stops on, driven by the holding forces of the statics plus
 * swings that take both cylinders through their strokes and into their stops.  --substeps N
 * takes N contact sub-steps near the stops (the co-simulation's default is 16; default here 1,
 * the mechanism's own default, as in the figures of docs/mechanism-ode.md).
 *
 *   bench_mech [--machine FILE] [--runs N] [--steps N] [--step S] [--payload KG]
 *              [--substeps N]
 */
#include "bhl/bhl.h"
#include "bhl/kin.h"
#include "bhl/mech.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv)
{
    const char *machine = "assets/machines/hmk102b.json";
    int runs = 7;
    long steps = 10000;
    double h = 1e-3, payload = 1000; /* s, kg */
    int substeps = 1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--machine") && i + 1 < argc)
            machine = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--steps") && i + 1 < argc)
            steps = atol(argv[++i]);
        else if (!strcmp(argv[i], "--step") && i + 1 < argc)
            h = atof(argv[++i]);
        else if (!strcmp(argv[i], "--payload") && i + 1 < argc)
            payload = atof(argv[++i]);
        else if (!strcmp(argv[i], "--substeps") && i + 1 < argc)
            substeps = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: bench_mech [--machine FILE] [--runs N] [--steps N] "
                            "[--step S] [--payload KG] [--substeps N]\n");
            return 2;
        }
    }
    if (runs < 1 || runs > 1000 || steps < 1 || !(h > 0) || substeps < 0) {
        fprintf(stderr, "bench_mech: bad --runs, --steps, --step or --substeps\n");
        return 2;
    }
    char err[BHL_ERRLEN];
    bhl_model *m = bhl_model_load(machine, err, sizeof err);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return 2;
    }
    /* holding forces at the initial position (free-body statics) */
    bhl_pose p[BHL_MAX_BODIES];
    bhl_kin_initial(m, p);
    bhl_statics st;
    if (bhl_kin_statics(m, p, payload, &st, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        bhl_model_free(m);
        return 2;
    }
    double *us = calloc((size_t)runs, sizeof *us), *cpu = calloc((size_t)runs, sizeof *cpu);
    int contact = 0;
    bhl_mech_opts opts = bhl_mech_default_opts();
    opts.contact_substeps = substeps;
    for (int r = 0; r < runs; r++) {
        bhl_mech *mc =
            bhl_mech_create(m, m->mech.lift.initial_extension, m->mech.bucket.initial_extension,
                            payload, h, &opts, err, sizeof err);
        if (!mc) {
            fprintf(stderr, "%s\n", err);
            free(us);
            free(cpu);
            bhl_model_free(m);
            return 2;
        }
        double t0 = now_s(CLOCK_MONOTONIC), c0 = now_s(CLOCK_THREAD_CPUTIME_ID);
        for (long n = 0; n < steps; n++) {
            double t = n * h;
            bhl_mech_input in = {.f_lift = st.f_lift * (1 + 0.25 * sin(1.1 * t)),
                                 .f_bucket = st.f_bucket + 8000 * sin(1.7 * t),
                                 .p_lift = {80e5, 5e5},
                                 .p_bucket = {40e5, 20e5}};
            if (bhl_mech_step(mc, &in) != BHL_OK) {
                fprintf(stderr, "bench_mech: step %ld failed\n", n);
                break;
            }
            contact |= bhl_mech_out(mc)->stop_contact;
        }
        us[r] = (now_s(CLOCK_MONOTONIC) - t0) / steps * 1e6;
        cpu[r] = (now_s(CLOCK_THREAD_CPUTIME_ID) - c0) / steps * 1e6;
        bhl_mech_destroy(mc);
        printf("run %d: %.2f us/step (CPU %.2f)\n", r + 1, us[r], cpu[r]);
    }
    qsort(us, (size_t)runs, sizeof *us, cmp);
    qsort(cpu, (size_t)runs, sizeof *cpu, cmp);
    double med = us[runs / 2];
    printf("bench_mech: %s, %d bodies, %d joints, h = %.2f ms, %ld steps x %d runs, payload %.0f "
           "kg, contact sub-steps %d, stop contacts 0x%x\n",
           m->name, m->mech.n_bodies, m->mech.n_joints, h * 1e3, steps, runs, payload, substeps,
           contact);
    printf("bench_mech: median %.2f us/step (min %.2f, max %.2f), %.0fx real time; CPU median "
           "%.2f us/step (min %.2f)\n",
           med, us[0], us[runs - 1], h * 1e6 / med, cpu[runs / 2], cpu[0]);
    free(us);
    free(cpu);
    bhl_model_free(m);
    return 0;
}
