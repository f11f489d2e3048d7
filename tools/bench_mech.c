/* bench_mech: the ODE mechanism alone on the real machine; prints us per mechanism step (median
 * of the runs) and the real-time factor.  Each run: a fresh mechanism at the initial position
 * with a payload, friction and end stops on, driven by the holding forces of the statics plus
 * swings that take both cylinders through their strokes and into their stops.
 *
 *   bench_mech [--machine FILE] [--runs N] [--steps N] [--step S] [--payload KG]
 */
#include "bhl/bhl.h"
#include "bhl/kin.h"
#include "bhl/mech.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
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
        else {
            fprintf(stderr, "usage: bench_mech [--machine FILE] [--runs N] [--steps N] "
                            "[--step S] [--payload KG]\n");
            return 2;
        }
    }
    if (runs < 1 || runs > 1000 || steps < 1 || !(h > 0)) {
        fprintf(stderr, "bench_mech: bad --runs, --steps or --step\n");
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
    double *us = calloc((size_t)runs, sizeof *us);
    int contact = 0;
    for (int r = 0; r < runs; r++) {
        bhl_mech *mc =
            bhl_mech_create(m, m->mech.lift.initial_extension, m->mech.bucket.initial_extension,
                            payload, h, NULL, err, sizeof err);
        if (!mc) {
            fprintf(stderr, "%s\n", err);
            free(us);
            bhl_model_free(m);
            return 2;
        }
        double t0 = now_s();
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
        us[r] = (now_s() - t0) / steps * 1e6;
        bhl_mech_destroy(mc);
        printf("run %d: %.2f us/step\n", r + 1, us[r]);
    }
    qsort(us, (size_t)runs, sizeof *us, cmp);
    double med = us[runs / 2];
    printf("bench_mech: %s, %d bodies, %d joints, h = %.2f ms, %ld steps x %d runs, payload %.0f "
           "kg, stop contacts 0x%x\n",
           m->name, m->mech.n_bodies, m->mech.n_joints, h * 1e3, steps, runs, payload, contact);
    printf("bench_mech: median %.2f us/step (min %.2f, max %.2f), %.0fx real time\n", med, us[0],
           us[runs - 1], h * 1e6 / med);
    free(us);
    bhl_model_free(m);
    return 0;
}
