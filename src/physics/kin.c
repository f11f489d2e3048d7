/* kin.c: kinematics and statics of the planar linkage, independent of ODE.
 *
 * Generalised coordinates: every body's COG position and angle, q = (x, y, theta) per body.
 * Constraints (each joint of the machine description):
 *   revolute:  p0 - p1 = 0                     (the pin on body[0] meets the pin on body[1])
 *   prismatic: theta1 - theta0 - d0 = 0,  (p1 - p0) . n0 = 0   (no relative rotation, no
 *              offset across the slide axis; n0 is the axis normal fixed in body[0])
 * and one driving constraint per cylinder, |p_rod - p_base| - (closed_length + extension) = 0.
 * With 2 degrees of freedom the whole set is square: Newton-Raphson solves the positions and the
 * transposed Jacobian gives the free-body statics (every body's force and moment balance). */
#include "bhl/kin.h"

#include "bhl/bhl.h"
#include "common/bhl_assert.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define MAXQ            (3 * BHL_MAX_BODIES)
#define MAXC            (2 * BHL_MAX_JOINTS + 2)
#define NEWTON_TOL      1e-12 /* constraint residual at convergence, m (rad for angles) */
#define NEWTON_MAX_ITER 60    /* iterations per continuation step */
#define CONT_STEP       0.02  /* largest change of a cylinder extension per continuation step, m */
#define RANK_TOL        1e-9  /* singular values below this fraction of the largest are zero */
#define PIVOT_TOL       1e-13 /* relative pivot below which a linear system is singular */
#define JACOBI_SWEEPS   60    /* sweeps of the one-sided Jacobi SVD */

/* a body's pin in its own frame, or a fixed world point for the chassis */
typedef struct pin_ref {
    int body;    /* -1: chassis */
    double s[2]; /* body frame (or world for the chassis), m */
} pin_ref;

/* the linkage's constraint set, built once per call from the model */
typedef struct kin_sys {
    int nb, nq, nc, njc; /* bodies, coordinates, constraint rows, joint rows (without drives) */
    pin_ref pin[BHL_MAX_JOINTS][2];
    double n_loc[BHL_MAX_JOINTS][2]; /* prismatic: slide-axis normal in body[0]'s frame */
    double d0[BHL_MAX_JOINTS];       /* prismatic: initial relative angle, rad */
    int row[BHL_MAX_JOINTS];         /* first row of each joint */
    int drive_row[2];                /* rows of the lift and bucket drives */
} kin_sys;

/* ---------------------------------------------------------------- small helpers */

static void rot(double th, const double v[2], double out[2])
{
    double c = cos(th), s = sin(th);
    double x = c * v[0] - s * v[1], y = s * v[0] + c * v[1];
    out[0] = x;
    out[1] = y;
}

static void fail(char *err, size_t errlen, const char *fmt, double a, double b)
{
    if (err && errlen) snprintf(err, errlen, fmt, a, b);
}

/* pin of joint j, side s in body frame (or world for the chassis), from the initial position */
static pin_ref make_pin(const bhl_mechanism *me, const double pos[2], int body)
{
    pin_ref r = {body, {pos[0], pos[1]}};
    if (body >= 0) {
        const bhl_body *b = &me->bodies[body];
        double d[2] = {pos[0] - b->cog[0], pos[1] - b->cog[1]};
        rot(-b->angle, d, r.s);
    }
    return r;
}

static void build_sys(const bhl_model *m, kin_sys *k)
{
    const bhl_mechanism *me = &m->mech;
    memset(k, 0, sizeof *k);
    k->nb = me->n_bodies;
    k->nq = 3 * me->n_bodies;
    int r = 0;
    for (int j = 0; j < me->n_joints; j++) {
        const bhl_joint *jt = &me->joints[j];
        k->row[j] = r;
        for (int s = 0; s < 2; s++) k->pin[j][s] = make_pin(me, jt->pos, jt->body[s]);
        if (jt->type == BHL_PRISMATIC) {
            double n[2] = {-jt->axis[1], jt->axis[0]};
            double a0 = jt->body[0] >= 0 ? me->bodies[jt->body[0]].angle : 0.0;
            double a1 = jt->body[1] >= 0 ? me->bodies[jt->body[1]].angle : 0.0;
            rot(-a0, n, k->n_loc[j]);
            k->d0[j] = a1 - a0;
        }
        r += 2;
    }
    k->njc = r;
    k->drive_row[0] = r;
    k->drive_row[1] = r + 1;
    k->nc = r + 2;
}

