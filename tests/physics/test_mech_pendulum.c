/* test_mech_pendulum: two compound pendulums on chassis revolutes against the analytic
 * solution: the large-amplitude period (complete elliptic integral by the AGM), the pivot
 * reaction from the rigid-body equations, energy conservation, and the motion staying in the
 * plane.  Pendulum a is joined (body, chassis), pendulum b (chassis, body): the pin-load sign
 * convention of both orders is checked.  A payload spread in pendulum a (as in a bucket)
 * checks the combined mass, COG and inertia (parallel axes, computed here) through the
 * period and the reported bucket COG. */
#include "bhl/bhl.h"
#include "bhl/mech.h"
#include "check.h"
#include "mech_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* arithmetic-geometric mean */
static double agm(double a, double b)
{
    for (int i = 0; i < 40; i++) {
        double an = 0.5 * (a + b), bn = sqrt(a * b);
        a = an, b = bn;
    }
    return a;
}

/* what one run measures */
typedef struct run_result {
    double period; /* s */
    double r_err;  /* max pivot-reaction error, in units of m g */
    double r_sign; /* max |load on chassis (b) + load on pendulum (a)|, units of m g */
    double de;     /* max energy deviation, J */
    double plane;  /* largest out-of-plane coordinate or velocity */
} run_result;

static const double MASS = 120, IZZ = 9, DIST = 0.8, THETA0 = 0.9; /* kg, kg m^2, m, rad */

static int run(double h, run_result *r)
{
    bhl_model *m = calloc(1, sizeof *m);
    pendulum_model(m, MASS, IZZ, DIST, THETA0);
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, 0, 0, 0, h, NULL, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return -1;
    }
    const double g = m->mech.gravity, io = IZZ + MASS * DIST * DIST;
    bhl_mech_input in = {0};
    const bhl_mech_output *o = bhl_mech_out(mc);
    double e0 = o->kinetic_energy + o->potential_energy;
    double th_prev = THETA0, w_prev = 0, t_cross[8];
    int n_cross = 0, n_state = bhl_mech_state_size(mc);
    double *s = malloc(sizeof *s * (size_t)n_state);
    *r = (run_result){0};
    long steps = lround(10.0 / h);
    for (long n = 0; n < steps; n++) {
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        double th = o->body[0].angle + M_PI / 2, w = o->vel[0][2];
        /* reaction on the pendulum = m a_G - m g; the step's forces act at its start state
         * (ODE's semi-implicit Euler), so the analytic one is taken there */
        double al = -MASS * g * DIST / io * sin(th_prev);
        double ax = DIST * al * cos(th_prev) - DIST * w_prev * w_prev * sin(th_prev);
        double ay = DIST * al * sin(th_prev) + DIST * w_prev * w_prev * cos(th_prev);
        double rx = MASS * ax, ry = MASS * ay + MASS * g;
        r->r_err = fmax(r->r_err, hypot(o->pin[0][0] - rx, o->pin[0][1] - ry) / (MASS * g));
        /* pendulum b moves identically; its joint reports the load on the chassis */
        r->r_sign =
            fmax(r->r_sign,
                 hypot(o->pin[1][0] + o->pin[0][0], o->pin[1][1] + o->pin[0][1]) / (MASS * g));
        r->de = fmax(r->de, fabs(o->kinetic_energy + o->potential_energy - e0));
        /* downward zero crossings of the angle, linearly interpolated */
        if (th_prev > 0 && th <= 0 && n_cross < 8)
            t_cross[n_cross++] = o->t - h * th / (th - th_prev);
        th_prev = th;
        w_prev = w;
        /* out of plane: z, the quaternion's x and y, vz, wx, wy stay zero */
        if (n % 100 == 0) {
            bhl_mech_get_state(mc, s);
            for (int i = 0; i < 2; i++) {
                const double *b = s + 1 + 13 * i;
                r->plane = fmax(r->plane, fabs(b[2]) + fabs(b[4]) + fabs(b[5]) + fabs(b[9]) +
                                              fabs(b[10]) + fabs(b[11]));
            }
        }
    }
    CHECK(n_cross >= 4);
    r->period = n_cross >= 2 ? (t_cross[n_cross - 1] - t_cross[0]) / (n_cross - 1) : 0;
    free(s);
    bhl_mech_destroy(mc);
    free(m);
    return 0;
}

