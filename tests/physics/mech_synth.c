/* mech_synth.c: synthetic linkages for the mechanism tests (closed-form kinematics, free-body
 * statics by a dense linear solve); nothing here uses ODE or src/physics. */
#include "mech_synth.h"

#include "bhl/bhl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* geometry of the mini loader, m (chassis frame: boom pivot at the origin) */
static const double A_LBASE[2] = {0.35, -0.75}; /* lift cylinder base on the chassis */
/* boom frame: origin at the chassis pivot, rotated by the boom angle phi */
static const double B_LEYE[2] = {0.9, -0.18}; /* lift rod eye */
static const double B_HINGE[2] = {2.4, 0.0};  /* bucket hinge */
static const double B_BBASE[2] = {1.3, 0.22}; /* bucket cylinder base */
static const double B_COG[2] = {1.1, 0.08};   /* boom COG */
/* bucket frame: origin at the bucket hinge, rotated by the bucket angle psi */
static const double K_BEYE[2] = {0.15, 0.4}; /* bucket rod eye */
static const double K_COG[2] = {0.35, -0.2}; /* bucket COG */
/* cylinder bodies' COGs in the cylinder axis frame: bore from the base, rod from the eye */
static const double BORE_COG[2] = {0.3, 0.02};
static const double ROD_COG[2] = {-0.25, -0.01};
/* closed (zero-extension) pin-to-pin lengths and strokes */
static const double LIFT_CLOSED = 0.72, LIFT_STROKE = 0.6;
static const double BUCKET_CLOSED = 0.9, BUCKET_STROKE = 0.6;
static const double GRAVITY = 9.81;

static void rot(double a, const double v[2], double out[2])
{
    double c = cos(a), s = sin(a);
    out[0] = c * v[0] - s * v[1];
    out[1] = s * v[0] + c * v[1];
}

/* origin + R(a) v */
static void place(const double o[2], double a, const double v[2], double out[2])
{
    double r[2];
    rot(a, v, r);
    out[0] = o[0] + r[0];
    out[1] = o[1] + r[1];
}

void synth_cylinder(bhl_cylinder *c, double stroke)
{
    memset(c, 0, sizeof *c);
    c->count = 1;
    c->bore = 0.09;
    c->rod = 0.05;
    c->stroke = stroke;
    c->f_preload = 500;
    c->f_pressure = 27.5e-5; /* N/Pa: 27.5 N/bar */
    c->k_breakaway = 2.2;
    c->c_v = 20;
    c->f_viscous = 5000;
    c->v_threshold = 1e-3;
    c->stop_stiffness = 4e8;
    c->stop_damping = 4e6; /* the areas: bhl_model_compile */
}

