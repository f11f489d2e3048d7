/* gl.h: the GL back end (gl_osmesa.c, the only file that includes OSMesa or GL): draws a
 * bhl_scene into a caller's RGBA buffer (the mjr_ half of the renderer) */
#ifndef BHL_RENDER_GL_H
#define BHL_RENDER_GL_H

#include "bhl/mesh.h"
#include "render/scene.h"

#include <stddef.h>
#include <stdint.h>

typedef struct bhl_gl bhl_gl;

typedef struct bhl_gl_opts {
    int width, height; /* frame, pixels */
    int aa;            /* bhl_aa */
    int samples;       /* MSAA samples, or SSAA factor per axis */
    int cull;          /* 1: skip back faces (closed meshes wound outward) */
    int tile;          /* edge of the tiles the machine is drawn in, pixels; 0: the default */
} bhl_gl_opts;

/* the default tile edge, pixels (docs/rendering.md: memory against speed) */
#define BHL_GL_DEFAULT_TILE 512

/* make the OSMesa context and the shaders, framebuffers and ground geometry.  BHL_OK;
 * BHL_EUNAVAIL when the context cannot be made (the message says what to install or set);
 * BHL_EINVAL for options the driver cannot do (e.g. more MSAA samples than it has) */
int bhl_gl_create(const bhl_gl_opts *o, bhl_gl **out, char *err, size_t errlen);
void bhl_gl_destroy(bhl_gl *g);

/* upload a mesh into a slot (once; a slot may be filled again).  BHL_OK or BHL_ENOMEM */
int bhl_gl_upload(bhl_gl *g, int slot, const bhl_mesh *mesh, char *err, size_t errlen);

/* draw the scene into rgba (width * height * 4 bytes, top row first, 4-byte aligned); returns
 * when the pixels are there.  The context must be used from one thread at a time.  BHL_OK,
 * BHL_EUNAVAIL (the context cannot be bound), or BHL_EINVAL with a GL error in err */
int bhl_gl_draw(bhl_gl *g, const bhl_scene *s, uint8_t *rgba, char *err, size_t errlen);

/* 1: restore, draw and resolve the whole frame instead of the machine's rectangle (the output
 * must not change: tests compare the two) */
void bhl_gl_set_full_frame(bhl_gl *g, int on);

/* the driver's name ("llvmpipe (LLVM 15.0.6, 256 bits)") */
const char *bhl_gl_renderer_name(const bhl_gl *g);

/* ---------------------------------------------------------------- the module
 * gl_osmesa.c is built as a loadable module (bhlsim-gl.so) with every symbol hidden but
 * bhl_gl_module_api; gl_module.c (in the library) loads it with dlopen the first time a GL
 * context is asked for and forwards the functions above through this table.  Only
 * `bhlsim render` (and what renders) maps OSMesa and Mesa's LLVM, some 45 MB resident and
 * 80 ms of relocations at every start of the other verbs. */
#define BHL_GL_API_VERSION 1
typedef struct bhl_gl_api {
    int version; /* BHL_GL_API_VERSION */
    int (*create)(const bhl_gl_opts *o, bhl_gl **out, char *err, size_t errlen);
    void (*destroy)(bhl_gl *g);
    int (*upload)(bhl_gl *g, int slot, const bhl_mesh *mesh, char *err, size_t errlen);
    int (*draw)(bhl_gl *g, const bhl_scene *s, uint8_t *rgba, char *err, size_t errlen);
    void (*set_full_frame)(bhl_gl *g, int on);
    const char *(*renderer_name)(const bhl_gl *g);
} bhl_gl_api;
#define BHL_GL_MODULE_ENTRY "bhl_gl_module_api"
typedef const bhl_gl_api *(*bhl_gl_module_fn)(void);

#endif
