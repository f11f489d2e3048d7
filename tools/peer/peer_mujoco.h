/* peer_mujoco.h: the MuJoCo side of tools/bench_peer: the linkage loaded from the MJCF that
 * peer_mjcf.c wrote, stepped with cylinder forces, its pin loads read the way bhl_mech reports
 * ours (peer_mujoco.c); and MuJoCo's renderer on an OSMesa context (peer_gl.c, the tool's
 * only OSMesa user).  Only these two files include MuJoCo (libmujoco-dev 2.2.2). */
#ifndef PEER_MUJOCO_H
#define PEER_MUJOCO_H

#include "peer_mjcf.h"

#include "bhl/kin.h"
#include "bhl/model.h"

#include <stddef.h>
#include <stdint.h>

typedef struct peer_mj peer_mj;

/* "2.2.2" */
const char *peer_mj_version(void);

/* load and compile; NULL with MuJoCo's message */
peer_mj *peer_mj_open(const char *xml_path, const bhl_model *m, const peer_tree *t, char *err,
                      size_t errlen);
void peer_mj_close(peer_mj *p);

/* moving bodies (the world not counted) and their total mass, kg */
int peer_mj_nbody(const peer_mj *p);
double peer_mj_mass(const peer_mj *p);
/* degrees of freedom, equality constraints, constraint rows of the last step */
void peer_mj_sizes(const peer_mj *p, int *nv, int *neq, int *nefc);

/* put the linkage at these poses (one per model body; an assembled position), at rest, and
 * compute everything at it (mj_forward) */
void peer_mj_set_poses(peer_mj *p, const bhl_pose *poses);

/* what a step gives */
typedef struct peer_mj_out {
    double x_lift, x_bucket;       /* cylinder extensions after the step, m */
    double bucket_cog[2];          /* bucket + payload COG after the step, m */
    double pin[BHL_MAX_JOINTS][2]; /* revolutes: load on joint.body[0] from joint.body[1], over
                                    * the step (at its start configuration), thesis frame, N */
    double loop_gap;               /* largest connect-constraint violation, after the step, m */
} peer_mj_out;

/* one step of h with the cylinders' axial forces (+ pushes the rod out, N) as a generalised
 * force on each slide joint.  mode 0: mj_step alone (what a MuJoCo user calls; nothing read
 * back); 1: the same step with the pin loads (mj_forward, mj_rnePostConstraint, then the
 * integrator) and the positions after it, into *out */
void peer_mj_step(peer_mj *p, double f_lift, double f_bucket, int mode, peer_mj_out *out);

/* the cylinders' extensions (m) and rates (m/s) now */
void peer_mj_cylinders(const peer_mj *p, double x[2], double v[2]);
/* qpos from poses (no other computation) */
void peer_mj_poses_to_qpos(peer_mj *p, const bhl_pose *poses);
/* the mjModel and mjData, for peer_gl.c */
void *peer_mj_raw_model(peer_mj *p);
void *peer_mj_raw_data(peer_mj *p);

/* ---------------------------------------------------------------- rendering (peer_gl.c) */

typedef struct peer_gl peer_gl;

/* an OSMesa context (OSMesaCreateContextExt, RGBA, 24-bit depth, 8-bit stencil) made current
 * on this thread, then MuJoCo's rendering context for the model (mjr_makeContext) and a scene;
 * the model must have been written with render = 1.  NULL with the reason */
peer_gl *peer_gl_create(peer_mj *p, int width, int height, char *err, size_t errlen);
void peer_gl_destroy(peer_gl *g);
/* GL_RENDERER, GL_VERSION of the context */
const char *peer_gl_renderer(const peer_gl *g);
/* draw the model at these poses through the fixed camera "view" and read the frame back: RGB,
 * 3 bytes per pixel, bottom row first (glReadPixels' order) */
int peer_gl_draw(peer_gl *g, const bhl_pose *poses, uint8_t *rgb);
/* the time of the last draw's phases, s: scene update, mjr_render, mjr_readPixels */
void peer_gl_last_times(const peer_gl *g, double *update, double *render, double *read);

#endif
