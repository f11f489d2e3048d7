/* test_kin: kinematics and statics of the machine description's linkage against independent
 * computations: loop closure, the arm angle from the lift triangle (law of cosines), every rigid
 * body keeping its pin distances, the geometry requirements of the design, and the free-body
 * statics against virtual work (cylinder force = sum m g dy/dL by finite differences of the
 * positions) and against the total weight carried by the chassis pins. */
#include "bhl/bhl.h"
#include "bhl/kin.h"
#include "bhl/model.h"
#include "check.h"

#include <stdio.h>
#include <string.h>

#define MACHINE BHL_SOURCE_DIR "/assets/machines/hmk102b.json"
#define N_LIFT  61
#define FD_STEP 1e-5 /* finite-difference step of a cylinder extension, m */
#define VW_REL  5e-3 /* virtual work agreement, 0.5 % */

static int joint(const bhl_model *m, const char *name)
{
    int j = bhl_model_joint(m, name);
    CHECK(j >= 0);
    return j < 0 ? 0 : j;
}

/* every pin of every body sits where the body's initial geometry puts it: distances between a
 * body's pins are those at the initial position, and shared pins coincide */
static double rigid_error(const bhl_model *m, const bhl_pose *q)
{
    const bhl_mechanism *me = &m->mech;
    double worst = 0;
    for (int a = 0; a < me->n_joints; a++) {
        if (me->joints[a].type != BHL_REVOLUTE) continue;
        double p0[2], p1[2];
        bhl_kin_pin(m, q, a, 0, p0);
        bhl_kin_pin(m, q, a, 1, p1);
        worst = fmax(worst, hypot(p0[0] - p1[0], p0[1] - p1[1]));
        for (int b = a + 1; b < me->n_joints; b++)
            for (int sa = 0; sa < 2; sa++)
                for (int sb = 0; sb < 2; sb++) {
                    const bhl_joint *ja = &me->joints[a], *jb = &me->joints[b];
                    if (jb->type != BHL_REVOLUTE || ja->body[sa] != jb->body[sb] ||
                        ja->body[sa] < 0)
                        continue;
                    double pa[2], pb[2];
                    bhl_kin_pin(m, q, a, sa, pa);
                    bhl_kin_pin(m, q, b, sb, pb);
                    double d = hypot(pa[0] - pb[0], pa[1] - pb[1]);
                    double d0 = hypot(ja->pos[0] - jb->pos[0], ja->pos[1] - jb->pos[1]);
                    worst = fmax(worst, fabs(d - d0));
                }
    }
    return worst;
}

/* potential energy of the linkage and payload, J */
static double potential(const bhl_model *m, const bhl_pose *q, double payload)
{
    double v = 0, c[2];
    for (int b = 0; b < m->mech.n_bodies; b++)
        v += m->mech.bodies[b].mass * m->mech.gravity * q[b].y;
    bhl_kin_bucket_cog(m, q, 0, c);
    double cp[2];
    bhl_kin_bucket_cog(m, q, payload, cp);
    /* payload COG from the combined COG: (mb c + mp p) / (mb + mp) */
    double mb = m->mech.bodies[m->mech.bucket_body].mass;
    double py = ((mb + payload) * cp[1] - mb * c[1]) / (payload > 0 ? payload : 1);
    return v + payload * m->mech.gravity * (payload > 0 ? py : 0);
}

static void solve(const bhl_model *m, double el, double eb, const bhl_pose *g, bhl_pose *q)
{
    char err[BHL_ERRLEN];
    int rc = bhl_kin_solve(m, el, eb, g, q, err, sizeof err);
    CHECK(rc == 0);
    if (rc) fprintf(stderr, "%s\n", err);
}

