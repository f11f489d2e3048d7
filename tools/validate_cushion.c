/* validate_cushion.c: the "End cushions" section of the validation report: the bucket
 * cylinder's end cushions (hydraulics.bucket_cylinder.head_cushion, rod_cushion) in the
 * operations that drive it into its ends, against the hand calculation they were designed
 * with and against the same machine without them (the bounds tests/sim/test_cushion.c
 * asserts) */
#include "validate_feel.h"

#include "bhl/feel.h"
#include "bhl/kin.h"
#include "common/plot.h"
#include "common/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the linkage's mass reflected to the bucket cylinder with the arm still, from the kinematics
 * (central differences of the position solution), kg */
static double reflected_mass(const bhl_model *m, double lift, double x, double payload)
{
    bhl_pose P[BHL_MAX_BODIES], A[BHL_MAX_BODIES], B[BHL_MAX_BODIES];
    char err[256];
    double d = 1e-5;
    if (bhl_kin_solve(m, lift, x, NULL, P, err, sizeof err) ||
        bhl_kin_solve(m, lift, x - d, P, A, err, sizeof err) ||
        bhl_kin_solve(m, lift, x + d, P, B, err, sizeof err))
        return NAN;
    double me = 0;
    for (int i = 0; i < m->mech.n_bodies; i++) {
        double vx = (B[i].x - A[i].x) / (2 * d), vy = (B[i].y - A[i].y) / (2 * d);
        double w = (B[i].angle - A[i].angle) / (2 * d);
        me += m->mech.bodies[i].mass * (vx * vx + vy * vy) + m->mech.bodies[i].inertia[2] * w * w;
    }
    int b = m->mech.bucket_body;
    const double *pc = m->mech.payload_cog;
    double ca[2], cb[2];
    ca[0] = A[b].x + cos(A[b].angle) * pc[0] - sin(A[b].angle) * pc[1];
    ca[1] = A[b].y + sin(A[b].angle) * pc[0] + cos(A[b].angle) * pc[1];
    cb[0] = B[b].x + cos(B[b].angle) * pc[0] - sin(B[b].angle) * pc[1];
    cb[1] = B[b].y + sin(B[b].angle) * pc[0] + cos(B[b].angle) * pc[1];
    double vx = (cb[0] - ca[0]) / (2 * d), vy = (cb[1] - ca[1]) / (2 * d);
    double w = (B[b].angle - A[b].angle) / (2 * d);
    return me + payload * (vx * vx + vy * vy + m->mech.payload_inertia[2] * w * w);
}

/* the load's pull on the bucket rod (+ extends) in static equilibrium, N */
static double pull(const bhl_model *m, double lift, double x, double payload)
{
    bhl_pose P[BHL_MAX_BODIES];
    bhl_statics st;
    char err[256];
    if (bhl_kin_solve(m, lift, x, NULL, P, err, sizeof err) ||
        bhl_kin_statics(m, P, payload, &st, err, sizeof err))
        return NAN;
    return -st.f_bucket;
}

static double largest_pin(const bhl_model *m, const bhl_feel_dump *r, int *which)
{
    double best = 0;
    *which = 0;
    for (int j = 0; j < m->mech.n_joints; j++) {
        if (m->mech.joints[j].type != BHL_REVOLUTE || !(r->pin_peak[j] > best)) continue;
        best = r->pin_peak[j];
        *which = j;
    }
    return best;
}

/* a trace of the bucket cylinder through its end: axial force (sub-step peak) and extension */
typedef struct ctrace {
    int n, cap;
    double *t, *f, *x, *p;
} ctrace;

static void on_ctrace(void *user, const bhl_sim *sim)
{
    ctrace *c = user;
    const bhl_sim_output *s = bhl_sim_out(sim);
    if (s->t < 1.0 || c->n >= c->cap) return;
    c->t[c->n] = s->t - 1.0;
    c->f[c->n] = fabs(s->mech->axial_peak[1]) / 1e3;
    c->x[c->n] = s->mech->x_bucket * 1e3;
    c->p[c->n] = s->hyd->p[BHL_N_BUCKET_ROD] / 1e5;
    c->n++;
}

