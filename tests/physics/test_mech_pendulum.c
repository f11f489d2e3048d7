/* test_mech_pendulum: two compound pendulums on chassis revolutes against the analytic
 * solution: the large-amplitude period (complete elliptic integral by the AGM), the pivot
 * reaction from the rigid-body equations, energy conservation, and the motion staying in the
 * plane.  Pendulum a is joined (body, chassis), pendulum b (chassis, body): the pin-load sign
 * convention of both orders is checked. */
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
    return CHECK_DONE();
}
