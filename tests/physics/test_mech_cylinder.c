/* test_mech_cylinder: the cylinders' friction (eq. 3.1) and end stops (eq. 2.21) against the
 * hydraulics module's laws, on the synthetic mini loader.  The holding forces come from
 * virtual work at the current extensions (mech_synth.c, kinematics alone), so the force in
 * excess of them is known exactly.
 *  - friction, the law's linear region: an excess force below breakaway creeps at
 *    v = F / K_lin, K_lin = F_C(v_th) / v_th + f_v (the law's own slope), friction = -F;
 *  - friction, stiction mode: below breakaway the rod does not move at all;
 *  - friction above breakaway: the friction reported every step equals -bhl_cyl_friction(v)
 *    at the step's end velocity (the Stribeck magnitude is extrapolated, the rest implicit),
 *    and the work balance W_pressure + W_friction = d(PE + KE) holds;
 *  - end stops: driven into either stop the rod settles at a penetration F / K and the stop
 *    force equals bhl_cyl_stop_force(x, v); in an impact the stop force follows eq. 2.21 at
 *    every step of the contact;
 *  - impact peaks: eq. 2.21's damper force jumps at contact, so the peak pin load depends on
 *    the time resolution; with contact sub-steps it converges with the sub-step length and
 *    does not depend on the exchange step. */
#include "bhl/bhl.h"
#include "bhl/hydraulics.h"
#include "bhl/mech.h"
#include "check.h"
#include "mech_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const double X1 = 0.3, X2 = 0.3, H = 1e-3; /* m, m, s */
static const double P_LIFT[2] = {100e5, 10e5};    /* head, rod chamber pressure, Pa */

static bhl_mech *make(bhl_model *m, double x1, double x2, const bhl_mech_opts *o)
{
    CHECK(ml_model(m, x1, x2) == 0);
    char err[BHL_ERRLEN];
    bhl_mech *mc = bhl_mech_create(m, x1, x2, 0, H, o, err, sizeof err);
    CHECK(mc != NULL);
    if (!mc) fprintf(stderr, "%s\n", err);
    return mc;
}

/* the input: holding forces at the current extensions plus an excess on the lift rod */
static bhl_mech_input excess(const bhl_model *m, const bhl_mech_output *o, double df)
{
    double f[2];
    ml_virtual_work(m, o->x_lift, o->x_bucket, 0, f);
    bhl_mech_input in = {.f_lift = f[0] + df,
                         .f_bucket = f[1],
                         .p_lift = {P_LIFT[0], P_LIFT[1]},
                         .p_bucket = {20e5, 20e5}};
    return in;
}

static void test_below_breakaway(int stiction)
{
    bhl_model *m = calloc(1, sizeof *m);
    bhl_mech_opts o = bhl_mech_default_opts();
    o.stiction = stiction;
    bhl_mech *mc = make(m, X1, X2, &o);
    if (!mc) return free(m);
    const bhl_cylinder *c = &m->hyd.lift;
    double brk = bhl_cyl_friction_coulomb(c, 0, P_LIFT[0], P_LIFT[1]);
    double k_lin =
        bhl_cyl_friction_coulomb(c, c->v_threshold, P_LIFT[0], P_LIFT[1]) / c->v_threshold +
        c->f_viscous;
    double df = 0.5 * brk;
    const bhl_mech_output *out = bhl_mech_out(mc);
    double vmin = INFINITY, vmax = -INFINITY, frmin = INFINITY, frmax = -INFINITY;
    for (int n = 0; n < 1000; n++) {
        bhl_mech_input in = excess(m, out, df);
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        if (n < 20) continue; /* the first steps' transient */
        vmin = fmin(vmin, out->v_lift), vmax = fmax(vmax, out->v_lift);
        frmin = fmin(frmin, out->friction_lift), frmax = fmax(frmax, out->friction_lift);
    }
    if (stiction) {
        fprintf(stderr,
                "stiction, excess %.0f N (breakaway %.0f N): v %.2e..%.2e m/s, moved %.2e m, "
                "friction %.1f..%.1f N\n",
                df, brk, vmin, vmax, out->x_lift - X1, frmin, frmax);
        /* what moves is the joint compliance CFM * force (4e-9 m/s at 3.9 kN) */
        CHECK(fabs(vmin) < 1e-8 && fabs(vmax) < 1e-8);
        CHECK(fabs(out->x_lift - X1) < 1e-8);
    } else {
        fprintf(stderr,
                "law, excess %.0f N (breakaway %.0f N): creep %.4e..%.4e m/s (F/K_lin %.4e), "
                "friction %.1f..%.1f N\n",
                df, brk, vmin, vmax, df / k_lin, frmin, frmax);
        CHECK_REL(vmin, df / k_lin, 1e-2);
        CHECK_REL(vmax, df / k_lin, 1e-2);
        CHECK(vmax < c->v_threshold);
    }
    CHECK_REL(frmin, -df, 1e-2);
    CHECK_REL(frmax, -df, 1e-2);
    bhl_mech_destroy(mc);
    free(m);
}