/* world position of a pin and its lever arm R s (for the derivative by the angle) */
static void pin_world(const pin_ref *p, const bhl_pose *q, double w[2], double arm[2])
{
    if (p->body < 0) {
        w[0] = p->s[0];
        w[1] = p->s[1];
        arm[0] = arm[1] = 0.0;
        return;
    }
    const bhl_pose *b = &q[p->body];
    rot(b->angle, p->s, arm);
    w[0] = b->x + arm[0];
    w[1] = b->y + arm[1];
}

static double body_angle(const bhl_pose *q, int b)
{
    return b >= 0 ? q[b].angle : 0.0;
}

/* add sign * (coef . dp/dq) of a pin to Jacobian row `row` */
static void jac_point(double J[MAXC][MAXQ], int row, const pin_ref *p, const double arm[2],
                      const double coef[2], double sign)
{
    if (p->body < 0) return;
    int c = 3 * p->body;
    J[row][c] += sign * coef[0];
    J[row][c + 1] += sign * coef[1];
    J[row][c + 2] += sign * (coef[0] * -arm[1] + coef[1] * arm[0]);
}

/* residuals g (nc) and, when J != NULL, the Jacobian dg/dq (nc x nq) */
static void eval(const bhl_model *m, const kin_sys *k, const bhl_pose *q, const double ext[2],
                 double *g, double J[MAXC][MAXQ])
{
    const bhl_mechanism *me = &m->mech;
    if (J)
        for (int i = 0; i < k->nc; i++) memset(J[i], 0, sizeof(double) * (size_t)k->nq);
    static const double ex[2] = {1, 0}, ey[2] = {0, 1};
    for (int j = 0; j < me->n_joints; j++) {
        const bhl_joint *jt = &me->joints[j];
        int r = k->row[j];
        double p0[2], a0[2], p1[2], a1[2];
        pin_world(&k->pin[j][0], q, p0, a0);
        pin_world(&k->pin[j][1], q, p1, a1);
        if (jt->type == BHL_REVOLUTE) {
            /* pin coincidence */
            g[r] = p0[0] - p1[0];
            g[r + 1] = p0[1] - p1[1];
            if (J) {
                jac_point(J, r, &k->pin[j][0], a0, ex, 1.0);
                jac_point(J, r, &k->pin[j][1], a1, ex, -1.0);
                jac_point(J, r + 1, &k->pin[j][0], a0, ey, 1.0);
                jac_point(J, r + 1, &k->pin[j][1], a1, ey, -1.0);
            }
        } else {
            /* equal angles and no offset across the slide axis */
            int b0 = jt->body[0], b1 = jt->body[1];
            double n[2];
            rot(body_angle(q, b0), k->n_loc[j], n);
            double d[2] = {p1[0] - p0[0], p1[1] - p0[1]};
            g[r] = body_angle(q, b1) - body_angle(q, b0) - k->d0[j];
            g[r + 1] = d[0] * n[0] + d[1] * n[1];
            if (J) {
                if (b1 >= 0) J[r][3 * b1 + 2] += 1.0;
                if (b0 >= 0) J[r][3 * b0 + 2] -= 1.0;
                jac_point(J, r + 1, &k->pin[j][1], a1, n, 1.0);
                jac_point(J, r + 1, &k->pin[j][0], a0, n, -1.0);
                if (b0 >= 0) J[r + 1][3 * b0 + 2] += d[0] * -n[1] + d[1] * n[0];
            }
        }
    }
    /* cylinder drives: pin distance = closed length + extension */
    for (int c = 0; c < 2; c++) {
        const bhl_actuator *a = c == 0 ? &me->lift : &me->bucket;
        int r = k->drive_row[c];
        const pin_ref *pb = &k->pin[a->base_joint][0], *pr = &k->pin[a->rod_joint][1];
        /* the base pin is on the bore, the rod pin on the rod: pick the side holding each */
        if (me->joints[a->base_joint].body[0] != a->bore_body) pb = &k->pin[a->base_joint][1];
        if (me->joints[a->rod_joint].body[1] != a->rod_body) pr = &k->pin[a->rod_joint][0];
        double wb[2], ab[2], wr[2], ar[2];
        pin_world(pb, q, wb, ab);
        pin_world(pr, q, wr, ar);
        double d[2] = {wr[0] - wb[0], wr[1] - wb[1]};
        double len = hypot(d[0], d[1]);
        g[r] = len - (a->closed_length + (ext ? ext[c] : 0.0));
        if (J && len > 0) {
            double e[2] = {d[0] / len, d[1] / len};
            jac_point(J, r, pr, ar, e, 1.0);
            jac_point(J, r, pb, ab, e, -1.0);
        }
    }
}

