/* hbench.c: the hydraulic bench (circuit alone, prescribed cylinder motion) */
#include "hydraulics/hbench.h"

#include "common/bhl_assert.h"

#include <math.h>
#include <stdio.h>

double bhl_pwl_eval(const bhl_pwl *f, double t)
{
    BHL_ASSERT(f);
    if (f->n <= 0) return 0.0;
    if (t <= f->t[0]) return f->v[0];
    for (int i = 1; i < f->n; i++) {
        if (t <= f->t[i]) {
            double dt = f->t[i] - f->t[i - 1];
            if (dt <= 0) return f->v[i];
            return f->v[i - 1] + (f->v[i] - f->v[i - 1]) * (t - f->t[i - 1]) / dt;
        }
    }
    return f->v[f->n - 1];
}

static bhl_pwl pwl4(double t0, double v0, double t1, double v1, double t2, double v2, double t3,
                    double v3)
{
    bhl_pwl f = {4, {t0, t1, t2, t3}, {v0, v1, v2, v3}};
    return f;
}

bhl_hbench_opts bhl_hbench_default(const bhl_model *m)
{
    BHL_ASSERT(m);
    bhl_hbench_opts o;
    o.duration = 10.0;
    o.step = 1e-3;
    /* thesis §4 inputs (both experiments) */
    o.throttle = pwl4(0, 0, 0.7, 0, 2.0, 1, 10, 1);
    o.spool_lift = pwl4(0, 0, 3.0, 0, 5.0, m->hyd.spool_stroke, 10, m->hyd.spool_stroke);
    /* prescribed motion: starts at 3.5 s (thesis: piston starts ~3.5 s), reaches ~120 l/min of
     * head flow in 1 s, then runs to the end of the stroke and is held there */
    o.x0 = 0.047;
    o.t_move = 3.5;
    o.t_accel = 1.0;
    o.v_max = 0.16;
    o.p_head0 = 40e5;
    o.p_rod0 = 0.0;
    o.solver = bhl_solver_default();
    return o;
}

/* prescribed extension and rate at time t */
static void motion(const bhl_hbench_opts *o, double stroke, double t, double *x, double *v)
{
    double tau = t - o->t_move;
    double xs, vs;
    if (tau <= 0) {
        xs = 0;
        vs = 0;
    } else if (tau < o->t_accel) {
        vs = o->v_max * tau / o->t_accel;
        xs = 0.5 * o->v_max * tau * tau / o->t_accel;
    } else {
        vs = o->v_max;
        xs = 0.5 * o->v_max * o->t_accel + o->v_max * (tau - o->t_accel);
    }
    *x = o->x0 + xs;
    *v = vs;
    if (*x >= stroke) {
        *x = stroke;
        *v = 0;
    }
}

int bhl_hbench_run(const bhl_model *m, const bhl_hbench_opts *o, bhl_hbench_fn fn, void *user,
                   char *err, size_t errlen)
{
    BHL_ASSERT(m && o && fn);
    double stroke = m->hyd.lift.stroke;
    bhl_circuit_init init = {0};
    init.x_lift = o->x0;
    init.x_bucket = 0.0;
    init.p_lift_head = o->p_head0;
    init.p_lift_rod = o->p_rod0;
    bhl_circuit *c = bhl_circuit_create(m, &init, &o->solver, err, errlen);
    if (!c) return BHL_EINVAL;
    long n = lround(o->duration / o->step);
    bhl_circuit_input u0 = {0}, u1 = {0};
    u0.x_lift = o->x0;
    bhl_hbench_sample s = {0};
    s.out = bhl_circuit_out(c);
    s.circuit = c;
    s.x_lift = o->x0;
    if (fn) fn(&s, user);
    int rc = BHL_OK;
    for (long k = 0; k < n; k++) {
        double t0 = k * o->step, t1 = (k + 1) * o->step;
        u0.throttle = bhl_pwl_eval(&o->throttle, t0);
        u0.spool_lift = bhl_pwl_eval(&o->spool_lift, t0);
        motion(o, stroke, t0, &u0.x_lift, &u0.v_lift);
        /* the rate over the step is the chord of the prescribed path */
        double x1, v1;
        motion(o, stroke, t1, &x1, &v1);
        u0.v_lift = (x1 - u0.x_lift) / o->step;
        u1 = u0;
        u1.throttle = bhl_pwl_eval(&o->throttle, t1);
        u1.spool_lift = bhl_pwl_eval(&o->spool_lift, t1);
        rc = bhl_circuit_advance(c, &u0, &u1, o->step);
        if (rc != BHL_OK) {
            snprintf(err, errlen, "%s", bhl_circuit_error(c));
            break;
        }
        s.t = t1;
        s.throttle = u1.throttle;
        s.spool_lift = u1.spool_lift;
        s.x_lift = x1;
        s.v_lift = u0.v_lift;
        if (fn) fn(&s, user);
    }
    bhl_circuit_destroy(c);
    return rc;
}