static void test_above_breakaway(int stiction)
{
    bhl_model *m = calloc(1, sizeof *m);
    bhl_mech_opts o = bhl_mech_default_opts();
    o.stiction = stiction;
    bhl_mech *mc = make(m, X1, X2, &o);
    if (!mc) return free(m);
    const bhl_cylinder *c = &m->hyd.lift;
    double brk = bhl_cyl_friction_coulomb(c, 0, P_LIFT[0], P_LIFT[1]);
    const bhl_mech_output *out = bhl_mech_out(mc);
    double e0 = out->kinetic_energy + out->potential_energy, w = 0, wf = 0, err = 0, vmax = 0;
    for (int n = 0; n < 600; n++) {
        bhl_mech_input in = excess(m, out, 2 * brk);
        double x1 = out->x_lift, x2 = out->x_bucket;
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        double dx1 = out->x_lift - x1, dx2 = out->x_bucket - x2;
        w += in.f_lift * dx1 + in.f_bucket * dx2;
        wf += out->friction_lift * dx1 + out->friction_bucket * dx2;
        /* the law at the step's velocity (rod-side: friction opposes v) */
        if (out->v_lift > c->v_threshold) {
            double law = -bhl_cyl_friction(c, out->v_lift, P_LIFT[0], P_LIFT[1]);
            err = fmax(err, fabs(out->friction_lift - law) / brk);
        }
        vmax = fmax(vmax, out->v_lift);
    }
    double de = out->kinetic_energy + out->potential_energy - e0;
    fprintf(stderr,
            "%s, excess %.0f N: slides to %.3f m/s; friction vs eq. 3.1 worst %.2e of "
            "breakaway; work %.1f J + friction %.1f J = %.1f J, d(PE + KE) %.1f J\n",
            stiction ? "stiction" : "law", 2 * brk, vmax, err, w, wf, w + wf, de);
    CHECK(vmax > 0.05);
    CHECK(err < 2e-3);
    CHECK_REL(w + wf, de, 1e-2);
    bhl_mech_destroy(mc);
    free(m);
}

/* drive a cylinder into a stop with an excess force and let it settle */
static void test_stop_settle(int cyl, int top)
{
    bhl_model *m = calloc(1, sizeof *m);
    double x1 = cyl == 0 ? (top ? 0.58 : 0.02) : X1, x2 = cyl == 1 ? (top ? 0.58 : 0.02) : X2;
    bhl_mech *mc = make(m, x1, x2, NULL);
    if (!mc) return free(m);
    const bhl_cylinder *c = cyl == 0 ? &m->hyd.lift : &m->hyd.bucket;
    double df = top ? 20e3 : -20e3; /* N */
    const bhl_mech_output *out = bhl_mech_out(mc);
    for (int n = 0; n < 2000; n++) {
        double f[2];
        /* the holding forces at the stroke end, so that the excess is what the stop carries */
        ml_virtual_work(m, cyl == 0 ? (top ? c->stroke : 0) : out->x_lift,
                        cyl == 1 ? (top ? c->stroke : 0) : out->x_bucket, 0, f);
        bhl_mech_input in = {.f_lift = f[0] + (cyl == 0 ? df : 0),
                             .f_bucket = f[1] + (cyl == 1 ? df : 0),
                             .p_lift = {50e5, 5e5},
                             .p_bucket = {50e5, 5e5}};
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
    }
    double x = cyl == 0 ? out->x_lift : out->x_bucket, v = cyl == 0 ? out->v_lift : out->v_bucket;
    double stop = cyl == 0 ? out->stop_lift : out->stop_bucket;
    double pen = top ? x - c->stroke : x, law = bhl_cyl_stop_force(c, x, v);
    fprintf(stderr,
            "%s cylinder into its %s stop with %.0f N: penetration %.4e m (F/K %.4e), stop "
            "force %.1f N (eq. 2.21 %.1f N), contact bits 0x%x\n",
            cyl ? "bucket" : "lift", top ? "top" : "bottom", df, pen, df / c->stop_stiffness, stop,
            law, out->stop_contact);
    CHECK_REL(pen, df / c->stop_stiffness, 1e-2);
    CHECK_REL(stop, -df, 1e-2);
    CHECK_REL(stop, law, 1e-2);
    CHECK(out->stop_contact == 1 << cyl);
    bhl_mech_destroy(mc);
    free(m);
}