/* solve A x = b in place (n x n, row stride MAXQ or MAXC), partial pivoting; 0 or -1 */
static int lu_solve(int n, double A[][MAXC], double *b)
{
    double amax = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) amax = fmax(amax, fabs(A[i][j]));
    if (!(amax > 0)) return -1;
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int i = c + 1; i < n; i++)
            if (fabs(A[i][c]) > fabs(A[p][c])) p = i;
        if (!(fabs(A[p][c]) > PIVOT_TOL * amax)) return -1;
        if (p != c) {
            for (int j = 0; j < n; j++) {
                double t = A[c][j];
                A[c][j] = A[p][j];
                A[p][j] = t;
            }
            double t = b[c];
            b[c] = b[p];
            b[p] = t;
        }
        for (int i = c + 1; i < n; i++) {
            double f = A[i][c] / A[c][c];
            if (f == 0.0) continue;
            for (int j = c; j < n; j++) A[i][j] -= f * A[c][j];
            b[i] -= f * b[c];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) s -= A[i][j] * b[j];
        b[i] = s / A[i][i];
    }
    return 0;
}

/* ---------------------------------------------------------------- positions */

void bhl_kin_initial(const bhl_model *m, bhl_pose *poses)
{
    BHL_ASSERT(m && poses);
    for (int i = 0; i < m->mech.n_bodies; i++) {
        poses[i].x = m->mech.bodies[i].cog[0];
        poses[i].y = m->mech.bodies[i].cog[1];
        poses[i].angle = m->mech.bodies[i].angle;
    }
}

/* Newton-Raphson on the square system at fixed extensions; 0 or -1 */
static int newton(const bhl_model *m, const kin_sys *k, const double ext[2], bhl_pose *q)
{
    static _Thread_local double J[MAXC][MAXQ], A[MAXQ][MAXC];
    double g[MAXC];
    for (int it = 0; it < NEWTON_MAX_ITER; it++) {
        eval(m, k, q, ext, g, J);
        double res = 0;
        for (int i = 0; i < k->nc; i++) res = fmax(res, fabs(g[i]));
        if (!isfinite(res)) return -1;
        if (res < NEWTON_TOL) return 0;
        for (int i = 0; i < k->nc; i++)
            for (int j = 0; j < k->nq; j++) A[i][j] = J[i][j];
        for (int i = 0; i < k->nc; i++) g[i] = -g[i];
        if (lu_solve(k->nq, A, g)) return -1;
        for (int b = 0; b < k->nb; b++) {
            q[b].x += g[3 * b];
            q[b].y += g[3 * b + 1];
            q[b].angle += g[3 * b + 2];
        }
    }
    eval(m, k, q, ext, g, NULL);
    double res = 0;
    for (int i = 0; i < k->nc; i++) res = fmax(res, fabs(g[i]));
    return res < 1e3 * NEWTON_TOL ? 0 : -1;
}

