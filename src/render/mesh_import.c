/* mesh_import.c: STL meshes (binary or ASCII) through assimp, the only file of bhlsim that
 * includes it.  The file is untrusted input: its size is capped before it is read, its bytes
 * are hashed (and checked against the machine description's hash), and what assimp returns is
 * checked (triangles present, within the limit, finite coordinates).  Normals are recomputed
 * from the faces. */
#include "bhl/mesh.h"

#include "common/util.h"
#include "common/bhl_assert.h"

#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <errno.h>
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MESH_DEFAULT_MAX_BYTES     ((size_t)64 << 20)
#define MESH_DEFAULT_MAX_TRIANGLES 2000000

bhl_mesh_limits bhl_mesh_default_limits(void)
{
    return (bhl_mesh_limits){MESH_DEFAULT_MAX_BYTES, MESH_DEFAULT_MAX_TRIANGLES};
}

void bhl_mesh_free(bhl_mesh *m)
{
    if (!m) return;
    free(m->pos);
    free(m->nrm);
    free(m);
}

/* the whole file (a regular file only), at most max_bytes read; NULL with the reason in err */
static unsigned char *read_capped(const char *path, size_t max_bytes, size_t *len, char *err,
                                  size_t errlen)
{
    unsigned char *buf = (unsigned char *)bhl_read_capped(path, max_bytes, len, err, errlen);
    if (buf && *len == 0) {
        snprintf(err, errlen, "%s: empty file", path);
        free(buf);
        return NULL;
    }
    return buf;
}

/* ---------------------------------------------------------------- ASCII STL
 * assimp 5.2's ASCII STL reader leaks every mesh it has begun when it throws on a malformed
 * file ("Invalid number of vertices", a bad number, an early end), and it accepts facets of
 * any vertex count.  An ASCII file is therefore read here, strictly,
 *   solid NAME { facet normal x y z  outer loop  (vertex x y z) x3  endloop  endfacet }
 *   endsolid NAME   (one or more solids)
 * and handed to assimp as the equivalent binary STL, whose reader throws only before it
 * allocates. */

typedef struct stl_lex {
    const char *p, *end;
    int line;
} stl_lex;

/* the next whitespace-separated token (length 0 at the end of the file) */
static size_t stl_token(stl_lex *lx, const char **tok)
{
    while (lx->p < lx->end && isspace((unsigned char)*lx->p)) {
        if (*lx->p == '\n') lx->line++;
        lx->p++;
    }
    *tok = lx->p;
    while (lx->p < lx->end && !isspace((unsigned char)*lx->p)) lx->p++;
    return (size_t)(lx->p - *tok);
}

static int stl_expect(stl_lex *lx, const char *word)
{
    const char *t;
    size_t n = stl_token(lx, &t);
    return n == strlen(word) && memcmp(t, word, n) == 0 ? 0 : -1;
}

/* three numbers that fit a float */
static int stl_vec(stl_lex *lx, float out[3])
{
    for (int k = 0; k < 3; k++) {
        const char *t;
        char num[64], *end;
        size_t n = stl_token(lx, &t);
        if (n == 0 || n >= sizeof num) return -1;
        memcpy(num, t, n);
        num[n] = '\0';
        double v = strtod(num, &end);
        if (*end || !(fabs(v) <= FLT_MAX)) return -1;
        out[k] = (float)v;
    }
    return 0;
}

static void stl_skip_line(stl_lex *lx)
{
    while (lx->p < lx->end && *lx->p != '\n') lx->p++;
}

/* binary STL ("a size of 84 + 50 n bytes for n facets", as assimp tells them apart) */
static int stl_is_binary(const unsigned char *b, size_t len)
{
    if (len < 84) return 0;
    uint32_t n =
        (uint32_t)b[80] | (uint32_t)b[81] << 8 | (uint32_t)b[82] << 16 | (uint32_t)b[83] << 24;
    return 84 + 50 * (uint64_t)n == len;
}