/* pendulum a carries a payload (its "bucket"): period from the combined properties */
static void payload_run(void)
{
    const double mp = 80, pc[2] = {0.3, 0.15}, ip[3] = {0.02, 0.03, 0.04}; /* kg, m, m^2 */
    const double h = 1e-3, g = 9.81;
    bhl_model *m = calloc(1, sizeof *m);
    pendulum_model(m, MASS, IZZ, DIST, THETA0);
    m->mech.bucket_body = 0;
    m->mech.payload_cog[0] = pc[0], m->mech.payload_cog[1] = pc[1];
    for (int k = 0; k < 3; k++) m->mech.payload_inertia[k] = ip[k];
    /* combined COG and inertia about the pivot, from the initial pose */
    const bhl_body *b = &m->mech.bodies[0];
    double c = cos(b->angle), s = sin(b->angle);
    double rg[2] = {b->cog[0], b->cog[1]};
    double rp[2] = {rg[0] + c * pc[0] - s * pc[1], rg[1] + s * pc[0] + c * pc[1]};
    double mt = MASS + mp,
           rc[2] = {(MASS * rg[0] + mp * rp[0]) / mt, (MASS * rg[1] + mp * rp[1]) / mt};
    double io =
        IZZ + MASS * (rg[0] * rg[0] + rg[1] * rg[1]) + mp * (ip[2] + rp[0] * rp[0] + rp[1] * rp[1]);
    double dc = hypot(rc[0], rc[1]), amp = atan2(rc[0], -rc[1]);
    double t_exact = 2 * M_PI * sqrt(io / (mt * g * dc)) / agm(1, cos(amp / 2));
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, 0, 0, mp, h, NULL, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return;
    }
    const bhl_mech_output *o = bhl_mech_out(mc);
    CHECK_NEAR(o->bucket_cog[0], rc[0], 1e-12);
    CHECK_NEAR(o->bucket_cog[1], rc[1], 1e-12);
    bhl_mech_input in = {0};
    double w_prev = 0, t_turn[8], cog_r = 0, ke = 0;
    int n_turn = 0;
    for (long n = 0; n < lround(10.0 / h); n++) {
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        double w = o->vel[0][2];
        /* turning points of the swing from - to + angular velocity, interpolated */
        if (w_prev < 0 && w >= 0 && n_turn < 8) t_turn[n_turn++] = o->t - h * w / (w - w_prev);
        w_prev = w;
        /* the combined COG circles the pivot; the kinetic energy is 1/2 I_O w^2 (body b swings
         * too: its share is that of a plain pendulum) */
        cog_r = fmax(cog_r, fabs(hypot(o->bucket_cog[0], o->bucket_cog[1]) - dc));
        double io_b = IZZ + MASS * DIST * DIST, wb = o->vel[1][2];
        ke = fmax(ke, fabs(o->kinetic_energy - 0.5 * io * w * w - 0.5 * io_b * wb * wb));
    }
    CHECK(n_turn >= 3);
    double t_meas = n_turn >= 2 ? (t_turn[n_turn - 1] - t_turn[0]) / (n_turn - 1) : 0;
    fprintf(stderr,
            "payload pendulum: period %.6f s (from combined properties %.6f, rel %.2e); bucket "
            "COG radius off by %.1e m; kinetic energy off 1/2 I_O w^2 by %.1e J\n",
            t_meas, t_exact, fabs(t_meas - t_exact) / t_exact, cog_r, ke);
    CHECK_REL(t_meas, t_exact, 1e-4);
    /* both within the pivot's drift (omega h)^2 r / (2 ERP) ~ 1e-5 m */
    CHECK(cog_r < 2e-5);
    CHECK(ke < 1e-4 * mt * g * dc);
    bhl_mech_destroy(mc);
    free(m);
}

int main(void)
{
    const double g = 9.81, io = IZZ + MASS * DIST * DIST;
    /* exact period: T = 2 pi sqrt(I_O / (m g d)) / agm(1, cos(theta0 / 2)) */
    const double t_exact = 2 * M_PI * sqrt(io / (MASS * g * DIST)) / agm(1, cos(THETA0 / 2));
    run_result r1, r2;
    if (run(1e-3, &r1) || run(0.5e-3, &r2)) return CHECK_DONE();
    for (int k = 0; k < 2; k++) {
        const run_result *r = k ? &r2 : &r1;
        fprintf(stderr,
                "pendulum h = %.1f ms: period %.6f s (exact %.6f, rel %.2e); reaction error "
                "%.2e mg; chassis-side sign error %.2e mg; energy deviation %.3f J of %.1f; out "
                "of plane %.1e\n",
                k ? 0.5 : 1.0, r->period, t_exact, fabs(r->period - t_exact) / t_exact, r->r_err,
                r->r_sign, r->de, MASS * g * DIST, r->plane);
        CHECK_REL(r->period, t_exact, 1e-4);
        CHECK(r->r_err < 2e-3);
        CHECK(r->r_sign < 1e-9);
        CHECK(r->de < 2e-3 * MASS * g * DIST);
        CHECK(r->plane == 0);
    }
    /* first order in h: halving the step halves the reaction and energy errors */
    CHECK_RANGE(r1.r_err / r2.r_err, 1.6, 2.4);
    CHECK_RANGE(r1.de / r2.de, 1.6, 2.4);
    payload_run();
    return CHECK_DONE();
}