int main(void)
{
    char err[BHL_ERRLEN];
    bhl_model *m = bhl_model_load(MACHINE, err, sizeof err);
    CHECK(m != NULL);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return CHECK_DONE();
    }
    const bhl_mechanism *me = &m->mech;
    const int bk = me->bucket_body, arm = me->arm_body;
    CHECK(bhl_kin_dof(m) == 2);
    CHECK(me->n_bodies == 10);
    int nrev = 0, npri = 0;
    for (int j = 0; j < me->n_joints; j++) {
        if (me->joints[j].type == BHL_REVOLUTE)
            nrev++;
        else
            npri++;
    }
    CHECK(nrev == 12 && npri == 2);

    /* lift stroke 600-700 mm */
    CHECK_RANGE(me->lift.stroke, 0.600, 0.700);
    bhl_pose q0[BHL_MAX_BODIES], q[BHL_MAX_BODIES], g[BHL_MAX_BODIES];
    bhl_kin_initial(m, q0);
    CHECK(bhl_kin_residual(m, q0) < 1e-12);
    CHECK_NEAR(bhl_kin_extension(m, q0, 0), me->lift.initial_extension, 1e-9);
    CHECK_NEAR(bhl_kin_extension(m, q0, 1), me->bucket.initial_extension, 1e-9);

    /* the lift triangle (chassis pin O, lift base pin, lift rod pin on the arm) */
    int jo = joint(m, "chassis_arm"), jb = joint(m, "chassis_liftbore"),
        jr = joint(m, "liftrod_arm");
    const double *O = me->joints[jo].pos, *B = me->joints[jb].pos, *R = me->joints[jr].pos;
    double a = hypot(B[0] - O[0], B[1] - O[1]), b = hypot(R[0] - O[0], R[1] - O[1]);
    double th0 =
        acos((a * a + b * b - pow(me->lift.closed_length + me->lift.initial_extension, 2)) /
             (2 * a * b));
    memcpy(g, q0, sizeof q0);
    double xmin[2] = {1e9, 1e9}, xmax[2] = {-1e9, -1e9}, att_max = 0, res_max = 0, rig_max = 0;
    int imax[2] = {0, 0};
    double y_first[2] = {0, 0}, y_last[2] = {0, 0}, axis = 0;
    for (int i = 0; i < N_LIFT; i++) {
        double el = me->lift.initial_extension +
                    (me->lift.stroke - me->lift.initial_extension) * i / (N_LIFT - 1);
        solve(m, el, me->bucket.initial_extension, g, q);
        memcpy(g, q, sizeof q);
        res_max = fmax(res_max, bhl_kin_residual(m, q));
        rig_max = fmax(rig_max, rigid_error(m, q));
        CHECK_NEAR(bhl_kin_extension(m, q, 0), el, 1e-10);
        /* arm rotation = change of the angle at O in the lift triangle */
        double L = me->lift.closed_length + el;
        double th = acos((a * a + b * b - L * L) / (2 * a * b));
        CHECK_NEAR(q[arm].angle - q0[arm].angle, th - th0, 1e-9);
        att_max = fmax(att_max, fabs(q[bk].angle - q0[bk].angle));
        for (int p = 0; p < 2; p++) {
            double c[2];
            bhl_kin_bucket_cog(m, q, p ? me->rated_payload : 0, c);
            if (c[0] > xmax[p]) xmax[p] = c[0], imax[p] = i;
            xmin[p] = fmin(xmin[p], c[0]);
            if (i == 0) y_first[p] = c[1];
            y_last[p] = c[1];
        }
        double pb[2], pr[2];
        bhl_kin_pin(m, q, jb, 1, pb);
        bhl_kin_pin(m, q, jr, 0, pr);
        axis = atan2(pr[1] - pb[1], pr[0] - pb[0]) * 180 / M_PI;
    }
    CHECK(res_max < 1e-9);
    CHECK(rig_max < 1e-9);
    fprintf(stderr, "lift: residual %.1e m, rigid %.1e m, attitude %.2f deg, axis %.2f deg\n",
            res_max, rig_max, att_max * 180 / M_PI, axis);
    /* the design requirements: COG path, self-levelling, lift axis (thesis Table 5.1) */
    for (int p = 0; p < 2; p++) {
        CHECK(imax[p] > 0 && imax[p] < N_LIFT - 1);
        CHECK_RANGE(xmin[p], 2.200, 3.000);
        CHECK_RANGE(xmax[p], 2.200, 3.000);
        CHECK(y_first[p] < -0.800);
        CHECK(y_last[p] > 2.000);
    }
    CHECK(att_max * 180 / M_PI <= 15.0);
    CHECK_NEAR(axis, 53.0, 2.0);

    /* the bucket stroke at the ground and at full height: assembles, closes the loops */
    for (int h = 0; h < 2; h++) {
        double el = h ? me->lift.stroke : me->lift.initial_extension;
        solve(m, el, me->bucket.initial_extension, q0, g);
        for (int i = 0; i <= 20; i++) {
            double eb = me->bucket.stroke * i / 20;
            solve(m, el, eb, g, q);
            memcpy(g, q, sizeof q);
            CHECK(bhl_kin_residual(m, q) < 1e-9);
            CHECK_NEAR(bhl_kin_extension(m, q, 1), eb, 1e-10);
        }
    }
    /* out of reach: a clear error, no crash */
    CHECK(bhl_kin_solve(m, 5.0, 0.288, NULL, q, err, sizeof err) == BHL_EINVAL);
    CHECK(strstr(err, "cannot be assembled") != NULL);

    /* statics: virtual work with and without payload, at three lift positions */
    for (int p = 0; p < 2; p++) {
        double pl = p ? me->rated_payload : 0;
        for (int k = 0; k < 3; k++) {
            double el = me->lift.initial_extension + k * 0.25;
            double eb = me->bucket.initial_extension;
            bhl_pose qp[BHL_MAX_BODIES], qm[BHL_MAX_BODIES];
            solve(m, el, eb, q0, q);
            bhl_statics s;
            CHECK(bhl_kin_statics(m, q, pl, &s, err, sizeof err) == 0);
            solve(m, el + FD_STEP, eb, q, qp);
            solve(m, el - FD_STEP, eb, q, qm);
            double f_lift = (potential(m, qp, pl) - potential(m, qm, pl)) / (2 * FD_STEP);
            solve(m, el, eb + FD_STEP, q, qp);
            solve(m, el, eb - FD_STEP, q, qm);
            double f_bucket = (potential(m, qp, pl) - potential(m, qm, pl)) / (2 * FD_STEP);
            fprintf(
                stderr,
                "payload %4.0f kg, lift %.3f m: lift %.1f N (vw %.1f), bucket %.1f N (vw %.1f)\n",
                pl, el, s.f_lift, f_lift, s.f_bucket, f_bucket);
            CHECK_REL(s.f_lift, f_lift, VW_REL);
            CHECK_REL(s.f_bucket, f_bucket, VW_REL);
            /* the chassis pins carry the whole weight (loads on the chassis from the bodies) */
            double W = pl;
            for (int b2 = 0; b2 < me->n_bodies; b2++) W += me->bodies[b2].mass;
            W *= me->gravity;
            double fx = 0, fy = 0;
            for (int j = 0; j < me->n_joints; j++) {
                if (me->joints[j].body[0] == -1) fx += s.pin[j][0], fy += s.pin[j][1];
                if (me->joints[j].body[1] == -1) fx -= s.pin[j][0], fy -= s.pin[j][1];
            }
            CHECK_NEAR(fx, 0.0, 1e-6 * W);
            CHECK_NEAR(fy, -W, 1e-6 * W);
            /* the lift rod eye carries the lift cylinder's force (its own weight aside) */
            double f2 = hypot(s.pin[jr][0], s.pin[jr][1]);
            double w_rod = me->bodies[me->lift.rod_body].mass * me->gravity;
            CHECK_NEAR(f2, fabs(s.f_lift), w_rod + 1e-6);
        }
    }

    /* design statics (eq. 5.1-5.3) at full extension: the held load by virtual work */
    {
        double el = me->lift.stroke, eb = me->bucket.initial_extension, pl = me->rated_payload;
        bhl_pose qp[BHL_MAX_BODIES], qm[BHL_MAX_BODIES];
        solve(m, el, eb, q0, q);
        double f = me->design_pressure * m->hyd.lift.area_head;
        bhl_statics s;
        CHECK(bhl_kin_statics_design(m, q, pl, f, &s, err, sizeof err) == 0);
        CHECK_NEAR(s.f_lift, f, 1e-9 * f);
        solve(m, el + FD_STEP, eb, q, qp);
        solve(m, el - FD_STEP, eb, q, qm);
        double dV = (potential(m, qp, pl) - potential(m, qm, pl)) / (2 * FD_STEP);
        double cp[2], cm[2];
        bhl_kin_bucket_cog(m, qp, pl, cp);
        bhl_kin_bucket_cog(m, qm, pl, cm);
        double dy = (cp[1] - cm[1]) / (2 * FD_STEP);
        double W = (f - dV) / dy;
        fprintf(stderr, "design: lift %.1f kN holds %.1f kN at the bucket COG (vw %.1f kN)\n",
                f / 1e3, s.extra_load / 1e3, W / 1e3);
        CHECK_REL(s.extra_load, W, VW_REL);
        /* the lift rod eye (thesis F2) is along the cylinder, ~53 deg (Table 5.1: 288.8 kN) */
        double f2 = hypot(s.pin[jr][0], s.pin[jr][1]);
        CHECK_REL(f2, f, 0.01);
        CHECK_NEAR(atan2(fabs(s.pin[jr][1]), fabs(s.pin[jr][0])) * 180 / M_PI, 53.0, 2.0);
    }
    bhl_model_free(m);
    return CHECK_DONE();
}