/* closed-form position: law of cosines for the boom (lift length) and the bucket */
int ml_poses(double x1, double x2, bhl_pose p[ML_NB])
{
    double l1 = LIFT_CLOSED + x1, l2 = BUCKET_CLOSED + x2;
    /* |R(phi) b - a| = l1 */
    double ra = hypot(A_LBASE[0], A_LBASE[1]), rb = hypot(B_LEYE[0], B_LEYE[1]);
    double c1 = (rb * rb + ra * ra - l1 * l1) / (2 * ra * rb);
    if (fabs(c1) > 1) return -1;
    double phi = atan2(A_LBASE[1], A_LBASE[0]) - atan2(B_LEYE[1], B_LEYE[0]) + acos(c1);
    double b[2], c[2], d[2];
    place((double[2]){0, 0}, phi, B_LEYE, b);
    place((double[2]){0, 0}, phi, B_HINGE, c);
    place((double[2]){0, 0}, phi, B_BBASE, d);
    /* |c - d + R(psi) e| = l2 */
    double w[2] = {c[0] - d[0], c[1] - d[1]};
    double rw = hypot(w[0], w[1]), re = hypot(K_BEYE[0], K_BEYE[1]);
    double c2 = (l2 * l2 - rw * rw - re * re) / (2 * rw * re);
    if (fabs(c2) > 1) return -1;
    double psi = atan2(w[1], w[0]) - atan2(K_BEYE[1], K_BEYE[0]) + acos(c2);
    double e[2];
    place(c, psi, K_BEYE, e);
    /* bodies */
    double g[2];
    place((double[2]){0, 0}, phi, B_COG, g);
    p[ML_BOOM] = (bhl_pose){g[0], g[1], phi};
    place(c, psi, K_COG, g);
    p[ML_BUCKET] = (bhl_pose){g[0], g[1], psi};
    double th1 = atan2(b[1] - A_LBASE[1], b[0] - A_LBASE[0]);
    place(A_LBASE, th1, BORE_COG, g);
    p[ML_LBORE] = (bhl_pose){g[0], g[1], th1};
    place(b, th1, ROD_COG, g);
    p[ML_LROD] = (bhl_pose){g[0], g[1], th1};
    double th2 = atan2(e[1] - d[1], e[0] - d[0]);
    place(d, th2, BORE_COG, g);
    p[ML_BBORE] = (bhl_pose){g[0], g[1], th2};
    place(e, th2, ROD_COG, g);
    p[ML_BROD] = (bhl_pose){g[0], g[1], th2};
    return 0;
}

static void set_body(bhl_body *b, const char *name, double mass, double ixx, double iyy, double izz,
                     double ixz, const bhl_pose *p)
{
    memset(b, 0, sizeof *b);
    strncpy(b->name, name, sizeof b->name - 1);
    b->mass = mass;
    b->cog[0] = p->x;
    b->cog[1] = p->y;
    b->angle = p->angle;
    b->inertia[0] = ixx;
    b->inertia[1] = iyy;
    b->inertia[2] = izz;
    b->inertia[4] = ixz;
}

static void set_joint(bhl_joint *j, const char *name, bhl_joint_type t, int b0, int b1,
                      const double pos[2])
{
    memset(j, 0, sizeof *j);
    strncpy(j->name, name, sizeof j->name - 1);
    j->type = t;
    j->body[0] = b0;
    j->body[1] = b1;
    if (pos) j->pos[0] = pos[0], j->pos[1] = pos[1];
}

