/* test_cushion.c: the bucket cylinder's end cushions (hydraulics.bucket_cylinder.rod_cushion,
 * head_cushion) against physics computed here by hand:
 *
 *   dump      1000 kg dumped at full lever and full throttle with the arm at the top, from full
 *             roll-back into the extended end (SAE J732's dump): the kinetic energy at the
 *             cushion's entry is the reflected mass's (from the kinematics alone) at the entry
 *             speed; the work the cushion pressure absorbs over the cushion equals that energy
 *             plus the load's pull over the travel (statics) less friction and the stop; the
 *             peak cushion pressure is the orifice law's at the piston's flow there; the axial
 *             force stays within the cylinder's design force (it was 8x without the cushion);
 *             the dump time against the class's (1.0-1.5 s with the rated load)
 *   own       1500 kg dumped at idle (the load alone drives it: the head side cavitates)
 *   curl      1000 kg rolled back at full lever into the retracted end: the pump drives the
 *             piston into the cushion at the relief; it reaches the stop at the end area's
 *             orifice-law speed
 *   converge  halving the step moves the cushion's peaks by < 3 %
 *
 *   test_cushion [dump|own|curl|converge]...   (default: all)
 */
#include "bhl/feel.h"
#include "bhl/kin.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SRC BHL_SOURCE_DIR

static bhl_model *M;

/* payload COG in the world at these poses (the bucket's frame carries it) */
static void payload_cog(const bhl_pose *P, double c[2])
{
    int b = M->mech.bucket_body;
    double ca = cos(P[b].angle), sa = sin(P[b].angle);
    c[0] = P[b].x + ca * M->mech.payload_cog[0] - sa * M->mech.payload_cog[1];
    c[1] = P[b].y + sa * M->mech.payload_cog[0] + ca * M->mech.payload_cog[1];
}

/* the linkage's mass reflected to the bucket cylinder with the arm still, by hand from the
 * kinematics: m = sum m_i |d r_i/dx|^2 + I_i (d theta_i/dx)^2 over every body and the payload,
 * the derivatives by central differences of the position solution, kg */
static double reflected_mass(double lift, double x, double payload)
{
    bhl_pose P[BHL_MAX_BODIES], A[BHL_MAX_BODIES], B[BHL_MAX_BODIES];
    char err[256];
    double d = 1e-5;
    if (bhl_kin_solve(M, lift, x, NULL, P, err, sizeof err) ||
        bhl_kin_solve(M, lift, x - d, P, A, err, sizeof err) ||
        bhl_kin_solve(M, lift, x + d, P, B, err, sizeof err)) {
        fprintf(stderr, "kinematics: %s\n", err);
        return NAN;
    }
    double m = 0;
    for (int i = 0; i < M->mech.n_bodies; i++) {
        const bhl_body *bd = &M->mech.bodies[i];
        double vx = (B[i].x - A[i].x) / (2 * d), vy = (B[i].y - A[i].y) / (2 * d);
        double w = (B[i].angle - A[i].angle) / (2 * d);
        m += bd->mass * (vx * vx + vy * vy) + bd->inertia[2] * w * w;
    }
    double ca[2], cb[2];
    payload_cog(A, ca);
    payload_cog(B, cb);
    int b = M->mech.bucket_body;
    double w = (B[b].angle - A[b].angle) / (2 * d);
    double vx = (cb[0] - ca[0]) / (2 * d), vy = (cb[1] - ca[1]) / (2 * d);
    return m + payload * (vx * vx + vy * vy + M->mech.payload_inertia[2] * w * w);
}

/* the load's pull on the bucket rod (+ extends) in static equilibrium, N */
static double pull(double lift, double x, double payload)
{
    bhl_pose P[BHL_MAX_BODIES];
    bhl_statics st;
    char err[256];
    if (bhl_kin_solve(M, lift, x, NULL, P, err, sizeof err) ||
        bhl_kin_statics(M, P, payload, &st, err, sizeof err))
        return NAN;
    return -st.f_bucket;
}

/* the load's work on the bucket rod from x0 to x1 (the end stop's small overtravel counts at
 * the stroke's end value), Simpson over 40 intervals, J */
