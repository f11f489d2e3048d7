/* test_mech_meshes: every mesh of the machine description loads through bhl_mesh_load with its
 * hash, the triangle count and bounding box read independently from the STL bytes, and mass
 * properties recomputed from the loaded triangles equal the machine description's within
 * 0.1 %.  The mass-property code itself is checked against a box (closed form), and the
 * importer rejects bad files with one-line messages. */
#include "bhl/bhl.h"
#include "bhl/mesh.h"
#include "bhl/model.h"
#include "check.h"
#include "physics/massprops.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MACHINE BHL_SOURCE_DIR "/assets/machines/hmk102b.json"
#define REL     1e-3 /* 0.1 % */

/* a closed box [0,a]x[0,b]x[0,c] shifted by (ox, oy, oz): 12 outward triangles */
static int box(double a, double b, double c, double ox, double oy, double oz, double *v)
{
    double P[8][3];
    for (int i = 0; i < 8; i++) {
        P[i][0] = ox + (i & 1 ? a : 0);
        P[i][1] = oy + (i & 2 ? b : 0);
        P[i][2] = oz + (i & 4 ? c : 0);
    }
    static const int F[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (int t = 0; t < 12; t++)
        for (int k = 0; k < 3; k++) memcpy(v + 9 * t + 3 * k, P[F[t][k]], 3 * sizeof(double));
    return 12;
}

static void test_box(void)
{
    double v[12 * 9];
    double a = 0.3, b = 0.5, c = 0.7, rho = 7850;
    int n = box(a, b, c, 1.0, -2.0, 0.5, v);
    bhl_massprops mp;
    CHECK(bhl_massprops_tris_d(v, n, rho, &mp) == 0);
    double m = rho * a * b * c;
    CHECK_REL(mp.mass, m, 1e-12);
    CHECK_NEAR(mp.cog[0], 1.0 + a / 2, 1e-12);
    CHECK_NEAR(mp.cog[1], -2.0 + b / 2, 1e-12);
    CHECK_NEAR(mp.cog[2], 0.5 + c / 2, 1e-12);
    CHECK_REL(mp.inertia[0], m * (b * b + c * c) / 12, 1e-10);
    CHECK_REL(mp.inertia[1], m * (a * a + c * c) / 12, 1e-10);
    CHECK_REL(mp.inertia[2], m * (a * a + b * b) / 12, 1e-10);
    for (int k = 3; k < 6; k++) CHECK_NEAR(mp.inertia[k], 0.0, 1e-9 * m);
    /* a sheared copy has a known product of inertia: x' = x + s y gives Ixy = -s m b^2 / 12 */
    double s = 0.4;
    box(a, b, c, -a / 2, -b / 2, -c / 2, v);
    for (int i = 0; i < 36; i++) v[3 * i] += s * v[3 * i + 1];
    CHECK(bhl_massprops_tris_d(v, n, rho, &mp) == 0);
    CHECK_REL(mp.inertia[3], -s * m * b * b / 12, 1e-10);
    /* inward winding: not a solid */
    for (int t = 0; t < 12; t++)
        for (int k = 0; k < 3; k++) {
            double tmp = v[9 * t + 3 + k];
            v[9 * t + 3 + k] = v[9 * t + 6 + k];
            v[9 * t + 6 + k] = tmp;
        }
    CHECK(bhl_massprops_tris_d(v, n, rho, &mp) == -1);
}

/* triangle count and bounding box straight from the binary STL bytes */
static int stl_raw(const char *path, double bmin[3], double bmax[3])
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    unsigned char h[84];
    if (fread(h, 1, 84, f) != 84) {
        fclose(f);
        return -1;
    }
    uint32_t n = h[80] | h[81] << 8 | h[82] << 16 | (uint32_t)h[83] << 24;
    for (int k = 0; k < 3; k++) bmin[k] = 1e30, bmax[k] = -1e30;
    for (uint32_t t = 0; t < n; t++) {
        unsigned char r[50];
        if (fread(r, 1, 50, f) != 50) {
            fclose(f);
            return -1;
        }
        for (int i = 0; i < 9; i++) {
            float x;
            uint32_t u = r[12 + 4 * i] | r[13 + 4 * i] << 8 | r[14 + 4 * i] << 16 |
                         (uint32_t)r[15 + 4 * i] << 24;
            memcpy(&x, &u, 4);
            bmin[i % 3] = fmin(bmin[i % 3], x);
            bmax[i % 3] = fmax(bmax[i % 3], x);
        }
    }
    fclose(f);
    return (int)n;
}