/* an ASCII STL as binary STL; NULL with "FILE: line N: reason" in err */
static unsigned char *stl_ascii_to_binary(const unsigned char *text, size_t len, size_t *out_len,
                                          const char *path, char *err, size_t errlen)
{
    stl_lex lx = {(const char *)text, (const char *)text + len, 1};
    size_t cap = 84 + 50 * 64, n = 0;
    unsigned char *b = calloc(1, cap);
    const char *what = NULL;
    int solids = 0;
    while (b && !what) {
        const char *t;
        size_t tn = stl_token(&lx, &t);
        if (tn == 0 && solids > 0) break;
        if (tn != 5 || memcmp(t, "solid", 5) != 0) {
            what = "expected \"solid\"";
            break;
        }
        stl_skip_line(&lx);
        for (;;) {
            tn = stl_token(&lx, &t);
            if (tn == 8 && memcmp(t, "endsolid", 8) == 0) {
                stl_skip_line(&lx);
                solids++;
                break;
            }
            float f[12];
            if (tn != 5 || memcmp(t, "facet", 5) != 0)
                what = "expected \"facet\" or \"endsolid\"";
            else if (stl_expect(&lx, "normal") || stl_vec(&lx, f))
                what = "expected \"normal\" x y z";
            else if (stl_expect(&lx, "outer") || stl_expect(&lx, "loop"))
                what = "expected \"outer loop\"";
            for (int c = 1; c < 4 && !what; c++)
                if (stl_expect(&lx, "vertex") || stl_vec(&lx, f + 3 * c))
                    what = "expected three \"vertex\" x y z per facet";
            if (!what && (stl_expect(&lx, "endloop") || stl_expect(&lx, "endfacet")))
                what = "expected \"endloop\" \"endfacet\" after three vertices";
            if (what) break;
            if (84 + 50 * (n + 1) > cap) {
                unsigned char *nb = realloc(b, cap * 2);
                if (!nb) {
                    free(b);
                    b = NULL;
                    break;
                }
                b = nb;
                cap *= 2;
            }
            unsigned char *rec = b + 84 + 50 * n++;
            memcpy(rec, f, sizeof f);
            rec[48] = rec[49] = 0;
        }
    }
    if (!b) {
        snprintf(err, errlen, "%s: out of memory", path);
        return NULL;
    }
    if (what) {
        snprintf(err, errlen, "%s: line %d: not a valid ASCII STL file (%s)", path, lx.line, what);
        free(b);
        return NULL;
    }
    memset(b, 0, 84);
    for (int k = 0; k < 4; k++) b[80 + k] = (unsigned char)(n >> (8 * k));
    *out_len = 84 + 50 * n;
    return b;
}

/* the file read (within its limit), checked against its sha256 (into sha) and imported by
 * assimp (an ASCII file read here, strictly, and handed over as binary: see above); NULL with
 * "FILE: reason" in err */
static const struct aiScene *import(const char *path, size_t max_bytes, const char *expected_sha256,
                                    char sha[65], char *err, size_t errlen)
{
    size_t len = 0;
    unsigned char *buf = read_capped(path, max_bytes, &len, err, errlen);
    if (!buf) return NULL;
    /* the bytes must be the ones the machine description names */
    bhl_sha256_hex(buf, len, sha);
    if (expected_sha256 && strcmp(sha, expected_sha256) != 0) {
        snprintf(err, errlen, "%s: sha256 mismatch (expected %.64s, file has %s)", path,
                 expected_sha256, sha);
        free(buf);
        return NULL;
    }
    size_t lead = 0;
    while (lead < len && isspace(buf[lead])) lead++;
    if (!stl_is_binary(buf, len) && len - lead >= 5 && memcmp(buf + lead, "solid", 5) == 0) {
        unsigned char *bin = stl_ascii_to_binary(buf, len, &len, path, err, errlen);
        free(buf);
        if (!bin) return NULL;
        buf = bin;
    }
    errno = 0;
    const struct aiScene *sc =
        aiImportFileFromMemory((const char *)buf, (unsigned)len, aiProcess_Triangulate, "stl");
    int import_errno = errno;
    free(buf);
    if (!sc) {
        /* assimp names no reason (or "std::bad_alloc") when its allocations fail */
        if (import_errno == ENOMEM)
            snprintf(err, errlen, "%s: out of memory importing the mesh (assimp: %s)", path,
                     aiGetErrorString()[0] ? aiGetErrorString() : "no reason given");
        else
            snprintf(err, errlen, "%s: not a readable STL file (%s)", path, aiGetErrorString());
    }
    return sc;
}

