/* kinematics: the loader linkage designer.  Solves the kinematics of the machine description
 * over the lift stroke (bucket cylinder at its initial length) and over the bucket stroke at
 * several lift heights, checks every geometry requirement of the linkage (PASS/FAIL with the
 * measured value), prints the statics at the initial position and the thesis' static design
 * loads (eq. 5.1-5.3, Table 5.1), and plots the bucket COG path and bucket angle.
 *
 *   kinematics [--plot DIR] [--table] [MACHINE.json]
 *
 * Exit status 0 when every requirement passes, 1 otherwise, 2 on bad input. */
#include "bhl/bhl.h"
#include "bhl/kin.h"
#include "bhl/model.h"
#include "bhl/units.h"
#include "common/plot.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RAD_TO_DEG (180.0 / M_PI)
#define N_LIFT     121 /* points over the lift stroke */
#define N_BUCKET   71  /* points over the bucket stroke at each lift height */
#define N_HEIGHTS  6   /* lift heights of the bucket sweeps */

/* geometry requirements (issue 3) */
#define REQ_STROKE_MIN_MM        600.0
#define REQ_STROKE_MAX_MM        700.0
#define REQ_COG_X_MIN_MM         2200.0
#define REQ_COG_X_MAX_MM         3000.0
#define REQ_COG_Y_START_MAX_MM   -800.0
#define REQ_COG_Y_END_MIN_MM     2000.0
#define REQ_ATTITUDE_DEG         15.0
#define REQ_LIFT_AXIS_DEG        53.0 /* thesis Table 5.1: atan(230.9 / 173.5) */
#define REQ_LIFT_AXIS_TOL_DEG    2.0
#define REQ_TRANSMISSION_MIN_DEG 20.0 /* no toggle or lock-up over the bucket stroke */
#define INFO_ROLLBACK_DEG        35.0
#define INFO_DUMP_DEG            45.0

static int n_fail = 0;