static void check_mesh(const bhl_model *m, const char *file, const char *sha, bhl_mesh **out)
{
    char path[1024], err[BHL_ERRLEN];
    snprintf(path, sizeof path, "%s/%s", m->mesh_dir, file);
    bhl_mesh_limits lim = bhl_mesh_default_limits();
    bhl_mesh *ms = bhl_mesh_load(path, &lim, sha, err, sizeof err);
    CHECK(ms != NULL);
    if (!ms) {
        fprintf(stderr, "%s\n", err);
        *out = NULL;
        return;
    }
    CHECK_STREQ(ms->sha256, sha);
    double bmin[3], bmax[3];
    int n = stl_raw(path, bmin, bmax);
    CHECK(n == ms->n_tris);
    for (int k = 0; k < 3; k++) {
        CHECK_NEAR(ms->bbox_min[k], bmin[k], 1e-6);
        CHECK_NEAR(ms->bbox_max[k], bmax[k], 1e-6);
    }
    /* normals are unit and point out of the solid (the volume is positive) */
    double nl = ms->nrm[0] * ms->nrm[0] + ms->nrm[1] * ms->nrm[1] + ms->nrm[2] * ms->nrm[2];
    CHECK_NEAR(nl, 1.0, 1e-5);
    *out = ms;
}

static void test_bodies(const bhl_model *m)
{
    double total = 0;
    for (int b = 0; b < m->mech.n_bodies; b++) {
        const bhl_body *bd = &m->mech.bodies[b];
        bhl_mesh *ms;
        check_mesh(m, bd->mesh, bd->mesh_sha256, &ms);
        if (!ms) continue;
        bhl_massprops mp;
        CHECK(bhl_massprops_tris_f(ms->pos, ms->n_tris, m->mech.density, &mp) == 0);
        /* the pair carries both members: 2 m, Izz 2 Izz, Ixx/Iyy with the lateral offset */
        double k = bd->mirrored ? 2.0 : 1.0, z2 = mp.mass * bd->z_offset * bd->z_offset;
        double I[6] = {k * mp.inertia[0] + (bd->mirrored ? 2 * z2 : 0),
                       k * mp.inertia[1] + (bd->mirrored ? 2 * z2 : 0),
                       k * mp.inertia[2],
                       k * mp.inertia[3],
                       bd->mirrored ? 0 : mp.inertia[4],
                       bd->mirrored ? 0 : mp.inertia[5]};
        CHECK_REL(k * mp.mass, bd->mass, REL);
        CHECK_REL(mp.mass, bd->member_mass, REL);
        /* the STL is in the body's COG frame */
        for (int c = 0; c < 3; c++) CHECK_NEAR(mp.cog[c], 0.0, 1e-4);
        double imax = fmax(I[0], fmax(I[1], I[2]));
        for (int c = 0; c < 6; c++) CHECK_NEAR(bd->inertia[c], I[c], REL * (c < 3 ? I[c] : imax));
        total += bd->mass;
        fprintf(stderr, "%-12s %8.1f kg  %6d triangles\n", bd->name, bd->mass, ms->n_tris);
        bhl_mesh_free(ms);
    }
    /* a loader linkage of a ~8 t backhoe-loader */
    CHECK_RANGE(total, 1200, 2000);
    fprintf(stderr, "linkage total %.1f kg\n", total);
    for (int c = 0; c < m->mech.n_context; c++) {
        bhl_mesh *ms;
        check_mesh(m, m->mech.context[c].mesh, m->mech.context[c].mesh_sha256, &ms);
        bhl_mesh_free(ms);
    }
}