int ml_model(bhl_model *m, double x1, double x2)
{
    bhl_pose p[ML_NB];
    memset(m, 0, sizeof *m);
    if (ml_poses(x1, x2, p)) return -1;
    strcpy(m->name, "mini loader");
    bhl_mechanism *me = &m->mech;
    me->gravity = GRAVITY;
    me->density = 7850;
    me->n_bodies = ML_NB;
    set_body(&me->bodies[ML_BOOM], "boom", 800, 40, 430, 450, 5, &p[ML_BOOM]);
    set_body(&me->bodies[ML_LBORE], "lift_bore", 45, 0.2, 2.5, 2.5, 0, &p[ML_LBORE]);
    set_body(&me->bodies[ML_LROD], "lift_rod", 25, 0.1, 1.2, 1.2, 0, &p[ML_LROD]);
    set_body(&me->bodies[ML_BUCKET], "bucket", 350, 50, 40, 70, 0, &p[ML_BUCKET]);
    set_body(&me->bodies[ML_BBORE], "bucket_bore", 35, 0.2, 2.0, 2.0, 0, &p[ML_BBORE]);
    set_body(&me->bodies[ML_BROD], "bucket_rod", 20, 0.1, 1.0, 1.0, 0, &p[ML_BROD]);
    /* pins at this pose */
    double phi = p[ML_BOOM].angle, psi = p[ML_BUCKET].angle;
    double b[2], c[2], d[2], e[2];
    place((double[2]){0, 0}, phi, B_LEYE, b);
    place((double[2]){0, 0}, phi, B_HINGE, c);
    place((double[2]){0, 0}, phi, B_BBASE, d);
    place(c, psi, K_BEYE, e);
    me->n_joints = ML_NJ;
    set_joint(&me->joints[ML_J_CHASSIS_BOOM], "chassis_boom", BHL_REVOLUTE, -1, ML_BOOM,
              (double[2]){0, 0});
    set_joint(&me->joints[ML_J_LBASE], "lift_base", BHL_REVOLUTE, ML_LBORE, -1, A_LBASE);
    set_joint(&me->joints[ML_J_LEYE], "lift_eye", BHL_REVOLUTE, ML_BOOM, ML_LROD, b);
    set_joint(&me->joints[ML_J_LSLIDE], "lift_slide", BHL_PRISMATIC, ML_LBORE, ML_LROD, NULL);
    set_joint(&me->joints[ML_J_BOOM_BUCKET], "boom_bucket", BHL_REVOLUTE, ML_BOOM, ML_BUCKET, c);
    set_joint(&me->joints[ML_J_BBASE], "bucket_base", BHL_REVOLUTE, ML_BOOM, ML_BBORE, d);
    set_joint(&me->joints[ML_J_BEYE], "bucket_eye", BHL_REVOLUTE, ML_BROD, ML_BUCKET, e);
    set_joint(&me->joints[ML_J_BSLIDE], "bucket_slide", BHL_PRISMATIC, ML_BROD, ML_BBORE, NULL);
    me->lift = (bhl_actuator){.bore_body = ML_LBORE,
                              .rod_body = ML_LROD,
                              .base_joint = ML_J_LBASE,
                              .rod_joint = ML_J_LEYE,
                              .slider_joint = ML_J_LSLIDE,
                              .closed_length = LIFT_CLOSED,
                              .initial_extension = x1};
    me->bucket = (bhl_actuator){.bore_body = ML_BBORE,
                                .rod_body = ML_BROD,
                                .base_joint = ML_J_BBASE,
                                .rod_joint = ML_J_BEYE,
                                .slider_joint = ML_J_BSLIDE,
                                .closed_length = BUCKET_CLOSED,
                                .initial_extension = x2};
    me->bucket_body = ML_BUCKET;
    me->arm_body = ML_BOOM;
    me->payload_cog[0] = 0.1;
    me->payload_cog[1] = 0.05;
    me->payload_inertia[0] = 0.05;
    me->payload_inertia[1] = 0.06;
    me->payload_inertia[2] = 0.08;
    synth_cylinder(&m->hyd.lift, LIFT_STROKE);
    synth_cylinder(&m->hyd.bucket, BUCKET_STROKE);
    /* derived quantities and checks, as the loader does */
    char err[BHL_ERRLEN];
    if (bhl_model_compile(m, err, sizeof err) != 0) {
        fprintf(stderr, "ml_model: %s\n", err);
        return -1;
    }
    return 0;
}

void ml_pin(const bhl_model *m, const bhl_pose *p, int j, int side, double w[2])
{
    const bhl_joint *jt = &m->mech.joints[j];
    int b = jt->body[side];
    if (b < 0) {
        w[0] = jt->pos[0], w[1] = jt->pos[1];
        return;
    }
    const bhl_body *bd = &m->mech.bodies[b];
    double d[2] = {jt->pos[0] - bd->cog[0], jt->pos[1] - bd->cog[1]}, l[2];
    rot(-bd->angle, d, l);
    place((double[2]){p[b].x, p[b].y}, p[b].angle, l, w);
}

/* payload COG in the world at these poses */
static void payload_cog(const bhl_model *m, const bhl_pose *p, double w[2])
{
    const bhl_pose *k = &p[m->mech.bucket_body];
    place((double[2]){k->x, k->y}, k->angle, m->mech.payload_cog, w);
}

double ml_potential(const bhl_model *m, double x1, double x2, double payload)
{
    bhl_pose p[ML_NB];
    if (ml_poses(x1, x2, p)) return NAN;
    double v = 0, g = m->mech.gravity, w[2];
    for (int i = 0; i < ML_NB; i++) v += m->mech.bodies[i].mass * g * p[i].y;
    payload_cog(m, p, w);
    return v + payload * g * w[1];
}

