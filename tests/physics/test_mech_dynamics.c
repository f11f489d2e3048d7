/* test_mech_dynamics: the synthetic mini loader in motion, against its closed-form
 * kinematics (mech_synth.c) and conservation of energy.
 *  - energy: frictionless, stops off, prescribed cylinder forces: the cylinders' work
 *    sum F (x_{n+1} - x_n) equals the change of potential + kinetic energy within 1 %, at
 *    h = 2, 1, 0.5 ms, and the end state converges (first order) with h;
 *  - two degrees of freedom: the bucket cylinder locked by stiction, the lift cylinder moves
 *    the linkage along the one-dimensional path of the kinematics (every body's pose equals
 *    the closed-form position at the current extensions);
 *  - loop closure: the two bodies' copies of every pin stay together (< 0.1 mm) over 10 s of
 *    forced motion with friction and stops, and the motion stays exactly planar (z, v_z, the
 *    quaternion's x and y, omega_x, omega_y exactly 0; the boom has a non-zero Ixz). */
#include "bhl/bhl.h"
#include "bhl/mech.h"
#include "check.h"
#include "mech_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const double X1 = 0.2, X2 = 0.3; /* initial extensions, m */

/* the prescribed forces: the holding forces of virtual work at the current extensions
 * (kinematics alone), a swing of the lift force, a spring-damper keeping the bucket
 * cylinder near its start, N */
static void forces(const bhl_model *m, double x1, double x2, double v2, double t, double f[2])
{
    ml_virtual_work(m, x1, x2, 0, f);
    f[0] += 3000 * sin(M_PI * t);
    f[1] += -2e5 * (x2 - X2) - 5e3 * v2;
}

typedef struct energy_result {
    double work, de, x1, x2; /* J, J, m, m at the end */
    double xmin, xmax;       /* lift extension range covered, m */
} energy_result;

static int energy_run(double h, energy_result *r)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    bhl_mech_opts o = bhl_mech_default_opts();
    o.friction = 0;
    o.stops = 0;
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, X1, X2, 0, h, &o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return -1;
    }
    const bhl_mech_output *out = bhl_mech_out(mc);
    double e0 = out->kinetic_energy + out->potential_energy;
    *r = (energy_result){0, 0, 0, 0, X1, X1};
    long steps = lround(3.0 / h);
    for (long n = 0; n < steps; n++) {
        double x1 = out->x_lift, x2 = out->x_bucket, f[2];
        forces(m, x1, x2, out->v_bucket, n * h, f);
        bhl_mech_input in = {.f_lift = f[0], .f_bucket = f[1]};
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        r->work += in.f_lift * (out->x_lift - x1) + in.f_bucket * (out->x_bucket - x2);
        r->xmin = fmin(r->xmin, out->x_lift);
        r->xmax = fmax(r->xmax, out->x_lift);
    }
    r->de = out->kinetic_energy + out->potential_energy - e0;
    r->x1 = out->x_lift;
    r->x2 = out->x_bucket;
    bhl_mech_destroy(mc);
    free(m);
    return 0;
}

static void test_energy(void)
{
    const double hs[3] = {2e-3, 1e-3, 0.5e-3};
    energy_result r[3];
    for (int k = 0; k < 3; k++) {
        if (energy_run(hs[k], &r[k])) return;
        fprintf(stderr,
                "energy h = %.1f ms: work %.3f J, d(PE + KE) %.3f J (rel %.2e); lift stroke "
                "%.4f..%.4f m; end x = (%.6f, %.6f) m\n",
                hs[k] * 1e3, r[k].work, r[k].de, fabs(r[k].work - r[k].de) / fabs(r[k].de),
                r[k].xmin, r[k].xmax, r[k].x1, r[k].x2);
        CHECK_REL(r[k].work, r[k].de, 1e-2);
    }
    /* convergence: the differences between successive halvings shrink (by 2 to 4) */
    double d01 = hypot(r[0].x1 - r[1].x1, r[0].x2 - r[1].x2);
    double d12 = hypot(r[1].x1 - r[2].x1, r[1].x2 - r[2].x2);
    fprintf(stderr, "energy: end-state differences %.3e m (2 -> 1 ms), %.3e m (1 -> 0.5 ms)\n", d01,
            d12);
    CHECK(d12 < d01 / 1.5);
    CHECK(r[0].xmax - r[0].xmin > 0.05); /* it moved */
}

