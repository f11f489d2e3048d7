/* hbench.h: the hydraulic bench: the loader circuit alone, driven by the thesis' throttle and
 * spool inputs (§4) with a prescribed lift-cylinder motion that ends held at the end of the
 * stroke.  Used by the circuit tests, tools/bench_circuit and `bhlsim bench-hydraulics`. */
#ifndef BHL_HYDRAULICS_HBENCH_H
#define BHL_HYDRAULICS_HBENCH_H

#include "bhl/hydraulics.h"

#define BHL_HBENCH_MAX_POINTS 16

/* a piecewise-linear input, held after its last point */
typedef struct bhl_pwl {
    int n;
    double t[BHL_HBENCH_MAX_POINTS], v[BHL_HBENCH_MAX_POINTS];
} bhl_pwl;

double bhl_pwl_eval(const bhl_pwl *f, double t);

typedef struct bhl_hbench_opts {
    double duration;        /* s */
    double step;            /* exchange step, s */
    bhl_pwl throttle;       /* 0..1 */
    bhl_pwl spool_lift;     /* m */
    double x0;              /* initial lift extension, m */
    double t_move;          /* the piston starts moving, s */
    double t_accel;         /* time to reach v_max, s */
    double v_max;           /* extension rate, m/s; the piston stops at the end of the stroke */
    double p_head0, p_rod0; /* initial trapped lift chamber pressures, Pa */
    bhl_solver_opts solver;
} bhl_hbench_opts;

/* the thesis' inputs (§4: throttle 0 until 0.7 s, ramp to 1 at 2.0 s; lift spool 0 until 3 s,
 * ramp to 8.73 mm at 5 s) and a motion from 47 mm at 3.5 s, for a 10 s run at 1 ms */
bhl_hbench_opts bhl_hbench_default(const bhl_model *m);

typedef struct bhl_hbench_sample {
    double t, throttle, spool_lift, x_lift, v_lift;
    const bhl_circuit_output *out;
    const bhl_circuit *circuit;
} bhl_hbench_sample;

typedef void (*bhl_hbench_fn)(const bhl_hbench_sample *s, void *user);

/* run it; the callback sees every exchange step (and t = 0).  BHL_OK or the circuit's error
 * (message in err). */
int bhl_hbench_run(const bhl_model *m, const bhl_hbench_opts *o, bhl_hbench_fn fn, void *user,
                   char *err, size_t errlen);

#endif