void ml_virtual_work(const bhl_model *m, double x1, double x2, double payload, double f[2])
{
    const double dl = 1e-6; /* m */
    f[0] =
        (ml_potential(m, x1 + dl, x2, payload) - ml_potential(m, x1 - dl, x2, payload)) / (2 * dl);
    f[1] =
        (ml_potential(m, x1, x2 + dl, payload) - ml_potential(m, x1, x2 - dl, payload)) / (2 * dl);
}

/* dense solve with partial pivoting; 0 or -1 */
static int solve(int n, double *a, double *b)
{
    for (int k = 0; k < n; k++) {
        int piv = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(a[i * n + k]) > fabs(a[piv * n + k])) piv = i;
        if (fabs(a[piv * n + k]) < 1e-14) return -1;
        if (piv != k) {
            for (int j = 0; j < n; j++) {
                double t = a[k * n + j];
                a[k * n + j] = a[piv * n + j];
                a[piv * n + j] = t;
            }
            double t = b[k];
            b[k] = b[piv];
            b[piv] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double f = a[i * n + k] / a[k * n + k];
            for (int j = k; j < n; j++) a[i * n + j] -= f * a[k * n + j];
            b[i] -= f * b[k];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        double s = b[k];
        for (int j = k + 1; j < n; j++) s -= a[k * n + j] * b[j];
        b[k] = s / a[k * n + k];
    }
    return 0;
}

/* add a force (fx, fy) per unit unknown at point q on body b, column col, sign sg */
static void add_force(double *a, int n, const bhl_pose *p, int b, int col, double sg, double fx,
                      double fy, const double q[2])
{
    if (b < 0) return;
    double rx = q[0] - p[b].x, ry = q[1] - p[b].y;
    a[(3 * b + 0) * n + col] += sg * fx;
    a[(3 * b + 1) * n + col] += sg * fy;
    a[(3 * b + 2) * n + col] += sg * (rx * fy - ry * fx);
}