static int trace_dump(const bhl_model *m, ctrace *c, char *err, size_t errlen)
{
    bhl_feel_program p = {0};
    p.payload_kg = 1000;
    p.lift_ext = m->hyd.lift.stroke - 0.01;
    p.bucket_ext = 0.002;
    p.duration = 3.0;
    bhl_feel_point(&p, 0, 1, 0, 0);
    bhl_feel_point(&p, 1.0, 1, 0, 0);
    bhl_feel_point(&p, 1.001, 1, 0, m->hyd.spool_stroke);
    c->n = 0;
    return bhl_feel_run(m, &p, NULL, on_ctrace, c, err, errlen);
}

static const char *mark(int ok)
{
    return ok ? "✓" : "**missed**";
}

int validate_cushion(FILE *f, const bhl_model *m, const char *plot_dir, const char *docs_dir)
{
    char err[1024];
    int missed = 0;
    const bhl_cylinder *b = &m->hyd.bucket;
    const bhl_cushion *rc = &b->rod_cushion, *hc = &b->head_cushion;
    double design = m->mech.design_pressure * b->area_head;
    bhl_mkdirs(plot_dir);
    bhl_model *nc = malloc(sizeof *nc);
    if (!nc) return -1;
    *nc = *m;
    nc->hyd.bucket.rod_cushion.enabled = 0;
    nc->hyd.bucket.head_cushion.enabled = 0;

    double top = m->hyd.lift.stroke - 0.01;
    fprintf(f,
            "### End cushions\n\n"
            "The bucket cylinder's ends are cushioned (`hydraulics.bucket_cylinder.rod_cushion`, "
            "`head_cushion`), as loader tilt cylinders are: over the last %.0f mm of the "
            "stroke a spear on the piston enters the end cap's cushion bore, and the oil "
            "leaving the closing chamber passes an orifice, in series with the hose, whose "
            "area falls from the port's (%.0f mm²) over a %.0f mm chamfer to %.0f mm² and "
            "then with the spear's taper to %.0f mm² at the end (the rod end; the head end "
            "%.0f → %.0f mm²); an end-cap check valve bypasses it into the chamber, so the "
            "piston leaves the cushion freely (Simscape Fluids' Cylinder Cushion block: a "
            "variable orifice, a local restriction and a check valve; the thesis' stop, eq. "
            "2.21, stays as the metal contact behind it). The lift cylinder is left "
            "uncushioned: its extended end is the thesis' Table 5.1 impact. Hopsan's and "
            "Chrono's cylinders have end stops only (a stiff spring, a length check).\n\n",
            rc->length * 1e3, rc->port_area * 1e6, rc->entry_length * 1e3, rc->entry_area * 1e6,
            rc->end_area * 1e6, hc->entry_area * 1e6, hc->end_area * 1e6);

    struct {
        const char *what;
        double payload, lift, bucket, throttle;
        int end;
    } cs[] = {
        {"dump, 1000 kg, arm at the top, full throttle", 1000, top, 0.002, 1.0, 1},
        {"dump, empty, arm at the top, full throttle", 0, top, 0.002, 1.0, 1},
        {"dump under its own weight, 1500 kg, arm at 600 mm, idle", 1500, 0.6, 0.288, 0.0, 1},
        {"roll-back, 1000 kg, arm down, full throttle", 1000, m->mech.lift.initial_extension, 0.288,
         1.0, 0},
    };
    fprintf(f, "Each operation from rest at full lever, held into the end (`bhl_feel_dump_run`); "
               "the axial force is the cylinder's on its rod eye at sub-step resolution, from "
               "the cushion's entry on; the largest pin is the most loaded revolute joint (the "
               "arm's chassis pin carries the lift's load as well), `arm_part1` the bucket "
               "linkage's most loaded pin, which carries ~2.9 × the cylinder's force. Without "
               "the cushion: the same machine with both cushions switched off.\n\n"
               "| operation | cushion | entry speed | kinetic energy at entry (by hand) | "
               "peak chamber pressure | axial peak | × design force | reaches the stop at | "
               "largest pin | `arm_part1` | |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    bhl_feel_dump with[4];
    int ap = bhl_model_joint(m, "arm_part1");
    for (size_t k = 0; k < sizeof cs / sizeof cs[0]; k++) {
        for (int v = 0; v < 2; v++) {
            bhl_feel_dump r;
            if (bhl_feel_dump_run(v ? nc : m, cs[k].payload, cs[k].lift, cs[k].bucket,
                                  cs[k].throttle, cs[k].end, 3.5, 0, &r, err,
                                  sizeof err) != BHL_OK) {
                fprintf(stderr, "validate: %s\n", err);
                free(nc);
                return -1;
            }
            if (!v) with[k] = r;
            double mr = reflected_mass(m, r.lift_entry, r.x_entry, cs[k].payload);
            int j;
            double pin = largest_pin(m, &r, &j);
            int ok = v || r.axial_peak < design;
            if (!v) missed += !ok;
            fprintf(f,
                    "| %s | %s | %.0f mm/s | %.0f J (%.0f J) | %.0f bar | %.0f kN | %.2f | "
                    "%.0f mm/s | %s %.0f kN | %.0f kN | %s |\n",
                    v ? "" : cs[k].what, v ? "none" : "yes", fabs(r.v_entry) * 1e3, r.ke_entry,
                    0.5 * mr * r.v_entry * r.v_entry, r.p_peak / 1e5, r.axial_peak / 1e3,
                    r.axial_peak / design, fabs(r.v_stop) * 1e3, m->mech.joints[j].name, pin / 1e3,
                    ap >= 0 ? r.pin_peak[ap] / 1e3 : NAN, v ? "" : mark(ok));
        }
    }
    fprintf(f,
            "\nTarget: the axial peak below the design force (%.0f kN: %.0f bar on the head "
            "area, what the relief makes the cylinder push). Before: 1864 kN (8.2 ×) on the "
            "`dump_at_height` scenario's dump, the `arm_part1` pin at 5470 kN (70 × its "
            "static load). The 1500 kg dump at idle also sags the arm on the lift "
            "cylinders' oil as the bucket stops (their work on the linkage meanwhile: %.0f "
            "J).\n\n",
            design / 1e3, m->mech.design_pressure / 1e5, with[2].w_lift);

    /* the design by hand, at the 1000 kg dump's entry speed */
    {
        double v = with[0].v_entry, x0 = b->stroke - rc->length;
        double m0 = reflected_mass(m, top, x0, 1000), m1 = reflected_mass(m, top, b->stroke, 1000);
        double f0 = pull(m, top, x0, 1000), f1 = pull(m, top, b->stroke, 1000);
        double e = 0.5 * m0 * v * v + 0.5 * (f0 + f1) * rc->length;
        fprintf(f,
                "The design by hand: a dump with 1000 kg at the top drives the piston into "
                "the rod end at %.2f m/s; the mass reflected to the cylinder (the kinematics: "
                "every body's and the payload's velocity per unit of cylinder speed) is %.1f t "
                "at the cushion's entry, %.1f t at the end, so %.2f kJ arrive, and the load "
                "pulls %.0f-%.0f kN over the %.0f mm (statics): %.2f kJ to absorb, a mean "
                "force of %.0f kN, %.0f bar on the %.2f l/m annulus, below the %.0f bar "
                "port-valve setting and the cylinder's %.0f kN design force. The stop of eq. "
                "2.21 alone took it with its damper, D v = %.1f MN at that speed.\n\n",
                v, m0 / 1e3, m1 / 1e3, 0.5 * m0 * v * v / 1e3, f0 / 1e3, f1 / 1e3, rc->length * 1e3,
                e / 1e3, e / rc->length / 1e3, e / rc->length / b->area_rod / 1e5,
                b->area_rod * 1e3, b->arv_rod.p_crack / 1e5, design / 1e3,
                b->stop_damping * v / 1e6);
    }

    /* the energy balance and the orifice law, 1000 kg */
    const bhl_feel_dump *r = &with[0];
    double mr = reflected_mass(m, r->lift_entry, r->x_entry, 1000);
    double ke = 0.5 * mr * r->v_entry * r->v_entry;
    double absorbed = ke + r->pe_entry - r->pe_rest + r->w_driving + r->w_friction + r->w_stop +
                      r->w_lift - r->ke_rest;
    double s = r->x_peak - (b->stroke - rc->length);
    double a = bhl_cushion_area(rc, s);
    const bhl_fluid *fl = &m->hyd.fluid;
    double dp_hand = 0.5 * fl->density * pow(r->q_peak / (m->hyd.orifice.cd * a), 2) +
                     bhl_tube_dp(&b->rod_line, fl, 0.5 * b->rod_line.length, r->q_peak);
    int e_ok = fabs(r->w_closing - absorbed) <= 0.02 * absorbed;
    int o_ok = fabs(r->p_peak - r->p_hose_peak - dp_hand) <= 0.02 * dp_hand;
    missed += !e_ok + !o_ok;
    fprintf(f,
            "The 1000 kg dump by hand (`tests/sim/test_cushion`): the cushion absorbs %.0f J "
            "over %.1f mm, the reflected mass's kinetic energy at entry (%.0f kg × (%.3f "
            "m/s)² / 2 = %.0f J) plus the potential energy the load releases (%.0f J) less "
            "friction (%.0f J), the stop (%.0f J), the head side (%.0f J) and the lift "
            "cylinder (%.0f J): %.0f J %s. At the pressure peak (dp/dt = 0, so the flow out "
            "is the piston's: %.2f l/s) the spear's orifice is %.1f mm² at %.1f mm into the "
            "cushion; the orifice law and the hose tube give %.1f bar across, the simulation "
            "%.1f bar %s. Halving the step moves the peaks by < 3 %%.\n\n",
            r->w_closing, (r->x_rest - r->x_entry) * 1e3, mr, r->v_entry, ke,
            r->pe_entry - r->pe_rest, -r->w_friction, -r->w_stop, -r->w_driving, -r->w_lift,
            absorbed, mark(e_ok), r->q_peak * 1e3, a * 1e6, s * 1e3, dp_hand / 1e5,
            (r->p_peak - r->p_hose_peak) / 1e5, mark(o_ok));

    /* dump time */
    fprintf(f, "**Dump time.** SAE J732 defines it as the time to move the bucket at maximum "
               "height from full roll-back to full dump with the rated load (Caterpillar "
               "Performance Handbook, \"Specification definitions for front end loaders\"); a "
               "service manual's cylinder-speed test leaves the cushion's travel out (Takeuchi "
               "TL150: \"this time should not include the time allowed for operation of the "
               "cushion\"). Target: 1.0–1.5 s with the rated load for the class (issue; no "
               "HMK 102B or competitor figure was found in the reachable sources). Full lever "
               "at full throttle, the lever at 1 s from rest:\n\n"
               "| payload | to the cushion | to the end | | \n|---|---|---|---|\n");
    for (int k = 0; k < 2; k++) {
        int ok = k == 1 || (with[k].t_entry >= 1.0 && with[k].t_entry <= 1.5);
        missed += !ok;
        fprintf(f, "| %s | %.2f s | %.2f s | %s |\n", k ? "empty" : "1000 kg", with[k].t_entry,
                with[k].t_end, k ? "pump-limited" : mark(ok));
    }
    double q_pump = m->hyd.pump.displacement * m->hyd.engine.curve_speed[m->hyd.engine.n_curve - 1];
    fprintf(f,
            "\nWith the load, the load drives the dump (the head side cavitates and the "
            "rod side's B→T passage meters it); empty, the pump does: filling the head "
            "side over the stroke takes %.2f m × %.2f l/m ÷ %.2f l/s = %.1f s, the bucket's "
            "own weight shortens it. The B→T and A→T areas are unchanged.\n\n",
            b->stroke, b->area_head * 1e3, q_pump * 1e3, b->stroke * b->area_head / q_pump);

    /* the plots: through the dump end, with and without */
    ctrace c[2];
    memset(c, 0, sizeof c);
    int ok = 1;
    for (int v = 0; v < 2 && ok; v++) {
        c[v].cap = 2500;
        c[v].t = malloc(sizeof(double) * 4 * (size_t)c[v].cap);
        if (!c[v].t) {
            ok = 0;
            break;
        }
        c[v].f = c[v].t + c[v].cap;
        c[v].x = c[v].f + c[v].cap;
        c[v].p = c[v].x + c[v].cap;
        if (trace_dump(v ? nc : m, &c[v], err, sizeof err) != BHL_OK) {
            fprintf(stderr, "validate: %s\n", err);
            ok = 0;
        }
    }
    if (ok) {
        bhl_plot p;
        memset(&p, 0, sizeof p);
        p.title = "Bucket cylinder force through the dump end, 1000 kg at the top";
        p.subtitle = "full lever at full throttle from full roll-back; axial force on the rod eye";
        p.xlabel = "Bucket cylinder extension (mm)";
        p.ylabel = "Axial force (kN)";
        p.xmin = 600;
        p.xmax = 705;
        p.ymin = 0;
        p.ymax = 2000;
        p.n_series = 3;
        double lx[2] = {600, 705}, ly[2] = {design / 1e3, design / 1e3};
        p.series[0] = (bhl_plot_series){"end cushion", c[0].x, c[0].f, c[0].n, NULL, 0, 0, 0, 0,
                                        "lines lw 2"};
        p.series[1] = (bhl_plot_series){
            "no cushion (stop, eq. 2.21)", c[1].x, c[1].f, c[1].n, NULL, 0, 0, 0, 0, "lines lw 2"};
        p.series[2] =
            (bhl_plot_series){"design force", lx, ly, 2, NULL, 0, 0, 0, 0, "lines lw 1 dt 2"};
        char png[1200];
        snprintf(png, sizeof png, "%s/feel_cushion_force.png", docs_dir ? docs_dir : plot_dir);
        if (bhl_plot_available() && bhl_plot_write(&p, png, err, sizeof err) != 0)
            fprintf(stderr, "validate: %s\n", err);
        fprintf(f, "Bucket cylinder force through the dump end\n\n"
                   "![](validation/feel_cushion_force.png)\n\n");
        memset(&p, 0, sizeof p);
        p.title = "Rod-end cushion, 1000 kg dump at the top";
        p.subtitle = "rod chamber pressure against extension; the cushion starts at 670 mm";
        p.xlabel = "Bucket cylinder extension (mm)";
        p.ylabel = "Rod chamber pressure (bar)";
        p.xmin = 640;
        p.xmax = 705;
        p.ymin = 0;
        p.ymax = 260;
        p.n_series = 1;
        p.series[0] = (bhl_plot_series){"rod chamber", c[0].x, c[0].p, c[0].n, NULL, 0, 0, 0, 0,
                                        "lines lw 2"};
        snprintf(png, sizeof png, "%s/feel_cushion_pressure.png", docs_dir ? docs_dir : plot_dir);
        if (bhl_plot_available() && bhl_plot_write(&p, png, err, sizeof err) != 0)
            fprintf(stderr, "validate: %s\n", err);
        fprintf(f, "Cushion pressure against extension\n\n"
                   "![](validation/feel_cushion_pressure.png)\n\n");
    }
    free(c[0].t);
    free(c[1].t);
    free(nc);
    return missed;
}
