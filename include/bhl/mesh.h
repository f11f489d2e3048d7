/* mesh.h: triangle meshes read from STL files (binary or ASCII) through assimp, with limits.
 * The only user of assimp is src/render/mesh_import.c. */
#ifndef BHL_MESH_H
#define BHL_MESH_H

#include <stddef.h>

typedef struct bhl_mesh {
    int n_tris;
    float *pos; /* 9 floats per triangle: vertices in the file's frame, m */
    float *nrm; /* 9 floats per triangle: normals recomputed from the faces */
    double bbox_min[3], bbox_max[3];
    char sha256[65]; /* of the file's bytes */
} bhl_mesh;

typedef struct bhl_mesh_limits {
    size_t max_bytes; /* file size */
    int max_triangles;
} bhl_mesh_limits;

/* defaults: 64 MiB, 2 000 000 triangles */
bhl_mesh_limits bhl_mesh_default_limits(void);

/* load a mesh; expected_sha256 may be NULL (no check).  NULL with "FILE: reason" in err. */
bhl_mesh *bhl_mesh_load(const char *path, const bhl_mesh_limits *lim, const char *expected_sha256,
                        char *err, size_t errlen);
void bhl_mesh_free(bhl_mesh *m);

#endif
