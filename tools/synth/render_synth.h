/* render_synth.h: a synthetic loader-like machine built in memory (model with a render block,
 * box and cylinder meshes, context meshes) for the render tests and the render benchmark,
 * independent of the STL files and of the mechanism block. */
#ifndef BHL_TESTS_RENDER_SYNTH_H
#define BHL_TESTS_RENDER_SYNTH_H

#include "bhl/kin.h"
#include "bhl/mesh.h"
#include "bhl/model.h"
#include "bhl/render.h"

typedef struct synth_machine {
    bhl_model *model;
    bhl_mesh *body_mesh[BHL_MAX_BODIES];
    const bhl_mesh *body_mesh_c[BHL_MAX_BODIES]; /* the same, for bhl_render_opts */
    bhl_mesh *context_mesh[BHL_MAX_STATIC];      /* chassis front, wheel, cab */
    const bhl_mesh *context_mesh_c[BHL_MAX_STATIC];
    int n_tris; /* triangles of all meshes (each drawn once or twice) */
} synth_machine;

/* bodies of the synthetic machine */
enum {
    SYN_ARM = 0,     /* front arm pair (mirrored) */
    SYN_BUCKET,      /* bucket (centred) */
    SYN_LIFT_BORE,   /* lift cylinder bores (mirrored) */
    SYN_LIFT_ROD,    /* lift cylinder rods (mirrored) */
    SYN_BUCKET_BORE, /* bucket cylinder bores (mirrored) */
    SYN_BUCKET_ROD,  /* bucket cylinder rods (mirrored) */
    SYN_LINK,        /* bucket link (mirrored) */
    SYN_N_BODIES
};

/* segments: facets around each cylinder (more: more triangles).  0, or -1 */
int synth_create(synth_machine *s, int segments);
void synth_destroy(synth_machine *s);

/* poses of a lift cycle at phase u (0..1): the arm raised by up to 60 deg about the arm pivot,
 * the bucket curled back and dumped */
void synth_poses(const synth_machine *s, double u, bhl_pose *poses);

/* the renderer options that draw these meshes */
void synth_render_opts(const synth_machine *s, bhl_render_opts *o);

/* a box mesh centred on its origin (free with synth_mesh_free) */
bhl_mesh *synth_box_mesh(double sx, double sy, double sz);
void synth_mesh_free(bhl_mesh *m);

#endif
