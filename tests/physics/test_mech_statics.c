/* test_mech_statics: the synthetic mini loader held by the cylinder forces of virtual work.
 *
 * Independent computations (mech_synth.c, no ODE): closed-form kinematics by the law of
 * cosines; cylinder forces F_k = -dV/dL_k by central differences of the potential energy;
 * every pin load from a free-body solution (18 equilibrium equations of the 6 bodies).  The
 * ODE linkage, started at rest and driven by those forces, must stay still (drift < 0.1 mm in
 * 2 s) and report the free-body pin loads (< 0.5 %), with and without a 1000 kg payload, at
 * h = 2, 1 and 0.5 ms. */
#include "bhl/bhl.h"
#include "bhl/mech.h"
#include "check.h"
#include "mech_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* one hold: returns the worst pin error relative to the largest pin load */
static double hold(double x1, double x2, double payload, double h, double *drift)
{
    bhl_model *m = calloc(1, sizeof *m);
    CHECK(ml_model(m, x1, x2) == 0);
    double f[2], pin[BHL_MAX_JOINTS][2], fs[2];
    ml_virtual_work(m, x1, x2, payload, f);
    CHECK(ml_statics(m, x1, x2, payload, pin, fs) == 0);
    /* the two independent statics agree on the cylinder forces */
    CHECK_REL(fs[0], f[0], 1e-7);
    CHECK_REL(fs[1], f[1], 1e-7);

    bhl_mech_opts o = bhl_mech_default_opts();
    o.friction = 0; /* the forces alone must hold it */
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, x1, x2, payload, h, &o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) {
        fprintf(stderr, "%s\n", err);
        free(m);
        return INFINITY;
    }
    bhl_mech_input in = {.f_lift = f[0], .f_bucket = f[1]};
    const bhl_mech_output *out = bhl_mech_out(mc);
    double pmax = 0, perr = 0;
    *drift = 0;
    for (int j = 0; j < m->mech.n_joints; j++) pmax = fmax(pmax, hypot(pin[j][0], pin[j][1]));
    long steps = lround(2.0 / h);
    for (long n = 0; n < steps; n++) {
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        *drift = fmax(*drift, fmax(fabs(out->x_lift - x1), fabs(out->x_bucket - x2)));
        for (int j = 0; j < m->mech.n_joints; j++)
            perr = fmax(perr, hypot(out->pin[j][0] - pin[j][0], out->pin[j][1] - pin[j][1]));
    }
    if (payload == 0 && h == 1e-3) {
        fprintf(stderr, "  joint           ODE x, y (N)            free body x, y (N)\n");
        for (int j = 0; j < m->mech.n_joints; j++)
            fprintf(stderr, "  %-14s %11.2f %11.2f   %11.2f %11.2f\n", m->mech.joints[j].name,
                    out->pin[j][0], out->pin[j][1], pin[j][0], pin[j][1]);
    }
    CHECK(out->stop_contact == 0);
    bhl_mech_destroy(mc);
    free(m);
    return perr / pmax;
}

int main(void)
{
    /* two poses, with and without payload, three steps */
    const double poses[2][2] = {{0.2, 0.3}, {0.45, 0.12}}; /* extensions, m */
    const double payloads[2] = {0, 1000};                  /* kg */
    const double steps[3] = {2e-3, 1e-3, 0.5e-3};          /* s */
    for (int p = 0; p < 2; p++)
        for (int q = 0; q < 2; q++)
            for (int k = 0; k < 3; k++) {
                double drift, e = hold(poses[p][0], poses[p][1], payloads[q], steps[k], &drift);
                fprintf(stderr,
                        "hold x = (%.2f, %.2f) m, payload %4.0f kg, h = %.1f ms: drift %.2e m, "
                        "pin error %.2e of the largest pin load\n",
                        poses[p][0], poses[p][1], payloads[q], steps[k] * 1e3, drift, e);
                CHECK(drift < 1e-5); /* the requirement is 0.1 mm */
                CHECK(e < 1e-5);     /* the requirement is 0.5 %; measured ~1e-6 */
            }
    return CHECK_DONE();
}