/* the importer on bad input: one-line messages, no crash */
static void test_bad_files(const bhl_model *m)
{
    char dir[] = "/tmp/bhl_mesh_XXXXXX", path[256], err[BHL_ERRLEN], want[512];
    CHECK(mkdtemp(dir) != NULL);
    bhl_mesh_limits lim = bhl_mesh_default_limits();
    snprintf(path, sizeof path, "%s/%s", m->mesh_dir, m->mech.bodies[0].mesh);
    /* a hash mismatch */
    const char *wrong = "0000000000000000000000000000000000000000000000000000000000000000";
    bhl_mesh *ms = bhl_mesh_load(path, &lim, wrong, err, sizeof err);
    CHECK(ms == NULL);
    snprintf(want, sizeof want, "%s: sha256 mismatch (expected %s, file has %s)", path, wrong,
             m->mech.bodies[0].mesh_sha256);
    CHECK_STREQ(err, want);
    /* over the byte limit */
    bhl_mesh_limits small = {1000, 10};
    CHECK(bhl_mesh_load(path, &small, NULL, err, sizeof err) == NULL);
    snprintf(want, sizeof want, "%s: larger than the limit of 1000 bytes", path);
    CHECK_STREQ(err, want);
    /* missing file */
    snprintf(path, sizeof path, "%s/none.stl", dir);
    CHECK(bhl_mesh_load(path, &lim, NULL, err, sizeof err) == NULL);
    snprintf(want, sizeof want, "%s: cannot open: No such file or directory", path);
    CHECK_STREQ(err, want);
    /* an ASCII STL of two triangles loads; one more than the limit does not */
    snprintf(path, sizeof path, "%s/two.stl", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "solid two\n");
    for (int t = 0; t < 2; t++)
        fprintf(f,
                " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n"
                "   vertex %d 1 0\n  endloop\n endfacet\n",
                t);
    fprintf(f, "endsolid two\n");
    fclose(f);
    ms = bhl_mesh_load(path, &lim, NULL, err, sizeof err);
    CHECK(ms && ms->n_tris == 2);
    if (ms) {
        CHECK_NEAR(ms->nrm[2], 1.0, 1e-6);
        CHECK_NEAR(ms->bbox_max[1], 1.0, 1e-6);
    }
    bhl_mesh_free(ms);
    bhl_mesh_limits one = {1 << 20, 1};
    CHECK(bhl_mesh_load(path, &one, NULL, err, sizeof err) == NULL);
    snprintf(want, sizeof want, "%s: 2 triangles, more than the limit of 1", path);
    CHECK_STREQ(err, want);
    remove(path);
    /* a binary STL with a non-finite coordinate */
    snprintf(path, sizeof path, "%s/nan.stl", dir);
    f = fopen(path, "wb");
    unsigned char h[84] = {0};
    h[80] = 1;
    fwrite(h, 1, 84, f);
    float tri[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, NAN, 1, 0};
    fwrite(tri, 4, 12, f);
    fputc(0, f);
    fputc(0, f);
    fclose(f);
    CHECK(bhl_mesh_load(path, &lim, NULL, err, sizeof err) == NULL);
    CHECK(strncmp(err, path, strlen(path)) == 0 && strchr(err, '\n') == NULL);
    fprintf(stderr, "nan: %s\n", err);
    remove(path);
    /* a file that is not an STL at all */
    snprintf(path, sizeof path, "%s/junk.stl", dir);
    f = fopen(path, "wb");
    fputs("this is not a mesh", f);
    fclose(f);
    CHECK(bhl_mesh_load(path, &lim, NULL, err, sizeof err) == NULL);
    CHECK(strncmp(err, path, strlen(path)) == 0 && strchr(err, '\n') == NULL);
    fprintf(stderr, "junk: %s\n", err);
    remove(path);
    rmdir(dir);
}

int main(void)
{
    test_box();
    char err[BHL_ERRLEN];
    bhl_model *m = bhl_model_load(MACHINE, err, sizeof err);
    CHECK(m != NULL);
    if (!m) {
        fprintf(stderr, "%s\n", err);
        return CHECK_DONE();
    }
    test_bodies(m);
    test_bad_files(m);
    bhl_model_free(m);
    return CHECK_DONE();
}