int bhl_kin_solve(const bhl_model *m, double lift_ext, double bucket_ext, const bhl_pose *guess,
                  bhl_pose *out, char *err, size_t errlen)
{
    BHL_ASSERT(m && out);
    if (err && errlen) err[0] = '\0';
    if (!isfinite(lift_ext) || !isfinite(bucket_ext)) {
        fail(err, errlen, "kinematics: non-finite cylinder extension (%g, %g)", lift_ext,
             bucket_ext);
        return BHL_EINVAL;
    }
    const int nb = m->mech.n_bodies;
    kin_sys k;
    build_sys(m, &k);
    if (k.nc != k.nq) {
        fail(err, errlen, "kinematics: %g constraints for %g coordinates (need 2 DOF)", k.nc, k.nq);
        return BHL_EINVAL;
    }
    bhl_pose q[BHL_MAX_BODIES];
    if (guess)
        memcpy(q, guess, sizeof(bhl_pose) * (size_t)nb);
    else
        bhl_kin_initial(m, q);
    /* continuation from the guess's extensions in steps of at most CONT_STEP */
    double e0[2] = {bhl_kin_extension(m, q, 0), bhl_kin_extension(m, q, 1)};
    double e1[2] = {lift_ext, bucket_ext};
    double span = fmax(fabs(e1[0] - e0[0]), fabs(e1[1] - e0[1]));
    int steps = (int)ceil(span / CONT_STEP);
    if (steps < 1) steps = 1;
    for (int s = 1; s <= steps; s++) {
        double f = (double)s / steps;
        double e[2] = {e0[0] + f * (e1[0] - e0[0]), e0[1] + f * (e1[1] - e0[1])};
        if (newton(m, &k, e, q)) {
            fail(err, errlen,
                 "kinematics: the linkage cannot be assembled at lift extension %.1f mm, "
                 "bucket extension %.1f mm (out of reach or at a toggle)",
                 e[0] * 1e3, e[1] * 1e3);
            return BHL_EINVAL;
        }
    }
    memcpy(out, q, sizeof(bhl_pose) * (size_t)nb);
    return BHL_OK;
}

void bhl_kin_pin(const bhl_model *m, const bhl_pose *poses, int joint, int side, double p[2])
{
    BHL_ASSERT(m && poses && p);
    BHL_ASSERT(joint >= 0 && joint < m->mech.n_joints && (side == 0 || side == 1));
    const bhl_joint *jt = &m->mech.joints[joint];
    pin_ref r = make_pin(&m->mech, jt->pos, jt->body[side]);
    double arm[2];
    pin_world(&r, poses, p, arm);
}

double bhl_kin_extension(const bhl_model *m, const bhl_pose *poses, int cyl)
{
    BHL_ASSERT(m && poses && (cyl == 0 || cyl == 1));
    const bhl_actuator *a = cyl == 0 ? &m->mech.lift : &m->mech.bucket;
    const bhl_joint *jb = &m->mech.joints[a->base_joint], *jr = &m->mech.joints[a->rod_joint];
    double pb[2], pr[2];
    bhl_kin_pin(m, poses, a->base_joint, jb->body[0] == a->bore_body ? 0 : 1, pb);
    bhl_kin_pin(m, poses, a->rod_joint, jr->body[1] == a->rod_body ? 1 : 0, pr);
    return hypot(pr[0] - pb[0], pr[1] - pb[1]) - a->closed_length;
}

double bhl_kin_residual(const bhl_model *m, const bhl_pose *poses)
{
    BHL_ASSERT(m && poses);
    kin_sys k;
    build_sys(m, &k);
    double g[MAXC], res = 0;
    eval(m, &k, poses, NULL, g, NULL);
    for (int i = 0; i < k.njc; i++) res = fmax(res, fabs(g[i]));
    return res;
}