/* an impact: the boom falls onto the lift cylinder's bottom stop */
static void test_stop_impact(void)
{
    bhl_model *m = calloc(1, sizeof *m);
    bhl_mech *mc = make(m, 0.1, X2, NULL);
    if (!mc) return free(m);
    const bhl_cylinder *c = &m->hyd.lift;
    const bhl_mech_output *out = bhl_mech_out(mc);
    double peak = 0, err = 0, vimp = 0;
    int contact_steps = 0;
    for (int n = 0; n < 1500; n++) {
        double f[2];
        ml_virtual_work(m, fmax(out->x_lift, 0), out->x_bucket, 0, f);
        /* the lift cylinder lets the boom fall at 40 % of its weight */
        bhl_mech_input in = {.f_lift = 0.6 * f[0], .f_bucket = f[1]};
        double v = out->v_lift;
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        if (!(out->stop_contact & 1)) {
            vimp = v;
            continue;
        }
        contact_steps++;
        double law = bhl_cyl_stop_force(c, out->x_lift, out->v_lift);
        peak = fmax(peak, out->stop_lift);
        /* eq. 2.21 at the end-of-step state (implicit), where it pushes */
        if (law > 0) err = fmax(err, fabs(out->stop_lift - law));
    }
    fprintf(stderr,
            "impact at %.3f m/s on the bottom stop: peak stop force %.0f N, eq. 2.21 followed "
            "within %.2e of the peak over %d contact steps\n",
            vimp, peak, err / peak, contact_steps);
    CHECK(vimp < -0.05);
    CHECK(contact_steps > 100);
    CHECK(err < 1e-2 * peak);
    bhl_mech_destroy(mc);
    free(m);
}

/* the same impact with contact sub-steps: peak chassis-pin load and penetration */
static void impact_peak(double h, int substeps, double *peak, double *pen)
{
    bhl_model *m = calloc(1, sizeof *m);
    bhl_mech_opts o = bhl_mech_default_opts();
    o.contact_substeps = substeps;
    CHECK(ml_model(m, 0.1, X2) == 0);
    bhl_mech *mc = bhl_mech_create(m, 0.1, X2, 0, h, &o, NULL, 0);
    CHECK(mc != NULL);
    *peak = *pen = 0;
    if (!mc) return free(m);
    const bhl_mech_output *out = bhl_mech_out(mc);
    for (long n = 0; n < lround(0.6 / h); n++) {
        double f[2];
        ml_virtual_work(m, fmax(out->x_lift, 0), out->x_bucket, 0, f);
        bhl_mech_input in = {.f_lift = 0.6 * f[0], .f_bucket = f[1]};
        CHECK(bhl_mech_step(mc, &in) == BHL_OK);
        *peak = fmax(
            *peak, hypot(out->pin_peak[ML_J_CHASSIS_BOOM][0], out->pin_peak[ML_J_CHASSIS_BOOM][1]));
        *pen = fmax(*pen, -out->x_lift);
    }
    bhl_mech_destroy(mc);
    free(m);
}

static void test_impact_convergence(void)
{
    /* sub-step lengths 62.5 and 31.25 us, each from 1 ms and 0.5 ms exchange steps */
    double p1, p2, p3, p4, e1, e2, e3, e4, p0, e0;
    impact_peak(1e-3, 1, &p0, &e0);
    impact_peak(1e-3, 16, &p1, &e1);
    impact_peak(0.5e-3, 8, &p2, &e2);
    impact_peak(1e-3, 32, &p3, &e3);
    impact_peak(0.5e-3, 16, &p4, &e4);
    fprintf(stderr,
            "impact peaks, chassis pin: %.0f N (1 ms, no sub-steps), %.0f / %.0f N (62.5 us "
            "sub-steps from 1 / 0.5 ms), %.0f / %.0f N (31.25 us); penetration %.3e, %.3e / "
            "%.3e, %.3e / %.3e m\n",
            p0, p1, p2, p3, p4, e0, e1, e2, e3, e4);
    /* independent of the exchange step at a given sub-step length */
    CHECK_REL(p2, p1, 5e-3);
    CHECK_REL(p4, p3, 5e-3);
    CHECK_REL(e2, e1, 1e-2);
    CHECK_REL(e4, e3, 1e-2);
    /* converging: halving the sub-step changes the peak by a few per cent */
    CHECK(p3 > p1 && (p3 - p1) < 0.05 * p3);
    CHECK_REL(e3, e1, 3e-2);
}

int main(void)
{
    test_below_breakaway(0);
    test_below_breakaway(1);
    test_above_breakaway(0);
    test_above_breakaway(1);
    for (int cyl = 0; cyl < 2; cyl++)
        for (int top = 0; top < 2; top++) test_stop_settle(cyl, top);
    test_stop_impact();
    test_impact_convergence();
    return CHECK_DONE();
}