/* worst pin separation of the two bodies' copies of every revolute pin, m */
static double pin_gap(const bhl_model *m, const bhl_pose *p)
{
    double gap = 0;
    for (int j = 0; j < m->mech.n_joints; j++) {
        if (m->mech.joints[j].type != BHL_REVOLUTE) continue;
        double a[2], b[2];
        ml_pin(m, p, j, 0, a);
        ml_pin(m, p, j, 1, b);
        gap = fmax(gap, hypot(a[0] - b[0], a[1] - b[1]));
    }
    return gap;
}

static void test_path(void)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    /* a bucket cylinder that cannot slip: stiction with a breakaway far above any load */
    m->hyd.bucket.f_preload = 1e7;
    double f[2];
    ml_virtual_work(m, X1, X2, 0, f);
    bhl_mech_opts o = bhl_mech_default_opts();
    o.stiction = 1;
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, X1, X2, 0, 1e-3, &o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return;
    }
    const bhl_mech_output *out = bhl_mech_out(mc);
    double dpos = 0, dang = 0, dx2 = 0;
    bhl_mech_input in = {.f_lift = 1.15 * f[0], .f_bucket = 0};
    for (int n = 0; n < 1500 && out->x_lift < 0.55; n++) {
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        bhl_pose p[ML_NB];
        CHECK(ml_poses(out->x_lift, out->x_bucket, p) == 0);
        for (int i = 0; i < ML_NB; i++) {
            dpos = fmax(dpos, hypot(out->body[i].x - p[i].x, out->body[i].y - p[i].y));
            dang = fmax(dang, fabs(out->body[i].angle - p[i].angle));
        }
        dx2 = fmax(dx2, fabs(out->x_bucket - X2));
    }
    fprintf(stderr,
            "path: lift %.3f -> %.3f m with the bucket cylinder locked (moved %.2e m); poses "
            "off the kinematics by %.2e m, %.2e rad\n",
            X1, out->x_lift, dx2, dpos, dang);
    CHECK(out->x_lift > X1 + 0.2);
    CHECK(dx2 < 1e-4); /* a velocity-level lock creeps O(h) (measured 6e-5 m) */
    CHECK(dpos < 1e-5);
    CHECK(dang < 1e-5);
    bhl_mech_destroy(mc);
    free(m);
}

static void test_loop_closure(void)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, X1, X2) == 0);
    double f[2];
    ml_virtual_work(m, X1, X2, 500, f);
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, X1, X2, 500, 1e-3, NULL, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return;
    }
    const bhl_mech_output *out = bhl_mech_out(mc);
    double gap = 0, xmin[2] = {1, 1}, xmax[2] = {0, 0}, plane = 0;
    double *s = calloc((size_t)bhl_mech_state_size(mc), sizeof *s);
    int contact = 0;
    for (long n = 0; n < 10000; n++) {
        double t = n * 1e-3;
        /* push both cylinders back and forth through most of their strokes, into the stops */
        bhl_mech_input in = {.f_lift = f[0] * (1 + 0.3 * sin(1.3 * t)),
                             .f_bucket = f[1] + 6000 * sin(2.1 * t),
                             .p_lift = {100e5, 5e5},
                             .p_bucket = {50e5, 20e5}};
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        gap = fmax(gap, pin_gap(m, out->body));
        /* out of plane: z, the quaternion's x and y, v_z, omega_x, omega_y */
        bhl_mech_get_state(mc, s);
        for (int i = 0; i < m->mech.n_bodies; i++) {
            const double *b = s + 1 + 13 * i;
            plane = fmax(plane, fabs(b[2]) + fabs(b[4]) + fabs(b[5]) + fabs(b[9]) + fabs(b[10]) +
                                    fabs(b[11]));
        }
        xmin[0] = fmin(xmin[0], out->x_lift), xmax[0] = fmax(xmax[0], out->x_lift);
        xmin[1] = fmin(xmin[1], out->x_bucket), xmax[1] = fmax(xmax[1], out->x_bucket);
        contact |= out->stop_contact;
    }
    fprintf(stderr,
            "loop closure: worst pin separation %.2e m over 10 s (lift %.3f..%.3f m, bucket "
            "%.3f..%.3f m, stop contacts 0x%x); out of plane %.1e\n",
            gap, xmin[0], xmax[0], xmin[1], xmax[1], contact, plane);
    CHECK(gap < 1e-4);
    CHECK(plane == 0);
    free(s);
    bhl_mech_destroy(mc);
    free(m);
}

int main(void)
{
    test_energy();
    test_path();
    test_loop_closure();
    return CHECK_DONE();
}