static void req(int ok, const char *what, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void req(int ok, const char *what, const char *fmt, ...)
{
    char buf[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    printf("  %s  %-44s %s\n", ok ? "PASS" : "FAIL", what, buf);
    if (!ok) n_fail++;
}

/* world position of a named joint's pin (side 0) at these poses; 0 if absent */
static int pin(const bhl_model *m, const bhl_pose *q, const char *name, double p[2])
{
    int j = bhl_model_joint(m, name);
    if (j < 0) return 0;
    bhl_kin_pin(m, q, j, m->mech.joints[j].body[0] < 0 ? 1 : 0, p);
    return 1;
}

/* the angle between lines a-c and b-c at their shared pin c, folded to [0, 90] deg: 0 is a
 * toggle (the links in line), 90 the best transmission */
static double transmission(const bhl_model *m, const bhl_pose *q, const char *a, const char *b,
                           const char *c)
{
    double pa[2], pb[2], pc[2];
    if (!pin(m, q, a, pa) || !pin(m, q, b, pb) || !pin(m, q, c, pc)) return NAN;
    double u[2] = {pa[0] - pc[0], pa[1] - pc[1]}, v[2] = {pb[0] - pc[0], pb[1] - pc[1]};
    double ang = fabs(atan2(u[0] * v[1] - u[1] * v[0], u[0] * v[0] + u[1] * v[1])) * RAD_TO_DEG;
    return ang > 90 ? 180 - ang : ang;
}

/* the four-bar loops of the design and the pins that name their transmission angles */
typedef struct loop_def {
    const char *label, *a, *b, *c;
} loop_def;
static const loop_def loops[] = {
    {"lift cylinder / arm at liftrod_arm", "chassis_liftbore", "chassis_arm", "liftrod_arm"},
    {"part 4 / part 1 at part4_part1", "chassis_part4", "arm_part1", "part4_part1"},
    {"bucket cyl / part 2 at bucketrod_part2", "part1_bucketbore", "arm_part2", "bucketrod_part2"},
    {"part 3 / part 2 at part2_part3", "part3_bucket", "arm_part2", "part2_part3"},
    {"part 3 / bucket at part3_bucket", "part2_part3", "arm_bucket", "part3_bucket"},
};
#define N_LOOPS ((int)(sizeof loops / sizeof loops[0]))

int main(int argc, char **argv)
{
    const char *path = "assets/machines/hmk102b.json", *plot_dir = NULL;
    int table = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--plot") == 0 && i + 1 < argc)
            plot_dir = argv[++i];
        else if (strcmp(argv[i], "--table") == 0)
            table = 1;
        else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: kinematics [--plot DIR] [--table] [MACHINE.json]\n");
            return 2;
        } else
            path = argv[i];
    }
    char err[BHL_ERRLEN];
    bhl_model *m = bhl_model_load(path, err, sizeof err);
    if (!m) {
        fprintf(stderr, "kinematics: %s\n", err);
        return 2;
    }
    const bhl_mechanism *me = &m->mech;
    const int nb = me->n_bodies, bk = me->bucket_body, arm = me->arm_body;
    const double payload = me->rated_payload;
    const double s_lift = me->lift.stroke, s_bucket = me->bucket.stroke;
    const double e_b0 = me->bucket.initial_extension, e_l0 = me->lift.initial_extension;
    bhl_pose q0[BHL_MAX_BODIES], q[BHL_MAX_BODIES], g[BHL_MAX_BODIES];
    bhl_kin_initial(m, q0);
    printf("machine %s (%s)\n", m->name, path);
    printf("bodies %d, joints %d, degrees of freedom %d\n", nb, me->n_joints, bhl_kin_dof(m));

    /* ---- the lift: bucket cylinder at its initial length */
    static double le[N_LIFT], att[N_LIFT], cx[2][N_LIFT], cy[2][N_LIFT], res[N_LIFT];
    double axis_full = 0, arm_swing = 0, min_tr_lift[N_LOOPS];
    for (int k = 0; k < N_LOOPS; k++) min_tr_lift[k] = 90;
    memcpy(g, q0, sizeof q0);
    if (table)
        printf("\n lift_mm  arm_deg  bucket_deg  cog_x_mm  cog_y_mm  cogP_x_mm  cogP_y_mm  "
               "axis_deg  residual_m\n");
    for (int i = 0; i < N_LIFT; i++) {
        double e = e_l0 + (s_lift - e_l0) * i / (N_LIFT - 1);
        if (bhl_kin_solve(m, e, e_b0, g, q, err, sizeof err)) {
            fprintf(stderr, "kinematics: %s\n", err);
            return 1;
        }
        memcpy(g, q, sizeof q);
        le[i] = e / BHL_M_PER_MM;
        att[i] = (q[bk].angle - q0[bk].angle) * RAD_TO_DEG;
        res[i] = bhl_kin_residual(m, q);
        for (int p = 0; p < 2; p++) {
            double c[2];
            bhl_kin_bucket_cog(m, q, p ? payload : 0.0, c);
            cx[p][i] = c[0] / BHL_M_PER_MM;
            cy[p][i] = c[1] / BHL_M_PER_MM;
        }
        double pb[2], pr[2];
        bhl_kin_pin(m, q, me->lift.base_joint, 1, pb);
        bhl_kin_pin(m, q, me->lift.rod_joint, 0, pr);
        axis_full = atan2(pr[1] - pb[1], pr[0] - pb[0]) * RAD_TO_DEG;
        arm_swing = (q[arm].angle - q0[arm].angle) * RAD_TO_DEG;
        for (int k = 0; k < 2; k++)
            min_tr_lift[k] =
                fmin(min_tr_lift[k], transmission(m, q, loops[k].a, loops[k].b, loops[k].c));
        if (table && i % 10 == 0)
            printf("%8.1f %8.2f %11.2f %9.1f %9.1f %10.1f %10.1f %9.2f %11.2e\n", le[i],
                   (q[arm].angle - q0[arm].angle) * RAD_TO_DEG, att[i], cx[0][i], cy[0][i],
                   cx[1][i], cy[1][i], axis_full, res[i]);
    }
    bhl_pose q_top[BHL_MAX_BODIES];
    memcpy(q_top, q, sizeof q);

    /* ---- the bucket stroke at several lift heights */
    double min_tr[N_LOOPS], rollback_ground = 0, dump_top = 0, att_lo = 0, att_hi = 0;
    for (int k = 0; k < N_LOOPS; k++) min_tr[k] = 90;
    int stroke_ok = 1;
    printf(
        "\nbucket stroke at lift heights (bucket angle change from the initial position, deg):\n");
    printf("  lift_mm  at_0_mm  at_initial  at_stroke  min_transmission_deg\n");
    for (int h = 0; h < N_HEIGHTS; h++) {
        double el = s_lift * h / (N_HEIGHTS - 1);
        if (h == 1) el = e_l0;
        double a_start = NAN, a_end = NAN, a_init = NAN, mt = 90;
        memcpy(g, q0, sizeof q0);
        if (bhl_kin_solve(m, el, e_b0, g, g, err, sizeof err)) {
            printf("  %7.1f  cannot assemble: %s\n", el / BHL_M_PER_MM, err);
            stroke_ok = 0;
            continue;
        }
        a_init = (g[bk].angle - q0[bk].angle) * RAD_TO_DEG;
        bhl_pose start[BHL_MAX_BODIES];
        memcpy(start, g, sizeof g);
        /* from the initial length down to 0, then up to the stroke */
        for (int dir = 0; dir < 2; dir++) {
            memcpy(g, start, sizeof g);
            for (int i = 0; i <= N_BUCKET; i++) {
                double eb = dir == 0 ? e_b0 * (1.0 - (double)i / N_BUCKET)
                                     : e_b0 + (s_bucket - e_b0) * i / N_BUCKET;
                if (bhl_kin_solve(m, el, eb, g, q, err, sizeof err)) {
                    printf("  %7.1f  bucket stroke blocked at %.1f mm: %s\n", el / BHL_M_PER_MM,
                           eb / BHL_M_PER_MM, err);
                    stroke_ok = 0;
                    break;
                }
                memcpy(g, q, sizeof q);
                for (int k = 2; k < N_LOOPS; k++) {
                    double t = transmission(m, q, loops[k].a, loops[k].b, loops[k].c);
                    min_tr[k] = fmin(min_tr[k], t);
                    mt = fmin(mt, t);
                }
                for (int k = 0; k < 2; k++)
                    min_tr[k] =
                        fmin(min_tr[k], transmission(m, q, loops[k].a, loops[k].b, loops[k].c));
                double a = (q[bk].angle - q0[bk].angle) * RAD_TO_DEG;
                att_lo = fmin(att_lo, a);
                att_hi = fmax(att_hi, a);
                if (i == N_BUCKET) {
                    if (dir == 0) a_start = a;
                    if (dir == 1) a_end = a;
                }
            }
        }
        if (h == 1) rollback_ground = a_start;
        if (h == N_HEIGHTS - 1) dump_top = a_end;
        printf("  %7.1f  %7.1f  %10.1f  %9.1f  %8.1f\n", el / BHL_M_PER_MM, a_start, a_init, a_end,
               mt);
    }
    for (int k = 0; k < 2; k++) min_tr[k] = fmin(min_tr[k], min_tr_lift[k]);

    /* ---- requirements */
    printf("\nrequirements:\n");
    req(bhl_kin_dof(m) == 2, "degrees of freedom (thesis §3)",
        "%d (12 revolute + 2 prismatic, %d bodies)", bhl_kin_dof(m), nb);
    req(s_lift / BHL_M_PER_MM >= REQ_STROKE_MIN_MM && s_lift / BHL_M_PER_MM <= REQ_STROKE_MAX_MM,
        "lift stroke 600-700 mm (end of stroke at t ~ 7 s)",
        "%.0f mm (travel %.0f mm from %.0f mm)", s_lift / BHL_M_PER_MM,
        (s_lift - e_l0) / BHL_M_PER_MM, e_l0 / BHL_M_PER_MM);
    req(fabs(axis_full - REQ_LIFT_AXIS_DEG) <= REQ_LIFT_AXIS_TOL_DEG,
        "lift axis 53 +- 2 deg at full extension", "%.2f deg (arm swing %.1f deg)", axis_full,
        arm_swing);
    double amin = 0, amax = 0, rmax = 0;
    for (int i = 0; i < N_LIFT; i++) {
        amin = fmin(amin, att[i]);
        amax = fmax(amax, att[i]);
        rmax = fmax(rmax, res[i]);
    }
    req(amax <= REQ_ATTITUDE_DEG && amin >= -REQ_ATTITUDE_DEG,
        "bucket attitude within +-15 deg over the lift", "%.2f .. %.2f deg", amin, amax);
    req(rmax < 1e-9, "loop closure over the lift", "max residual %.1e m", rmax);
    for (int p = 0; p < 2; p++) {
        double xmin = 1e9, xmax = -1e9;
        int imax = 0;
        for (int i = 0; i < N_LIFT; i++) {
            xmin = fmin(xmin, cx[p][i]);
            if (cx[p][i] > xmax) xmax = cx[p][i], imax = i;
        }
        int rise_fall = imax > 0 && imax < N_LIFT - 1;
        char what[64];
        snprintf(what, sizeof what, "COG x rises then falls in 2200-3000 mm (%s)",
                 p ? "payload" : "empty");
        req(rise_fall && xmin >= REQ_COG_X_MIN_MM && xmax <= REQ_COG_X_MAX_MM, what,
            "%.0f -> max %.0f at %.0f mm lift -> %.0f mm (min %.0f)", cx[p][0], xmax, le[imax],
            cx[p][N_LIFT - 1], xmin);
        snprintf(what, sizeof what, "COG y from < -800 to > 2000 mm (%s)", p ? "payload" : "empty");
        req(cy[p][0] < REQ_COG_Y_START_MAX_MM && cy[p][N_LIFT - 1] > REQ_COG_Y_END_MIN_MM, what,
            "%.0f -> %.0f mm", cy[p][0], cy[p][N_LIFT - 1]);
    }
    /* the lift cylinder's own angle is its lever (info); the bucket chain must not toggle */
    double mt_all = 90;
    for (int k = 1; k < N_LOOPS; k++) mt_all = fmin(mt_all, min_tr[k]);
    req(stroke_ok && mt_all >= REQ_TRANSMISSION_MIN_DEG,
        "bucket stroke, no toggle at any lift height", "min transmission angle %.1f deg (>= %.0f)",
        mt_all, REQ_TRANSMISSION_MIN_DEG);
    for (int k = 0; k < N_LOOPS; k++)
        printf("  %s  min transmission %-40s %6.1f deg\n", k ? "    " : "info", loops[k].label,
               min_tr[k]);
    printf("  info  rollback at the ground (bucket cylinder at 0)    %.1f deg (class: >= %.0f)\n",
           rollback_ground, INFO_ROLLBACK_DEG);
    printf("  info  dump at full height (bucket cylinder at stroke)  %.1f deg (class: >= %.0f)\n",
           -dump_top, INFO_DUMP_DEG);
    printf("  info  bucket angle range over all strokes              %.1f .. %.1f deg\n", att_lo,
           att_hi);

    /* ---- statics */
    bhl_statics st;
    printf("\nstatics at the initial position (holding):\n");
    for (int p = 0; p < 2; p++) {
        if (bhl_kin_statics(m, q0, p ? payload : 0.0, &st, err, sizeof err)) {
            fprintf(stderr, "kinematics: %s\n", err);
            return 1;
        }
        int j1 = bhl_model_joint(m, "chassis_arm"), j2 = bhl_model_joint(m, "liftrod_arm");
        printf("  payload %6.0f kg: lift %8.1f N (head %6.1f bar), bucket %8.1f N, F1 %8.1f N, "
               "F2 %8.1f N\n",
               p ? payload : 0.0, st.f_lift, st.f_lift / m->hyd.lift.area_head / 1e5, st.f_bucket,
               hypot(st.pin[j1][0], st.pin[j1][1]), hypot(st.pin[j2][0], st.pin[j2][1]));
    }
    double f_design = me->design_pressure * m->hyd.lift.area_head;
    if (bhl_kin_statics_design(m, q_top, payload, f_design, &st, err, sizeof err) == 0) {
        int j1 = bhl_model_joint(m, "chassis_arm"), j2 = bhl_model_joint(m, "liftrod_arm");
        /* the thesis reports the load on the chassis pin and on the rod eye as magnitudes */
        double f1x = st.pin[j1][0], f1y = st.pin[j1][1], f2x = st.pin[j2][0], f2y = st.pin[j2][1];
        printf(
            "\nstatic design loads at full extension (eq. 5.1-5.3: lift force %.1f kN = %.0f bar "
            "x %.5f m^2):\n",
            f_design / 1e3, me->design_pressure / 1e5, m->hyd.lift.area_head);
        printf("  vertical load held at the bucket COG %.1f kN (%.0f kg incl. rated payload)\n",
               st.extra_load / 1e3, st.extra_load / me->gravity);
        printf("  F1 chassis_arm  |x| %6.1f |y| %6.1f |F| %6.1f kN at %5.1f deg (thesis 210.6, "
               "229.0, 311.1 kN at 47.4 deg)\n",
               fabs(f1x) / 1e3, fabs(f1y) / 1e3, hypot(f1x, f1y) / 1e3,
               atan2(fabs(f1y), fabs(f1x)) * RAD_TO_DEG);
        printf("  F2 liftrod_arm  |x| %6.1f |y| %6.1f |F| %6.1f kN at %5.1f deg (thesis 173.5, "
               "230.9, 288.8 kN at 53.1 deg)\n",
               fabs(f2x) / 1e3, fabs(f2y) / 1e3, hypot(f2x, f2y) / 1e3,
               atan2(fabs(f2y), fabs(f2x)) * RAD_TO_DEG);
    }

    /* ---- plots */
    if (plot_dir) {
        char png[1024];
        bhl_plot p;
        memset(&p, 0, sizeof p);
        p.title = "Bucket COG path over the lift (bucket cylinder at its initial length)";
        p.xlabel = "x from the chassis-front arm pin (mm)";
        p.ylabel = "y (mm)";
        p.xmin = 2000;
        p.xmax = 3200;
        p.ymin = -1500;
        p.ymax = 2500;
        p.series[0] =
            (bhl_plot_series){.title = "empty bucket", .x = cx[0], .y = cy[0], .n = N_LIFT};
        p.series[1] =
            (bhl_plot_series){.title = "with rated payload", .x = cx[1], .y = cy[1], .n = N_LIFT};
        p.n_series = 2;
        snprintf(png, sizeof png, "%s/kinematics_cog_path.png", plot_dir);
        if (bhl_plot_write(&p, png, err, sizeof err)) fprintf(stderr, "kinematics: %s\n", err);
        memset(&p, 0, sizeof p);
        p.title = "Bucket angle change over the lift (self-levelling)";
        p.xlabel = "lift cylinder extension (mm)";
        p.ylabel = "bucket angle change (deg)";
        p.ymin = -20;
        p.ymax = 20;
        p.series[0] = (bhl_plot_series){
            .title = "bucket body angle - initial", .x = le, .y = att, .n = N_LIFT};
        p.n_series = 1;
        snprintf(png, sizeof png, "%s/kinematics_bucket_angle.png", plot_dir);
        if (bhl_plot_write(&p, png, err, sizeof err))
            fprintf(stderr, "kinematics: %s\n", err);
        else
            printf("\nplots: %s/kinematics_cog_path.png, %s/kinematics_bucket_angle.png\n",
                   plot_dir, plot_dir);
    }
    printf("\n%d requirement(s) failed\n", n_fail);
    bhl_model_free(m);
    return n_fail ? 1 : 0;
}