/* the triangles of an imported scene into m (sized for them): every coordinate checked, face
 * normals recomputed, the bounds; 0, or -1 with "FILE: reason" in err */
static int copy_triangles(const struct aiScene *sc, bhl_mesh *m, const char *path, char *err,
                          size_t errlen)
{
    for (int k = 0; k < 3; k++) {
        m->bbox_min[k] = INFINITY;
        m->bbox_max[k] = -INFINITY;
    }
    long t = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *am = sc->mMeshes[i];
        for (unsigned f = 0; f < am->mNumFaces; f++) {
            const struct aiFace *fc = &am->mFaces[f];
            if (fc->mNumIndices != 3) continue;
            double v[3][3];
            for (int c = 0; c < 3; c++) {
                unsigned idx = fc->mIndices[c];
                if (idx >= am->mNumVertices) {
                    snprintf(err, errlen, "%s: face %u has a vertex index out of range", path, f);
                    return -1;
                }
                const struct aiVector3D *p = &am->mVertices[idx];
                v[c][0] = p->x;
                v[c][1] = p->y;
                v[c][2] = p->z;
                for (int k = 0; k < 3; k++) {
                    if (!isfinite(v[c][k])) {
                        snprintf(err, errlen, "%s: triangle %ld has a non-finite coordinate", path,
                                 t);
                        return -1;
                    }
                    m->pos[9 * t + 3 * c + k] = (float)v[c][k];
                    m->bbox_min[k] = fmin(m->bbox_min[k], v[c][k]);
                    m->bbox_max[k] = fmax(m->bbox_max[k], v[c][k]);
                }
            }
            double e1[3], e2[3], n[3];
            for (int k = 0; k < 3; k++) {
                e1[k] = v[1][k] - v[0][k];
                e2[k] = v[2][k] - v[0][k];
            }
            n[0] = e1[1] * e2[2] - e1[2] * e2[1];
            n[1] = e1[2] * e2[0] - e1[0] * e2[2];
            n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            for (int c = 0; c < 3; c++)
                for (int k = 0; k < 3; k++)
                    m->nrm[9 * t + 3 * c + k] = (float)(l > 0 ? n[k] / l : 0);
            t++;
        }
    }
    return 0;
}

bhl_mesh *bhl_mesh_load(const char *path, const bhl_mesh_limits *lim, const char *expected_sha256,
                        char *err, size_t errlen)
{
    BHL_ASSERT(path);
    char dummy[8];
    if (!err || !errlen) err = dummy, errlen = sizeof dummy;
    err[0] = '\0';
    bhl_mesh_limits L = lim ? *lim : bhl_mesh_default_limits();
    char sha[65];
    const struct aiScene *sc = import(path, L.max_bytes, expected_sha256, sha, err, errlen);
    if (!sc) return NULL;
    /* count the triangles assimp found */
    long n_tris = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *am = sc->mMeshes[i];
        for (unsigned f = 0; f < am->mNumFaces; f++)
            if (am->mFaces[f].mNumIndices == 3) n_tris++;
    }
    if (n_tris == 0) {
        snprintf(err, errlen, "%s: no triangles", path);
        aiReleaseImport(sc);
        return NULL;
    }
    if (n_tris > L.max_triangles) {
        snprintf(err, errlen, "%s: %ld triangles, more than the limit of %d", path, n_tris,
                 L.max_triangles);
        aiReleaseImport(sc);
        return NULL;
    }
    bhl_mesh *m = calloc(1, sizeof *m);
    if (m) {
        m->pos = malloc(sizeof(float) * 9 * (size_t)n_tris);
        m->nrm = malloc(sizeof(float) * 9 * (size_t)n_tris);
    }
    if (!m || !m->pos || !m->nrm) {
        snprintf(err, errlen, "%s: out of memory", path);
        bhl_mesh_free(m);
        aiReleaseImport(sc);
        return NULL;
    }
    m->n_tris = (int)n_tris;
    snprintf(m->sha256, sizeof m->sha256, "%s", sha);
    int rc = copy_triangles(sc, m, path, err, errlen);
    aiReleaseImport(sc);
    if (rc) {
        bhl_mesh_free(m);
        return NULL;
    }
    return m;
}