int ml_statics(const bhl_model *m, double x1, double x2, double payload,
               double pin[BHL_MAX_JOINTS][2], double fcyl[2])
{
    enum { N = 3 * ML_NB };
    double a[N * N], rhs[N];
    memset(a, 0, sizeof a);
    memset(rhs, 0, sizeof rhs);
    bhl_pose p[ML_NB];
    if (ml_poses(x1, x2, p)) return -1;
    const bhl_mechanism *me = &m->mech;
    /* unknowns: revolutes 2 each (force on body[0]), prismatics transverse N and moment M,
     * then the two cylinder forces (+ pushes the rod out) */
    int col = 0, cols[ML_NJ];
    for (int j = 0; j < ML_NJ; j++) {
        const bhl_joint *jt = &me->joints[j];
        cols[j] = col;
        if (jt->type == BHL_REVOLUTE) {
            double q[2];
            ml_pin(m, p, j, jt->body[0] >= 0 ? 0 : 1, q);
            add_force(a, N, p, jt->body[0], col, 1, 1, 0, q);
            add_force(a, N, p, jt->body[1], col, -1, 1, 0, q);
            add_force(a, N, p, jt->body[0], col + 1, 1, 0, 1, q);
            add_force(a, N, p, jt->body[1], col + 1, -1, 0, 1, q);
        } else {
            const bhl_actuator *ac = j == me->lift.slider_joint ? &me->lift : &me->bucket;
            double qe[2], qb[2];
            ml_pin(m, p, ac->rod_joint, me->joints[ac->rod_joint].body[0] == ac->rod_body ? 0 : 1,
                   qe);
            ml_pin(m, p, ac->base_joint,
                   me->joints[ac->base_joint].body[0] == ac->bore_body ? 0 : 1, qb);
            double len = hypot(qe[0] - qb[0], qe[1] - qb[1]);
            double u[2] = {(qe[0] - qb[0]) / len, (qe[1] - qb[1]) / len}, nrm[2] = {-u[1], u[0]};
            add_force(a, N, p, jt->body[0], col, 1, nrm[0], nrm[1], qe);
            add_force(a, N, p, jt->body[1], col, -1, nrm[0], nrm[1], qe);
            a[(3 * jt->body[0] + 2) * N + col + 1] += 1;
            a[(3 * jt->body[1] + 2) * N + col + 1] -= 1;
            /* cylinder force at the eye: +u on the rod, -u on the bore */
            int cc = 2 * ML_NJ + (ac == &me->bucket);
            add_force(a, N, p, ac->rod_body, cc, 1, u[0], u[1], qe);
            add_force(a, N, p, ac->bore_body, cc, -1, u[0], u[1], qe);
        }
        col += 2;
    }
    /* gravity (and the payload at its COG) on the right-hand side */
    double g = me->gravity;
    for (int i = 0; i < ML_NB; i++) rhs[3 * i + 1] += me->bodies[i].mass * g;
    if (payload > 0) {
        double w[2];
        payload_cog(m, p, w);
        int k = me->bucket_body;
        rhs[3 * k + 1] += payload * g;
        rhs[3 * k + 2] -= (w[0] - p[k].x) * (-payload * g);
    }
    if (solve(N, a, rhs)) return -1;
    for (int j = 0; j < ML_NJ; j++) {
        const bhl_joint *jt = &me->joints[j];
        if (jt->type == BHL_REVOLUTE) {
            pin[j][0] = rhs[cols[j]];
            pin[j][1] = rhs[cols[j] + 1];
        } else {
            const bhl_actuator *ac = j == me->lift.slider_joint ? &me->lift : &me->bucket;
            double qe[2], qb[2];
            ml_pin(m, p, ac->rod_joint, me->joints[ac->rod_joint].body[0] == ac->rod_body ? 0 : 1,
                   qe);
            ml_pin(m, p, ac->base_joint,
                   me->joints[ac->base_joint].body[0] == ac->bore_body ? 0 : 1, qb);
            double len = hypot(qe[0] - qb[0], qe[1] - qb[1]);
            double nrm[2] = {-(qe[1] - qb[1]) / len, (qe[0] - qb[0]) / len};
            pin[j][0] = rhs[cols[j]] * nrm[0];
            pin[j][1] = rhs[cols[j]] * nrm[1];
        }
    }
    fcyl[0] = rhs[2 * ML_NJ];
    fcyl[1] = rhs[2 * ML_NJ + 1];
    return 0;
}

void pendulum_model(bhl_model *m, double mass, double izz, double d, double angle0)
{
    memset(m, 0, sizeof *m);
    strcpy(m->name, "pendulums");
    bhl_mechanism *me = &m->mech;
    me->gravity = GRAVITY;
    me->n_bodies = 2;
    me->n_joints = 2;
    for (int i = 0; i < 2; i++) {
        double px = 5.0 * i; /* m: the second pendulum hangs 5 m further on */
        bhl_pose p = {px + d * sin(angle0), -d * cos(angle0), angle0 - M_PI / 2};
        set_body(&me->bodies[i], i ? "pendulum_b" : "pendulum_a", mass, 0.5 * izz, izz, izz, 0, &p);
    }
    set_joint(&me->joints[0], "pivot_a", BHL_REVOLUTE, 0, -1, (double[2]){0, 0});
    set_joint(&me->joints[1], "pivot_b", BHL_REVOLUTE, -1, 1, (double[2]){5.0, 0});
    me->lift.slider_joint = -1;
    me->bucket.slider_joint = -1;
    me->bucket_body = -1;
    me->arm_body = -1;
    char err[BHL_ERRLEN];
    if (bhl_model_compile(m, err, sizeof err) != 0) {
        fprintf(stderr, "pendulum_model: %s\n", err);
        abort();
    }
}