/* singular values of the n_r x n_c matrix A (one-sided Jacobi on its columns) */
static void singular_values(int nr, int nc, double A[MAXC][MAXQ], double *sv)
{
    for (int sweep = 0; sweep < JACOBI_SWEEPS; sweep++) {
        double off = 0;
        for (int i = 0; i < nc - 1; i++)
            for (int j = i + 1; j < nc; j++) {
                double a = 0, b = 0, c = 0;
                for (int r = 0; r < nr; r++) {
                    a += A[r][i] * A[r][i];
                    b += A[r][j] * A[r][j];
                    c += A[r][i] * A[r][j];
                }
                if (fabs(c) <= 1e-300 || fabs(c) <= 1e-15 * sqrt(a * b)) continue;
                off = fmax(off, fabs(c) / sqrt(a * b));
                double zeta = (b - a) / (2 * c);
                double t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1 + zeta * zeta));
                double cs = 1 / sqrt(1 + t * t), sn = cs * t;
                for (int r = 0; r < nr; r++) {
                    double x = A[r][i], y = A[r][j];
                    A[r][i] = cs * x - sn * y;
                    A[r][j] = sn * x + cs * y;
                }
            }
        if (off < 1e-15) break;
    }
    for (int j = 0; j < nc; j++) {
        double s = 0;
        for (int r = 0; r < nr; r++) s += A[r][j] * A[r][j];
        sv[j] = sqrt(s);
    }
}

int bhl_kin_dof(const bhl_model *m)
{
    BHL_ASSERT(m);
    static _Thread_local double J[MAXC][MAXQ];
    kin_sys k;
    build_sys(m, &k);
    bhl_pose q[BHL_MAX_BODIES];
    bhl_kin_initial(m, q);
    double g[MAXC], sv[MAXQ];
    eval(m, &k, q, NULL, g, J);
    singular_values(k.njc, k.nq, J, sv);
    double smax = 0;
    for (int j = 0; j < k.nq; j++) smax = fmax(smax, sv[j]);
    int rank = 0;
    for (int j = 0; j < k.nq; j++)
        if (sv[j] > RANK_TOL * smax) rank++;
    return k.nq - rank;
}

void bhl_kin_bucket_cog(const bhl_model *m, const bhl_pose *poses, double payload_kg, double cog[2])
{
    BHL_ASSERT(m && poses && cog);
    const bhl_mechanism *me = &m->mech;
    const bhl_pose *b = &poses[me->bucket_body];
    double mb = me->bodies[me->bucket_body].mass, pc[2];
    rot(b->angle, me->payload_cog, pc);
    double mt = mb + payload_kg;
    cog[0] = (mb * b->x + payload_kg * (b->x + pc[0])) / mt;
    cog[1] = (mb * b->y + payload_kg * (b->y + pc[1])) / mt;
}

/* ---------------------------------------------------------------- statics */

/* generalised external forces: gravity on every body, the payload on the bucket */
static void gravity_forces(const bhl_model *m, const bhl_pose *q, double payload_kg, double *Q)
{
    const bhl_mechanism *me = &m->mech;
    for (int b = 0; b < me->n_bodies; b++) {
        Q[3 * b] = 0;
        Q[3 * b + 1] = -me->bodies[b].mass * me->gravity;
        Q[3 * b + 2] = 0;
    }
    double pc[2];
    rot(q[me->bucket_body].angle, me->payload_cog, pc);
    int c = 3 * me->bucket_body;
    double w = payload_kg * me->gravity;
    Q[c + 1] -= w;
    Q[c + 2] += pc[0] * -w; /* moment of the payload weight about the bucket COG */
}

