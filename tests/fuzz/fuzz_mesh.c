/* fuzz_mesh: the STL importer (bhl_mesh_load: size cap, hash, assimp, triangle limit, finite
 * coordinates).  The bytes are written to mesh.stl in a scratch directory and loaded three
 * times: with the default limits; with the file's own hash and a size limit of exactly its
 * size and a triangle limit one below what the first load found (must refuse); with a size
 * limit one byte short (must refuse).
 * Properties: a refusal is one line naming the file; an accepted mesh has 1..limit triangles,
 * finite coordinates inside its bounding box, unit (or zero) normals and the file's hash. */
#include "fuzz.h"

#include "bhl/mesh.h"
#include "common/util.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    return 0;
}

static void check_mesh(const bhl_mesh *m, const bhl_mesh_limits *lim, const char *sha)
{
    FUZZ_CHECK(m->n_tris >= 1 && m->n_tris <= lim->max_triangles);
    FUZZ_CHECK(strcmp(m->sha256, sha) == 0);
    for (long i = 0; i < 9L * m->n_tris; i++) {
        int k = (int)(i % 3);
        FUZZ_CHECK(isfinite(m->pos[i]) && isfinite(m->nrm[i]));
        FUZZ_CHECK(m->pos[i] >= (float)m->bbox_min[k] && m->pos[i] <= (float)m->bbox_max[k]);
    }
    for (long i = 0; i < 3L * m->n_tris; i++) {
        const float *n = m->nrm + 3 * i;
        double l = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        FUZZ_CHECK(l == 0 || fabs(l - 1) < 1e-5);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[1024], err[1024], sha[65];
    fuzz_write("mesh.stl", data, size, path, sizeof path);
    bhl_sha256_hex(data, size, sha);
    bhl_mesh_limits def = bhl_mesh_default_limits();
    bhl_mesh *m = bhl_mesh_load(path, &def, NULL, err, sizeof err);
    if (!m) {
        fuzz_check_message(err, path);
        return 0;
    }
    check_mesh(m, &def, sha);
    /* the same file under tight limits: the triangle limit must bite */
    bhl_mesh_limits tight = {size, m->n_tris - 1};
    bhl_mesh *t = bhl_mesh_load(path, &tight, sha, err, sizeof err);
    FUZZ_CHECK(t == NULL);
    fuzz_check_message(err, path);
    FUZZ_CHECK(strstr(err, "triangles, more than the limit") != NULL);
    /* and the size limit */
    bhl_mesh_limits small = {size - 1, def.max_triangles};
    t = bhl_mesh_load(path, &small, NULL, err, sizeof err);
    FUZZ_CHECK(t == NULL);
    fuzz_check_message(err, path);
    bhl_mesh_free(m);
    return 0;
}
