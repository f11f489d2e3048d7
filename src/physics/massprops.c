/* massprops.c: mass properties of closed triangle meshes (divergence theorem) */
#include "physics/massprops.h"

#include <string.h>

/* accumulated surface integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx */
typedef struct acc {
    double v[10];
} acc;

/* one triangle's contribution (Eberly's subexpressions for a polynomial over a triangle) */
static void sub_expr(double w0, double w1, double w2, double *f1, double *f2, double *f3,
                     double *g0, double *g1, double *g2)
{
    double t0 = w0 + w1;
    *f1 = t0 + w2;
    double t1 = w0 * w0, t2 = t1 + w1 * t0;
    *f2 = t2 + w2 * (*f1);
    *f3 = w0 * t1 + w1 * t2 + w2 * (*f2);
    *g0 = *f2 + w0 * (*f1 + w0);
    *g1 = *f2 + w1 * (*f1 + w1);
    *g2 = *f2 + w2 * (*f1 + w2);
}

static void add_tri(acc *a, const double p0[3], const double p1[3], const double p2[3])
{
    double a1 = p1[0] - p0[0], b1 = p1[1] - p0[1], c1 = p1[2] - p0[2];
    double a2 = p2[0] - p0[0], b2 = p2[1] - p0[1], c2 = p2[2] - p0[2];
    /* face normal times twice the area */
    double d0 = b1 * c2 - b2 * c1, d1 = a2 * c1 - a1 * c2, d2 = a1 * b2 - a2 * b1;
    double f1x, f2x, f3x, g0x, g1x, g2x, f1y, f2y, f3y, g0y, g1y, g2y, f1z, f2z, f3z, g0z, g1z, g2z;
    sub_expr(p0[0], p1[0], p2[0], &f1x, &f2x, &f3x, &g0x, &g1x, &g2x);
    sub_expr(p0[1], p1[1], p2[1], &f1y, &f2y, &f3y, &g0y, &g1y, &g2y);
    sub_expr(p0[2], p1[2], p2[2], &f1z, &f2z, &f3z, &g0z, &g1z, &g2z);
    a->v[0] += d0 * f1x;
    a->v[1] += d0 * f2x;
    a->v[2] += d1 * f2y;
    a->v[3] += d2 * f2z;
    a->v[4] += d0 * f3x;
    a->v[5] += d1 * f3y;
    a->v[6] += d2 * f3z;
    a->v[7] += d0 * (p0[1] * g0x + p1[1] * g1x + p2[1] * g2x);
    a->v[8] += d1 * (p0[2] * g0y + p1[2] * g1y + p2[2] * g2y);
    a->v[9] += d2 * (p0[0] * g0z + p1[0] * g1z + p2[0] * g2z);
}

/* integrals -> mass, COG, inertia about the COG */
static int finish(const acc *a, double density, bhl_massprops *out)
{
    static const double mult[10] = {1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                                    1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
    double in[10];
    for (int i = 0; i < 10; i++) in[i] = a->v[i] * mult[i];
    memset(out, 0, sizeof *out);
    out->volume = in[0];
    if (!(in[0] > 0)) return -1;
    double vol = in[0];
    double cx = in[1] / vol, cy = in[2] / vol, cz = in[3] / vol;
    out->mass = density * vol;
    out->cog[0] = cx;
    out->cog[1] = cy;
    out->cog[2] = cz;
    /* about the origin, then shifted to the COG (parallel axes) */
    double ixx = in[5] + in[6] - vol * (cy * cy + cz * cz);
    double iyy = in[4] + in[6] - vol * (cz * cz + cx * cx);
    double izz = in[4] + in[5] - vol * (cx * cx + cy * cy);
    double ixy = -(in[7] - vol * cx * cy);
    double iyz = -(in[8] - vol * cy * cz);
    double ixz = -(in[9] - vol * cz * cx);
    out->inertia[0] = density * ixx;
    out->inertia[1] = density * iyy;
    out->inertia[2] = density * izz;
    out->inertia[3] = density * ixy;
    out->inertia[4] = density * ixz;
    out->inertia[5] = density * iyz;
    return 0;
}

int bhl_massprops_tris_f(const float *xyz, int n_tris, double density, bhl_massprops *out)
{
    acc a;
    memset(&a, 0, sizeof a);
    for (int t = 0; t < n_tris; t++) {
        double p[3][3];
        for (int k = 0; k < 9; k++) p[k / 3][k % 3] = xyz[9 * t + k];
        add_tri(&a, p[0], p[1], p[2]);
    }
    return finish(&a, density, out);
}

int bhl_massprops_tris_d(const double *xyz, int n_tris, double density, bhl_massprops *out)
{
    acc a;
    memset(&a, 0, sizeof a);
    for (int t = 0; t < n_tris; t++) add_tri(&a, xyz + 9 * t, xyz + 9 * t + 3, xyz + 9 * t + 6);
    return finish(&a, density, out);
}