static double pull_work(double lift, double x0, double x1, double payload)
{
    double stroke = M->hyd.bucket.stroke;
    x1 = fmin(x1, stroke);
    x0 = fmin(x0, stroke);
    int n = 40;
    double h = (x1 - x0) / n, s = 0;
    for (int i = 0; i <= n; i++) {
        double w = i == 0 || i == n ? 1 : i % 2 ? 4 : 2;
        s += w * pull(lift, x0 + i * h, payload);
    }
    return s * h / 3;
}

/* the cylinder's design force: the design pressure on the head area (summary's impacts) */
static double design_force(void)
{
    return M->mech.design_pressure * M->hyd.bucket.area_head;
}

static double largest_pin(const bhl_feel_dump *r, int *which)
{
    double best = 0;
    for (int j = 0; j < M->mech.n_joints; j++) {
        if (M->mech.joints[j].type != BHL_REVOLUTE || !(r->pin_peak[j] > best)) continue;
        best = r->pin_peak[j];
        if (which) *which = j;
    }
    return best;
}

static void report(const char *what, const bhl_feel_dump *r)
{
    int j = 0;
    double pin = largest_pin(r, &j);
    printf("%s: entry %.3f s at %.1f mm, %.0f mm/s, KE %.0f J; end %.3f s; peak %.1f bar at "
           "%.1f mm (%.0f mm/s); axial %.1f kN (%.2f x design); stop at %.0f mm/s; pin %s "
           "%.0f kN; cushion work %.0f J (driving %.0f, friction %.0f, stop %.0f)\n",
           what, r->t_entry, r->x_entry * 1e3, r->v_entry * 1e3, r->ke_entry, r->t_end,
           r->p_peak / 1e5, r->x_peak * 1e3, r->v_peak * 1e3, r->axial_peak / 1e3,
           r->axial_peak / design_force(), r->v_stop * 1e3, M->mech.joints[j].name, pin / 1e3,
           r->w_closing, r->w_driving, r->w_friction, r->w_stop);
}

/* the energy balance over the cushion: what the closing chamber's pressure absorbs is the
 * kinetic energy at the entry -- the reflected mass's, by hand -- plus the potential energy the
 * load releases over the travel and the other chamber's pressure work, less what friction, the
 * stop and the lift cylinder take (the arm sags and rings on its oil as the bucket is stopped)
 * and what is left */
static void check_energy(const bhl_feel_dump *r, double payload)
{
    double m = reflected_mass(r->lift_entry, r->x_entry, payload);
    double ke = 0.5 * m * r->v_entry * r->v_entry;
    /* the arm is still at the entry: the linkage's energy is the bucket motion's */
    CHECK_REL(r->ke_entry, ke, 0.03);
    double dpe = r->pe_entry - r->pe_rest;
    double absorbed = ke + dpe + r->w_driving + r->w_friction + r->w_stop + r->w_lift - r->ke_rest;
    /* the load's pull over the travel with the arm held still (statics), for comparison */
    double wg = pull_work(r->lift_entry, r->x_entry, r->x_rest, payload);
    printf("  energy: reflected mass %.0f kg, KE %.0f J (simulated %.0f); potential energy "
           "released %.0f J (arm held still, by statics: %.0f), lift cylinder %.0f, friction "
           "%.0f, stop %.0f, left %.0f; the cushion absorbs %.0f J, by hand %.0f J; mean "
           "cushion pressure %.0f bar\n",
           m, ke, r->ke_entry, dpe, wg, r->w_lift, r->w_friction, r->w_stop, r->ke_rest,
           r->w_closing, absorbed,
           r->w_closing / (M->hyd.bucket.area_rod * fabs(r->x_rest - r->x_entry)) / 1e5);
    CHECK_REL(r->w_closing, absorbed, 0.02);
    /* the cushion takes the kinetic energy: the stop little of it */
    CHECK(r->w_closing > ke);
    CHECK(-r->w_stop < 0.1 * ke);
}

/* the cushion pressure at its peak against the orifice law, by hand: there dp/dt = 0, so the
 * flow out of the chamber is the piston's, area x speed; it passes the spear's orifice at the
 * peak's penetration and the hose tube in series */