/* unpack the multipliers into pin loads and cylinder forces */
static void unpack(const bhl_model *m, const kin_sys *k, const bhl_pose *q, double J[MAXC][MAXQ],
                   const double *lam, bhl_statics *s)
{
    const bhl_mechanism *me = &m->mech;
    for (int j = 0; j < me->n_joints; j++) {
        const bhl_joint *jt = &me->joints[j];
        int r = k->row[j];
        if (jt->type == BHL_REVOLUTE) {
            /* g = p0 - p1: the multiplier is the force on body[0] from body[1] */
            s->pin[j][0] = lam[r];
            s->pin[j][1] = lam[r + 1];
            continue;
        }
        /* slider: force on body[0] from body[1] across the axis, and its moment about the
         * slide's reference point (the cylinder's base pin) */
        int b0 = jt->body[0];
        double F[2] = {0, 0}, M = 0;
        if (b0 >= 0) {
            for (int i = r; i < r + 2; i++) {
                F[0] += J[i][3 * b0] * lam[i];
                F[1] += J[i][3 * b0 + 1] * lam[i];
                M += J[i][3 * b0 + 2] * lam[i];
            }
            double p0[2], a0[2];
            pin_world(&k->pin[j][0], q, p0, a0);
            M -= a0[0] * F[1] - a0[1] * F[0];
        }
        s->pin[j][0] = F[0];
        s->pin[j][1] = F[1];
        if (j == me->lift.slider_joint) s->slider_moment[0] = M;
        if (j == me->bucket.slider_joint) s->slider_moment[1] = M;
    }
    s->f_lift = lam[k->drive_row[0]];
    s->f_bucket = lam[k->drive_row[1]];
}

/* J^T lambda = rhs, with column `fixed_col` of J^T replaced by `extra` when >= 0; the solution
 * of the replaced unknown is returned in *extra_out */
static int solve_statics(const bhl_model *m, const bhl_pose *q, double payload_kg, int design,
                         double f_lift, bhl_statics *s, char *err, size_t errlen)
{
    static _Thread_local double J[MAXC][MAXQ], A[MAXQ][MAXC];
    const bhl_mechanism *me = &m->mech;
    kin_sys k;
    build_sys(m, &k);
    memset(s, 0, sizeof *s);
    if (k.nc != k.nq) {
        fail(err, errlen, "statics: %g constraints for %g coordinates (need 2 DOF)", k.nc, k.nq);
        return BHL_EINVAL;
    }
    double g[MAXC], rhs[MAXQ];
    eval(m, &k, q, NULL, g, J);
    gravity_forces(m, q, payload_kg, rhs);
    for (int i = 0; i < k.nq; i++) rhs[i] = -rhs[i];
    /* A = J^T: row i is the balance of coordinate i, column r the multiplier of row r */
    for (int i = 0; i < k.nq; i++)
        for (int r = 0; r < k.nc; r++) A[i][r] = J[r][i];
    int lc = k.drive_row[0];
    if (design) {
        /* eq. 5.1: the lift cylinder force is known; its column becomes the unknown vertical
         * load W (+ down) at the bucket + payload COG */
        double cog[2];
        bhl_kin_bucket_cog(m, q, payload_kg, cog);
        int b = me->bucket_body;
        for (int i = 0; i < k.nq; i++) {
            rhs[i] -= A[i][lc] * f_lift;
            A[i][lc] = 0;
        }
        A[3 * b + 1][lc] = -1.0;
        A[3 * b + 2][lc] = -(cog[0] - q[b].x);
    }
    if (lu_solve(k.nq, A, rhs)) {
        fail(err, errlen, "statics: the linkage is at a singular position (%g, %g)",
             bhl_kin_extension(m, q, 0) * 1e3, bhl_kin_extension(m, q, 1) * 1e3);
        return BHL_EINVAL;
    }
    double W = 0;
    if (design) {
        W = rhs[lc];
        rhs[lc] = f_lift;
    }
    unpack(m, &k, q, J, rhs, s);
    s->extra_load = W;
    return BHL_OK;
}

int bhl_kin_statics(const bhl_model *m, const bhl_pose *poses, double payload_kg, bhl_statics *s,
                    char *err, size_t errlen)
{
    BHL_ASSERT(m && poses && s);
    return solve_statics(m, poses, payload_kg, 0, 0.0, s, err, errlen);
}

int bhl_kin_statics_design(const bhl_model *m, const bhl_pose *poses, double payload_kg,
                           double f_lift, bhl_statics *s, char *err, size_t errlen)
{
    BHL_ASSERT(m && poses && s);
    return solve_statics(m, poses, payload_kg, 1, f_lift, s, err, errlen);
}