static void check_orifice(const bhl_feel_dump *r, int end)
{
    const bhl_cylinder *b = &M->hyd.bucket;
    const bhl_cushion *c = end ? &b->rod_cushion : &b->head_cushion;
    const bhl_line *l = end ? &b->rod_line : &b->head_line;
    double area = end ? b->area_rod : b->area_head;
    double s = end ? r->x_peak - (b->stroke - c->length) : c->length - r->x_peak;
    double a = bhl_cushion_area(c, s);
    double q = area * fabs(r->v_peak);
    CHECK_REL(r->q_peak, q, 0.05);
    const bhl_fluid *f = &M->hyd.fluid;
    double cd = M->hyd.orifice.cd;
    double dp_orifice = 0.5 * f->density * pow(r->q_peak / (cd * a), 2);
    double dp_tube = bhl_tube_dp(l, f, 0.5 * l->length, r->q_peak);
    printf("  orifice: at %.2f mm into the cushion (%.1f mm^2) %.2f l/s out (piston %.2f): "
           "%.1f bar across by hand, %.1f simulated (chamber - hose)\n",
           s * 1e3, a * 1e6, r->q_peak * 1e3, q * 1e3, (dp_orifice + dp_tube) / 1e5,
           (r->p_peak - r->p_hose_peak) / 1e5);
    CHECK_REL(r->p_peak - r->p_hose_peak, dp_orifice + dp_tube, 0.02);
}

static void test_dump(void)
{
    char err[1024];
    double top = M->hyd.lift.stroke - 0.01;
    bhl_feel_dump r;
    int rc = bhl_feel_dump_run(M, 1000, top, 0.002, 1.0, 1, 2.5, 0, &r, err, sizeof err);
    CHECK(rc == BHL_OK);
    if (rc != BHL_OK) {
        fprintf(stderr, "dump: %s\n", err);
        return;
    }
    report("dump 1000 kg", &r);
    check_energy(&r, 1000);
    check_orifice(&r, 1);
    /* the cylinder never pulls harder than the relief makes it push */
    CHECK(r.axial_peak < design_force());
    /* the dump time with the rated load (SAE J732: full roll-back to full dump at maximum
     * height), the cushion's travel excluded as in a service manual's cylinder-speed test */
    CHECK_RANGE(r.t_entry, 1.0, 1.5);
    CHECK(r.t_end > r.t_entry && r.t_end < r.t_entry + 0.3);
    /* the piston reaches the stop slowly: the groove's law with the load's pull by hand */
    const bhl_cylinder *b = &M->hyd.bucket;
    double v_hand =
        M->hyd.orifice.cd * b->rod_cushion.end_area *
        sqrt(2 * pull(r.lift_entry, b->stroke, 1000) / b->area_rod / M->hyd.fluid.density) /
        b->area_rod;
    printf("  stop reached at %.1f mm/s, the end area's law with the load's pull %.1f mm/s\n",
           r.v_stop * 1e3, v_hand * 1e3);
    CHECK_REL(r.v_stop, v_hand, 0.25);

    /* empty: the pump fills the head side, and the load pulls the last part faster */
    bhl_feel_dump e;
    rc = bhl_feel_dump_run(M, 0, top, 0.002, 1.0, 1, 3.5, 0, &e, err, sizeof err);
    CHECK(rc == BHL_OK);
    report("dump empty", &e);
    double q_pump = M->hyd.pump.displacement * M->hyd.engine.curve_speed[M->hyd.engine.n_curve - 1];
    double t_fill = (b->stroke - b->rod_cushion.length) * b->area_head / q_pump;
    CHECK(e.t_entry > 0 && e.t_entry < t_fill);
    CHECK(e.axial_peak < design_force());

    /* the same dump without the cushion: the stop takes it all (the problem it solves) */
    bhl_model *nc = malloc(sizeof *nc);
    if (!nc) return;
    *nc = *M;
    nc->hyd.bucket.rod_cushion.enabled = 0;
    bhl_feel_dump u;
    rc = bhl_feel_dump_run(nc, 1000, top, 0.002, 1.0, 1, 2.5, 0, &u, err, sizeof err);
    CHECK(rc == BHL_OK);
    report("dump 1000 kg, no cushion", &u);
    CHECK(u.axial_peak > 5 * r.axial_peak);
    CHECK(largest_pin(&u, NULL) > 5 * largest_pin(&r, NULL));
    free(nc);
}

static void test_own(void)
{
    char err[1024];
    bhl_feel_dump r;
    int rc = bhl_feel_dump_run(M, 1500, 0.6, 0.288, 0.0, 1, 2.5, 0, &r, err, sizeof err);
    CHECK(rc == BHL_OK);
    if (rc != BHL_OK) {
        fprintf(stderr, "own weight: %s\n", err);
        return;
    }
    report("dump 1500 kg at idle", &r);
    check_energy(&r, 1500);
    check_orifice(&r, 1);
    CHECK(r.axial_peak < design_force());
}

static void test_curl(void)
{
    char err[1024];
    bhl_feel_dump r;
    double low = M->mech.lift.initial_extension;
    int rc = bhl_feel_dump_run(M, 1000, low, 0.288, 1.0, 0, 2.0, 0, &r, err, sizeof err);
    CHECK(rc == BHL_OK);
    if (rc != BHL_OK) {
        fprintf(stderr, "curl: %s\n", err);
        return;
    }
    report("curl 1000 kg", &r);
    /* the pump drives the piston in at the relief: the head side holds the rod side's relief
     * pressure less the load's pull, and the piston creeps at the end area's law (by hand) */
    const bhl_cylinder *b = &M->hyd.bucket;
    const bhl_relief_point *rp = NULL;
    bhl_relief_point op;
    if (bhl_relief_operating_point(M, &op) == 0) rp = &op;
    CHECK(rp != NULL);
    if (!rp) return;
    double p_head = (rp->p_inlet * b->area_rod - pull(low, 0.0, 1000)) / b->area_head;
    double v_hand = M->hyd.orifice.cd * b->head_cushion.end_area *
                    sqrt(2 * p_head / M->hyd.fluid.density) / b->area_head;
    printf("  stop reached at %.1f mm/s; by hand %.1f mm/s at %.0f bar in the head side\n",
           fabs(r.v_stop) * 1e3, v_hand * 1e3, p_head / 1e5);
    CHECK_REL(fabs(r.v_stop), v_hand, 0.15);
    CHECK(r.axial_peak < design_force());
    /* without the cushion the stop took it at the pump-fill speed */
    bhl_model *nc = malloc(sizeof *nc);
    if (!nc) return;
    *nc = *M;
    nc->hyd.bucket.head_cushion.enabled = 0;
    bhl_feel_dump u;
    rc = bhl_feel_dump_run(nc, 1000, low, 0.288, 1.0, 0, 2.0, 0, &u, err, sizeof err);
    CHECK(rc == BHL_OK);
    report("curl 1000 kg, no cushion", &u);
    CHECK(u.axial_peak > 3 * design_force());
    free(nc);
}

/* halving the step: the cushion's peaks converge */
static void test_converge(void)
{
    char err[1024];
    double top = M->hyd.lift.stroke - 0.01;
    bhl_feel_dump a, b;
    int rc = bhl_feel_dump_run(M, 1000, top, 0.3, 1.0, 1, 1.5, 1e-3, &a, err, sizeof err);
    CHECK(rc == BHL_OK);
    rc = bhl_feel_dump_run(M, 1000, top, 0.3, 1.0, 1, 1.5, 0.5e-3, &b, err, sizeof err);
    CHECK(rc == BHL_OK);
    report("1 ms", &a);
    report("0.5 ms", &b);
    CHECK_REL(b.p_peak, a.p_peak, 0.03);
    CHECK_REL(b.axial_peak, a.axial_peak, 0.03);
    CHECK_REL(largest_pin(&b, NULL), largest_pin(&a, NULL), 0.03);
    for (int j = 0; j < M->mech.n_joints; j++)
        if (M->mech.joints[j].type == BHL_REVOLUTE) CHECK_REL(b.pin_peak[j], a.pin_peak[j], 0.03);
}

int main(int argc, char **argv)
{
    char err[1024];
    M = bhl_model_load(SRC "/assets/machines/hmk102b.json", err, sizeof err);
    if (!M) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    static const struct {
        const char *name;
        void (*fn)(void);
    } parts[] = {
        {"dump", test_dump}, {"own", test_own}, {"curl", test_curl}, {"converge", test_converge}};
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++) {
        int run = argc < 2;
        for (int k = 1; k < argc; k++) run |= !strcmp(argv[k], parts[i].name);
        if (run) parts[i].fn();
    }
    bhl_model_free(M);
    return CHECK_DONE();
}
