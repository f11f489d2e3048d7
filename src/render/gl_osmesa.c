/* gl_osmesa.c: the GL back end on OSMesa (llvmpipe): the only file that includes OSMesa/GL.
 *
 * A core-profile 3.3 context; one vertex buffer per mesh uploaded once; per-instance model and
 * normal matrices and material uniforms; Blinn-Phong lighting with a key light, a fill light
 * and a sky/ground hemisphere ambient, toned and written out as sRGB; the machine's shadow on
 * the ground; a ground quad whose grid is drawn in its fragment shader (anti-aliased lines from
 * screen-space derivatives); a sky gradient.
 *
 * How a frame is made (the measurements behind each step are in docs/rendering.md):
 *  - the camera does not move during a render, so the background (sky, ground, grid) is drawn
 *    once, anti-aliased, and kept in memory as a finished image;
 *  - the machine is drawn over a transparent background, tile by tile on a fixed grid, only
 *    in the tiles the machine's rectangle reaches (bhl_scene_screen_rect); each tile is
 *    resolved (MSAA) or downsampled (SSAA) into premultiplied RGBA and composited over the
 *    background on the CPU;
 *  - the shadow is a mask of the shadowed ground at half the output's resolution (light-facing
 *    triangles flattened onto the ground along the key light), sampled bilinearly (soft
 *    edges) to darken the background before the machine goes over it:
 *    out = machine + background * (1 - strength * mask) * (1 - alpha); so only the machine's
 *    own rectangle (without its shadow) goes through the multisampled tiles;
 *  - the pixels come back with glReadPixels, top row first (GL_MESA_pack_invert); OSMesa's own
 *    colour buffer (a 16 x 16 dummy) is never drawn, so glFinish never copies it;
 *  - the mesh lighting runs per vertex (see shaders/mesh.vert);
 *  - a frame in which nothing moved (a machine at rest) is the last frame again.
 * Tiles bound the memory (a 512 x 512 MSAA tile is 8 MiB whatever the frame size); the output
 * does not depend on the rectangle or the tiles (tested against drawing every tile).
 *
 * The shaders are GLSL files (shaders/, embedded as gl_shaders.h by the build); the CPU half
 * of the compositing (the shadow mask, shading and compositing in fixed point, rectangles) is
 * GL-free and tested on its own (compose.c); what a scene is and whether it moved is scene.c's.
 */
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include "render/compose.h"
#include "render/gl.h"

#include "gl_shaders.h"

#include "bhl/bhl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the GL version we ask for */
#define GL_MAJOR 3
#define GL_MINOR 3
/* OSMesa's own colour buffer: bound, never drawn */
#define DUMMY_SIDE 16
/* the shadow mask's resolution: 1/this of the output's per axis (sampled bilinearly) */
#define SHADOW_MASK_DIVISOR 2
/* a frame whose instances all moved less than this since the last one drawn (every entry of
 * every model matrix: metres and cosines) is the last one again, not drawn anew (a machine at
 * rest: 1 nm is 1e-7 pixels at the camera's distances) */
#define STILL_TOLERANCE 1e-9
/* a mesh counts as dipping below the ground this far under it, m */
#define DIP_TOLERANCE 1e-3
/* GL_MESA_pack_invert (not in every glext.h) */
#ifndef GL_PACK_INVERT_MESA
#define GL_PACK_INVERT_MESA 0x8758
#endif

/* what the cached background depends on */
typedef struct bg_key {
    double viewproj[16];
    double eye[3];
    bhl_ground ground;
    bhl_light key;
    float ambient_sky[3], sky_top[3], sky_horizon[3];
} bg_key;

struct bhl_gl {
    OSMesaContext ctx;
    int width, height; /* output, pixels */
    int aa, samples;
    int pack_invert;
    int full_frame; /* 1: draw every tile, not only the machine's rectangle (tests) */
    int cull;       /* 1: back faces are not drawn (closed, outward-wound meshes) */
    uint8_t dummy[DUMMY_SIDE * DUMMY_SIDE * 4];
    char name[128];
    /* programs and their uniforms */
    GLuint prog_mesh, prog_shadow, prog_ground, prog_sky, prog_down, prog_depth;
    struct {
        GLint model, normal, viewproj, eye, key_dir, key_col, fill_dir, fill_col, amb_sky,
            amb_ground, diffuse, spec, shin;
    } um;
    struct {
        GLint model, viewproj, light, ground;
    } ush;
    struct {
        GLint viewproj;
    } ugd;
    struct {
        GLint viewproj, eye, color, minor, major, spacing, major_every, line_px, center, fade, fog,
            horizon;
    } ug;
    struct {
        GLint inv_viewproj, eye, top, horizon;
    } us;
    struct {
        GLint src, factor;
    } ud;
    /* geometry */
    GLuint vao_empty;
    GLuint vao_ground, vbo_ground;
    GLuint vao[BHL_SCENE_MESH_SLOTS], vbo[BHL_SCENE_MESH_SLOTS];
    GLsizei n_vertices[BHL_SCENE_MESH_SLOTS];
    /* the tile render target (multisampled for MSAA, supersampled for SSAA) and its
     * single-sample resolve target */
    int tile;   /* tile edge, output pixels */
    int tw, th; /* render target size (tile, times the SSAA factor) */
    GLuint fb_tile, rb_tile_color, tex_tile_color, rb_tile_depth;
    GLuint fb_tile_out, rb_tile_out;
    /* the shadow mask: its render target and, in memory, its texels and weights */
    GLuint fb_mask, rb_mask;
    bhl_shadow_mask mask;
    /* in memory: the finished background, one tile of read-back pixels */
    uint8_t *bg;
    uint8_t *tile_px;
    /* the last frame drawn (before the HUD) inside its rectangle, and its scene */
    bhl_scene *last_scene;
    uint8_t *last_px;
    size_t last_cap;
    int last_rect[4], last_valid, last_full;
    int bg_valid;
    bg_key bg_for;
};

/* ---------------------------------------------------------------- helpers */

static GLuint compile(GLenum type, const char *src, const char *what, char *err, size_t errlen)
{
    GLuint sh = glCreateShader(type);
    glShaderSource(sh, 1, &src, NULL);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[400] = "";
        glGetShaderInfoLog(sh, sizeof log, NULL, log);
        log[strcspn(log, "\n")] = '\0';
        snprintf(err, errlen, "GL: %s shader: %s", what, log);
        glDeleteShader(sh);
        return 0;
    }
    return sh;
}

static GLuint program(const char *vs, const char *fs, const char *what, char *err, size_t errlen)
{
    GLuint v = compile(GL_VERTEX_SHADER, vs, what, err, errlen);
    if (!v) return 0;
    GLuint f = compile(GL_FRAGMENT_SHADER, fs, what, err, errlen);
    if (!f) {
        glDeleteShader(v);
        return 0;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, v);
    glAttachShader(p, f);
    glLinkProgram(p);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[400] = "";
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        log[strcspn(log, "\n")] = '\0';
        snprintf(err, errlen, "GL: %s program: %s", what, log);
        glDeleteProgram(p);
        return 0;
    }
    return p;
}

static void mat4f(const double *m, GLfloat *f, int n)
{
    for (int i = 0; i < n; i++) f[i] = (GLfloat)m[i];
}

static void uniform_mat4(GLint loc, const double m[16])
{
    GLfloat f[16];
    mat4f(m, f, 16);
    glUniformMatrix4fv(loc, 1, GL_FALSE, f);
}

static void uniform_v3d(GLint loc, const double v[3])
{
    glUniform3f(loc, (GLfloat)v[0], (GLfloat)v[1], (GLfloat)v[2]);
}

/* bind the context (OSMesa's colour buffer is the dummy) */
static int make_current(bhl_gl *g)
{
    if (OSMesaGetCurrentContext() == g->ctx) return 0;
    if (!OSMesaMakeCurrent(g->ctx, g->dummy, GL_UNSIGNED_BYTE, DUMMY_SIDE, DUMMY_SIDE)) return -1;
    return 0;
}

static int has_extension(const char *name)
{
    GLint n = 0;
    glGetIntegerv(GL_NUM_EXTENSIONS, &n);
    for (GLint i = 0; i < n; i++) {
        const char *e = (const char *)glGetStringi(GL_EXTENSIONS, (GLuint)i);
        if (e && strcmp(e, name) == 0) return 1;
    }
    return 0;
}

/* ---------------------------------------------------------------- set-up */

static int setup_programs(bhl_gl *g, char *err, size_t errlen)
{
    g->prog_mesh = program(SHADER_MESH_VERT, SHADER_MESH_FRAG, "mesh", err, errlen);
    g->prog_shadow = program(SHADER_SHADOW_VERT, SHADER_MASK_FRAG, "shadow", err, errlen);
    g->prog_ground = program(SHADER_GROUND_VERT, SHADER_GROUND_FRAG, "ground", err, errlen);
    g->prog_sky = program(SHADER_FULLSCREEN_VERT, SHADER_SKY_FRAG, "sky", err, errlen);
    g->prog_down = program(SHADER_PLAIN_VERT, SHADER_DOWN_FRAG, "downsample", err, errlen);
    g->prog_depth = program(SHADER_GROUND_VERT, SHADER_DEPTH_FRAG, "ground depth", err, errlen);
    if (!g->prog_mesh || !g->prog_shadow || !g->prog_ground || !g->prog_sky || !g->prog_down ||
        !g->prog_depth)
        return -1;
    GLuint p = g->prog_mesh;
    g->um.model = glGetUniformLocation(p, "u_model");
    g->um.normal = glGetUniformLocation(p, "u_normal");
    g->um.viewproj = glGetUniformLocation(p, "u_viewproj");
    g->um.eye = glGetUniformLocation(p, "u_eye");
    g->um.key_dir = glGetUniformLocation(p, "u_key_dir");
    g->um.key_col = glGetUniformLocation(p, "u_key_col");
    g->um.fill_dir = glGetUniformLocation(p, "u_fill_dir");
    g->um.fill_col = glGetUniformLocation(p, "u_fill_col");
    g->um.amb_sky = glGetUniformLocation(p, "u_amb_sky");
    g->um.amb_ground = glGetUniformLocation(p, "u_amb_ground");
    g->um.diffuse = glGetUniformLocation(p, "u_diffuse");
    g->um.spec = glGetUniformLocation(p, "u_spec");
    g->um.shin = glGetUniformLocation(p, "u_shin");
    p = g->prog_shadow;
    g->ush.model = glGetUniformLocation(p, "u_model");
    g->ush.viewproj = glGetUniformLocation(p, "u_viewproj");
    g->ush.light = glGetUniformLocation(p, "u_light");
    g->ush.ground = glGetUniformLocation(p, "u_ground");
    p = g->prog_ground;
    g->ug.viewproj = glGetUniformLocation(p, "u_viewproj");
    g->ug.eye = glGetUniformLocation(p, "u_eye");
    g->ug.color = glGetUniformLocation(p, "u_color");
    g->ug.minor = glGetUniformLocation(p, "u_minor");
    g->ug.major = glGetUniformLocation(p, "u_major");
    g->ug.horizon = glGetUniformLocation(p, "u_horizon");
    g->ug.spacing = glGetUniformLocation(p, "u_spacing");
    g->ug.major_every = glGetUniformLocation(p, "u_major_every");
    g->ug.line_px = glGetUniformLocation(p, "u_line_px");
    g->ug.center = glGetUniformLocation(p, "u_center");
    g->ug.fade = glGetUniformLocation(p, "u_fade");
    g->ug.fog = glGetUniformLocation(p, "u_fog");
    p = g->prog_sky;
    g->us.inv_viewproj = glGetUniformLocation(p, "u_inv_viewproj");
    g->us.eye = glGetUniformLocation(p, "u_eye");
    g->us.top = glGetUniformLocation(p, "u_top");
    g->us.horizon = glGetUniformLocation(p, "u_horizon");
    p = g->prog_down;
    g->ud.src = glGetUniformLocation(p, "u_src");
    g->ud.factor = glGetUniformLocation(p, "u_factor");
    g->ugd.viewproj = glGetUniformLocation(g->prog_depth, "u_viewproj");
    return 0;
}

/* a renderbuffer of a format, multisampled when samples > 1 */
static GLuint renderbuffer(GLenum format, int samples, int w, int h)
{
    GLuint rb;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    if (samples > 1)
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, w, h);
    else
        glRenderbufferStorage(GL_RENDERBUFFER, format, w, h);
    return rb;
}

/* a framebuffer of a colour renderbuffer or texture and an optional depth one */
static GLuint framebuffer(GLuint color_rb, GLuint color_tex, GLuint ds_rb)
{
    GLuint fb;
    glGenFramebuffers(1, &fb);
    glBindFramebuffer(GL_FRAMEBUFFER, fb);
    if (color_tex)
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex, 0);
    else
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
    if (ds_rb)
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, ds_rb);
    return fb;
}

static GLuint texture(int w, int h)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    return t;
}

static int setup_framebuffers(bhl_gl *g, char *err, size_t errlen)
{
    GLint max_samples = 0, max_size = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
    int ms = g->aa == BHL_AA_MSAA ? g->samples : 1;
    int k = g->aa == BHL_AA_SSAA ? g->samples : 1;
    if (ms > max_samples) {
        snprintf(err, errlen, "GL: %d MSAA samples asked, %s has at most %d", ms, g->name,
                 max_samples);
        return -1;
    }
    /* tiles no larger than the frame */
    int side = g->width > g->height ? g->width : g->height;
    if (g->tile > side) g->tile = side;
    g->tw = g->th = g->tile * k;
    if (g->tw > max_size) {
        snprintf(err, errlen, "GL: tiles of %d x %d exceed %s's limit %d", g->tw, g->th, g->name,
                 max_size);
        return -1;
    }
    /* the tile target: a supersampled tile's colour is a texture for the downsampling */
    if (g->aa == BHL_AA_SSAA)
        g->tex_tile_color = texture(g->tw, g->th);
    else
        g->rb_tile_color = renderbuffer(GL_RGBA8, ms, g->tw, g->th);
    g->rb_tile_depth = renderbuffer(GL_DEPTH_COMPONENT24, ms, g->tw, g->th);
    g->fb_tile = framebuffer(g->rb_tile_color, g->tex_tile_color, g->rb_tile_depth);
    g->rb_tile_out = renderbuffer(GL_RGBA8, 1, g->tile, g->tile);
    g->fb_tile_out = framebuffer(g->rb_tile_out, 0, 0);
    if (bhl_mask_init(&g->mask, g->width, g->height, SHADOW_MASK_DIVISOR) != BHL_OK) {
        snprintf(err, errlen, "GL: out of memory for a %d x %d frame", g->width, g->height);
        return -1;
    }
    g->rb_mask = renderbuffer(GL_R8, 1, g->mask.w, g->mask.h);
    g->fb_mask = framebuffer(g->rb_mask, 0, 0);
    GLuint fbs[3] = {g->fb_tile, g->fb_tile_out, g->fb_mask};
    for (int i = 0; i < 3; i++) {
        glBindFramebuffer(GL_FRAMEBUFFER, fbs[i]);
        GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (st != GL_FRAMEBUFFER_COMPLETE) {
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            snprintf(err, errlen, "GL: framebuffer %d incomplete (status 0x%x)", i, (unsigned)st);
            return -1;
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    g->bg = malloc((size_t)g->width * g->height * 4);
    g->tile_px = malloc((size_t)g->tile * g->tile * 4);
    if (!g->bg || !g->tile_px) {
        snprintf(err, errlen, "GL: out of memory for a %d x %d frame", g->width, g->height);
        return -1;
    }
    return 0;
}

/* the ground: two triangles; the scene's ground sets their extent at draw time */
static void setup_ground(bhl_gl *g)
{
    glGenVertexArrays(1, &g->vao_empty);
    glGenVertexArrays(1, &g->vao_ground);
    glGenBuffers(1, &g->vbo_ground);
    glBindVertexArray(g->vao_ground);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo_ground);
    glBufferData(GL_ARRAY_BUFFER, 6 * 3 * sizeof(GLfloat), NULL, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(GLfloat), (void *)0);
    glBindVertexArray(0);
}

int bhl_gl_create(const bhl_gl_opts *o, bhl_gl **out, char *err, size_t errlen)
{
    *out = NULL;
    if (o->width < 1 || o->height < 1 || o->aa < BHL_AA_NONE || o->aa > BHL_AA_SSAA ||
        (o->aa != BHL_AA_NONE && o->samples < 2)) {
        snprintf(err, errlen, "GL: bad frame size %d x %d or anti-aliasing %d x %d", o->width,
                 o->height, o->aa, o->samples);
        return BHL_EINVAL;
    }
    bhl_gl *g = calloc(1, sizeof *g);
    if (!g) {
        snprintf(err, errlen, "GL: out of memory");
        return BHL_ENOMEM;
    }
    g->width = o->width;
    g->height = o->height;
    g->aa = o->aa;
    g->samples = o->aa == BHL_AA_NONE ? 1 : o->samples;
    g->cull = o->cull;
    g->tile = o->tile > 0 ? o->tile : BHL_GL_DEFAULT_TILE;
    if (g->tile < 16) g->tile = 16;

    /* Mesa's OSMesa crashes inside OSMesaCreateContextAttribs when GALLIUM_DRIVER names a
     * driver it cannot load (measured: "bogus", "swrast", "zink"), so refuse those here */
    const char *drv = getenv("GALLIUM_DRIVER");
    if (drv && strcmp(drv, "llvmpipe") != 0 && strcmp(drv, "softpipe") != 0) {
        snprintf(err, errlen,
                 "OSMesa: GALLIUM_DRIVER=%s cannot drive off-screen rendering (llvmpipe or "
                 "softpipe only); unset it",
                 drv);
        free(g);
        return BHL_EUNAVAIL;
    }
    /* a core-profile context; every buffer we draw into is a framebuffer object */
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           GL_MAJOR,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           GL_MINOR,
                           0};
    g->ctx = OSMesaCreateContextAttribs(attribs, NULL);
    if (!g->ctx) {
        snprintf(err, errlen,
                 "OSMesa: cannot create an OpenGL %d.%d core context (needs Mesa's gallium "
                 "OSMesa with llvmpipe or softpipe: install libosmesa6; GALLIUM_DRIVER, if "
                 "set, must name one of them)",
                 GL_MAJOR, GL_MINOR);
        free(g);
        return BHL_EUNAVAIL;
    }
    if (make_current(g)) {
        snprintf(err, errlen, "OSMesa: cannot make the context current");
        OSMesaDestroyContext(g->ctx);
        free(g);
        return BHL_EUNAVAIL;
    }
    const char *name = (const char *)glGetString(GL_RENDERER);
    snprintf(g->name, sizeof g->name, "%s", name ? name : "unknown renderer");
    g->pack_invert = has_extension("GL_MESA_pack_invert");

    int rc = BHL_OK;
    if (setup_programs(g, err, errlen))
        rc = BHL_EUNAVAIL;
    else if (setup_framebuffers(g, err, errlen))
        rc = BHL_EINVAL;
    if (rc == BHL_OK) {
        setup_ground(g);
        GLenum e = glGetError();
        if (e != GL_NO_ERROR) {
            snprintf(err, errlen, "GL: error 0x%x while setting up", (unsigned)e);
            rc = e == GL_OUT_OF_MEMORY ? BHL_ENOMEM : BHL_EUNAVAIL;
        }
    }
    if (rc != BHL_OK) {
        bhl_gl_destroy(g);
        return rc;
    }
    *out = g;
    return BHL_OK;
}

void bhl_gl_destroy(bhl_gl *g)
{
    if (!g) return;
    if (g->ctx && make_current(g) == 0) {
        for (int i = 0; i < BHL_SCENE_MESH_SLOTS; i++) {
            if (g->vbo[i]) glDeleteBuffers(1, &g->vbo[i]);
            if (g->vao[i]) glDeleteVertexArrays(1, &g->vao[i]);
        }
        if (g->vbo_ground) glDeleteBuffers(1, &g->vbo_ground);
        if (g->vao_ground) glDeleteVertexArrays(1, &g->vao_ground);
        if (g->vao_empty) glDeleteVertexArrays(1, &g->vao_empty);
        GLuint fbs[3] = {g->fb_tile, g->fb_tile_out, g->fb_mask};
        GLuint rbs[4] = {g->rb_tile_color, g->rb_tile_depth, g->rb_tile_out, g->rb_mask};
        for (int i = 0; i < 3; i++)
            if (fbs[i]) glDeleteFramebuffers(1, &fbs[i]);
        for (int i = 0; i < 4; i++)
            if (rbs[i]) glDeleteRenderbuffers(1, &rbs[i]);
        if (g->tex_tile_color) glDeleteTextures(1, &g->tex_tile_color);
        GLuint progs[6] = {g->prog_mesh, g->prog_shadow, g->prog_ground,
                           g->prog_sky,  g->prog_down,   g->prog_depth};
        for (int i = 0; i < 6; i++)
            if (progs[i]) glDeleteProgram(progs[i]);
        OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);
    }
    if (g->ctx) OSMesaDestroyContext(g->ctx);
    free(g->bg);
    free(g->tile_px);
    free(g->last_scene);
    free(g->last_px);
    bhl_mask_free(&g->mask);
    free(g);
}

const char *bhl_gl_renderer_name(const bhl_gl *g)
{
    return g->name;
}

void bhl_gl_set_full_frame(bhl_gl *g, int on)
{
    g->full_frame = on;
}

/* ---------------------------------------------------------------- meshes */

int bhl_gl_upload(bhl_gl *g, int slot, const bhl_mesh *mesh, char *err, size_t errlen)
{
    if (slot < 0 || slot >= BHL_SCENE_MESH_SLOTS || !mesh || mesh->n_tris < 1) {
        snprintf(err, errlen, "GL: bad mesh slot %d or empty mesh", slot);
        return BHL_EINVAL;
    }
    size_t nv = (size_t)mesh->n_tris * 3;
    GLfloat *v = malloc(nv * 6 * sizeof *v);
    if (!v) {
        snprintf(err, errlen, "GL: out of memory for a mesh of %d triangles", mesh->n_tris);
        return BHL_ENOMEM;
    }
    /* interleave positions and normals: x y z nx ny nz per vertex */
    for (size_t i = 0; i < nv; i++) {
        memcpy(v + 6 * i, mesh->pos + 3 * i, 3 * sizeof *v);
        memcpy(v + 6 * i + 3, mesh->nrm + 3 * i, 3 * sizeof *v);
    }
    if (make_current(g)) {
        free(v);
        snprintf(err, errlen, "OSMesa: cannot make the context current");
        return BHL_EUNAVAIL;
    }
    if (!g->vao[slot]) {
        glGenVertexArrays(1, &g->vao[slot]);
        glGenBuffers(1, &g->vbo[slot]);
    }
    glBindVertexArray(g->vao[slot]);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo[slot]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(nv * 6 * sizeof *v), v, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat), (void *)0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat),
                          (void *)(3 * sizeof(GLfloat)));
    glBindVertexArray(0);
    free(v);
    g->n_vertices[slot] = (GLsizei)nv;
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        g->n_vertices[slot] = 0;
        snprintf(err, errlen, "GL: error 0x%x uploading %d triangles", (unsigned)e, mesh->n_tris);
        return e == GL_OUT_OF_MEMORY ? BHL_ENOMEM : BHL_EINVAL;
    }
    return BHL_OK;
}

/* ---------------------------------------------------------------- drawing */

static void draw_meshes(bhl_gl *g, const bhl_scene *s, const unsigned char *mask)
{
    glUseProgram(g->prog_mesh);
    uniform_mat4(g->um.viewproj, s->viewproj);
    uniform_v3d(g->um.eye, s->cam.eye);
    glUniform3fv(g->um.key_dir, 1, s->key.dir);
    glUniform3fv(g->um.key_col, 1, s->key.color);
    glUniform3fv(g->um.fill_dir, 1, s->fill.dir);
    glUniform3fv(g->um.fill_col, 1, s->fill.color);
    glUniform3fv(g->um.amb_sky, 1, s->ambient_sky);
    glUniform3fv(g->um.amb_ground, 1, s->ambient_ground);
    for (int i = 0; i < s->n_inst; i++) {
        const bhl_instance *in = &s->inst[i];
        if (!g->n_vertices[in->mesh] || !mask[i]) continue;
        const bhl_scene_material *mt = &s->materials[in->material];
        GLfloat nm[9];
        mat4f(in->normal, nm, 9);
        uniform_mat4(g->um.model, in->model);
        glUniformMatrix3fv(g->um.normal, 1, GL_FALSE, nm);
        glUniform3fv(g->um.diffuse, 1, mt->diffuse);
        glUniform1f(g->um.spec, mt->specular);
        glUniform1f(g->um.shin, mt->shininess);
        /* a reflected member winds its triangles the other way */
        glFrontFace(in->reflected ? GL_CW : GL_CCW);
        glBindVertexArray(g->vao[in->mesh]);
        glDrawArrays(GL_TRIANGLES, 0, g->n_vertices[in->mesh]);
    }
}

/* the shadow mask of this frame, read back and blurred: 255 where the machine's shadow falls
 * on the ground */
static void draw_shadow_mask(bhl_gl *g, const bhl_scene *s)
{
    glBindFramebuffer(GL_FRAMEBUFFER, g->fb_mask);
    glViewport(0, 0, g->mask.w, g->mask.h);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DEPTH_TEST);
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(g->prog_shadow);
    uniform_mat4(g->ush.viewproj, s->viewproj);
    glUniform3fv(g->ush.light, 1, s->shadow.dir);
    glUniform1f(g->ush.ground, (GLfloat)s->ground.y);
    /* a closed mesh's shadow is the shadow of its faces toward the light: those project onto
     * the ground with their winding kept, as the camera above the ground sees it */
    if (g->cull) glEnable(GL_CULL_FACE);
    for (int i = 0; i < s->n_inst; i++) {
        const bhl_instance *in = &s->inst[i];
        if (!g->n_vertices[in->mesh]) continue;
        glFrontFace(in->reflected ? GL_CW : GL_CCW);
        uniform_mat4(g->ush.model, in->model);
        glBindVertexArray(g->vao[in->mesh]);
        glDrawArrays(GL_TRIANGLES, 0, g->n_vertices[in->mesh]);
    }
    glDisable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g->fb_mask);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    if (g->pack_invert) glPixelStorei(GL_PACK_INVERT_MESA, 1);
    glReadPixels(0, 0, g->mask.w, g->mask.h, GL_RED, GL_UNSIGNED_BYTE, g->mask.texels);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    bhl_mask_blur(&g->mask);
    /* without the extension the rows came bottom first */
    if (!g->pack_invert) bhl_mask_flip(&g->mask);
}

/* the shaders' tone curve and exact sRGB encoding, for colours shaded once per frame */
static double tone1(double x)
{
    x = (x > 0 ? x : 0) * BHL_GLSL_EXPOSURE;
    double y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    return y < 0 ? 0 : y > 1 ? 1 : y;
}

static double srgb1(double c)
{
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

/* an albedo on the ground plane (normal +y): hemisphere ambient from the sky and the key
 * light, toned and encoded */
static void ground_color(const bhl_scene *s, const float albedo[3], GLfloat out[3])
{
    double key = s->key.dir[1] > 0 ? s->key.dir[1] : 0;
    for (int i = 0; i < 3; i++)
        out[i] = (GLfloat)srgb1(tone1(albedo[i] * (s->ambient_sky[i] + s->key.color[i] * key)));
}

static void draw_ground(bhl_gl *g, const bhl_scene *s)
{
    const bhl_ground *gr = &s->ground;
    double x0 = gr->center[0] - gr->half_extent, x1 = gr->center[0] + gr->half_extent;
    double z0 = gr->center[1] - gr->half_extent, z1 = gr->center[1] + gr->half_extent;
    GLfloat y = (GLfloat)gr->y;
    GLfloat quad[18] = {(GLfloat)x0, y, (GLfloat)z0, (GLfloat)x1, y, (GLfloat)z1,
                        (GLfloat)x1, y, (GLfloat)z0, (GLfloat)x0, y, (GLfloat)z0,
                        (GLfloat)x0, y, (GLfloat)z1, (GLfloat)x1, y, (GLfloat)z1};
    GLfloat plane[3], minor[3], major[3], hz[3];
    ground_color(s, gr->color, plane);
    ground_color(s, gr->minor_color, minor);
    ground_color(s, gr->major_color, major);
    for (int i = 0; i < 3; i++) hz[i] = (GLfloat)srgb1(s->sky_horizon[i]);
    glUseProgram(g->prog_ground);
    uniform_mat4(g->ug.viewproj, s->viewproj);
    uniform_v3d(g->ug.eye, s->cam.eye);
    glUniform3fv(g->ug.color, 1, plane);
    glUniform3fv(g->ug.minor, 1, minor);
    glUniform3fv(g->ug.major, 1, major);
    /* the fog ends in the sky's horizon colour */
    glUniform3fv(g->ug.horizon, 1, hz);
    glUniform1f(g->ug.spacing, (GLfloat)gr->spacing);
    glUniform1f(g->ug.major_every, (GLfloat)gr->major_every);
    /* line widths are in output pixels: a supersampled buffer has more of them */
    glUniform1f(g->ug.line_px, (GLfloat)(gr->line_width * (g->aa == BHL_AA_SSAA ? g->samples : 1)));
    glUniform2f(g->ug.center, (GLfloat)s->cam.target[0], (GLfloat)s->cam.target[2]);
    glUniform2f(g->ug.fade, (GLfloat)gr->fade_near, (GLfloat)gr->fade_far);
    glUniform2f(g->ug.fog, (GLfloat)(gr->fog_near), (GLfloat)(gr->fog_far));
    glBindVertexArray(g->vao_ground);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo_ground);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof quad, quad);
    glDrawArrays(GL_TRIANGLES, 0, 6);
}

static void draw_sky(bhl_gl *g, const bhl_scene *s)
{
    double inv[16];
    if (!bhl_mat4_invert(s->viewproj, inv)) return;
    GLfloat top[3], hz[3];
    for (int i = 0; i < 3; i++) {
        top[i] = (GLfloat)srgb1(s->sky_top[i]);
        hz[i] = (GLfloat)srgb1(s->sky_horizon[i]);
    }
    glUseProgram(g->prog_sky);
    uniform_mat4(g->us.inv_viewproj, inv);
    uniform_v3d(g->us.eye, s->cam.eye);
    glUniform3fv(g->us.top, 1, top);
    glUniform3fv(g->us.horizon, 1, hz);
    /* only where nothing was drawn: the triangle sits on the far plane */
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glBindVertexArray(g->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
}

/* ---------------------------------------------------------------- frames */

/* the background's inputs from the scene */
static void background_key(const bhl_scene *s, bg_key *k)
{
    memset(k, 0, sizeof *k);
    memcpy(k->viewproj, s->viewproj, sizeof k->viewproj);
    memcpy(k->eye, s->cam.eye, sizeof k->eye);
    k->ground = s->ground;
    k->key = s->key;
    memcpy(k->ambient_sky, s->ambient_sky, sizeof k->ambient_sky);
    memcpy(k->sky_top, s->sky_top, sizeof k->sky_top);
    memcpy(k->sky_horizon, s->sky_horizon, sizeof k->sky_horizon);
}

/* bind the tile target cleared (transparent, far), the whole frame's viewport shifted so that
 * tile t's output pixels land on it, scissored to r (output pixels) */
static void bind_tile(bhl_gl *g, const int t[4], const int r[4])
{
    int k = g->aa == BHL_AA_SSAA ? g->samples : 1;
    glBindFramebuffer(GL_FRAMEBUFFER, g->fb_tile);
    /* the whole target: llvmpipe clears it at memset speed, a scissored part it draws */
    glDisable(GL_SCISSOR_TEST);
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glViewport(-t[0] * k, -t[1] * k, g->width * k, g->height * k);
    glEnable(GL_SCISSOR_TEST);
    glScissor((r[0] - t[0]) * k, (r[1] - t[1]) * k, (r[2] - r[0]) * k, (r[3] - r[1]) * k);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
}

/* the tile target's r (output pixels) resolved; the framebuffer to read it from */
static GLuint resolve_tile(bhl_gl *g, const int t[4], const int r[4])
{
    int x0 = r[0] - t[0], y0 = r[1] - t[1], x1 = r[2] - t[0], y1 = r[3] - t[1];
    if (g->aa == BHL_AA_NONE) return g->fb_tile;
    if (g->aa == BHL_AA_SSAA) {
        glBindFramebuffer(GL_FRAMEBUFFER, g->fb_tile_out);
        glViewport(0, 0, g->tile, g->tile);
        glEnable(GL_SCISSOR_TEST);
        glScissor(x0, y0, x1 - x0, y1 - y0);
        glDisable(GL_DEPTH_TEST);
        glUseProgram(g->prog_down);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, g->tex_tile_color);
        glUniform1i(g->ud.src, 0);
        glUniform1i(g->ud.factor, g->samples);
        glBindVertexArray(g->vao_empty);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDisable(GL_SCISSOR_TEST);
    } else {
        glDisable(GL_SCISSOR_TEST);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, g->fb_tile);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g->fb_tile_out);
        glBlitFramebuffer(x0, y0, x1, y1, x0, y0, x1, y1, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    return g->fb_tile_out;
}

/* r (output pixels) of a resolved tile into tile_px, top row first, tightly packed */
static void read_tile(bhl_gl *g, GLuint fb, const int t[4], const int r[4])
{
    int w = r[2] - r[0], h = r[3] - r[1];
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fb);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    if (g->pack_invert) glPixelStorei(GL_PACK_INVERT_MESA, 1);
    glReadPixels(r[0] - t[0], r[1] - t[1], w, h, GL_RGBA, GL_UNSIGNED_BYTE, g->tile_px);
    if (g->pack_invert) return;
    /* without the extension the rows came bottom first */
    uint8_t tmp[4096];
    size_t row = (size_t)w * 4;
    for (int y = 0; y < h / 2; y++) {
        uint8_t *a = g->tile_px + (size_t)y * row, *b = g->tile_px + (size_t)(h - 1 - y) * row;
        for (size_t off = 0; off < row; off += sizeof tmp) {
            size_t n = row - off < sizeof tmp ? row - off : sizeof tmp;
            memcpy(tmp, a + off, n);
            memcpy(a + off, b + off, n);
            memcpy(b + off, tmp, n);
        }
    }
}

/* sky, ground and grid, tile by tile, into the background image */
static void draw_background(bhl_gl *g, const bhl_scene *s)
{
    const int full[4] = {0, 0, g->width, g->height};
    for (int ty = 0; ty < g->height; ty += g->tile)
        for (int tx = 0; tx < g->width; tx += g->tile) {
            int t[4] = {tx, ty, tx + g->tile, ty + g->tile}, r[4];
            bhl_rect_and(t, full, r);
            bind_tile(g, t, r);
            draw_ground(g, s);
            draw_sky(g, s);
            GLuint fb = resolve_tile(g, t, r);
            read_tile(g, fb, t, r);
            bhl_compose_put(g->bg, g->width, g->height, r, g->tile_px);
        }
}

/* the ground's depth in the bound tile (colour untouched) */
static void draw_ground_depth(bhl_gl *g, const bhl_scene *s)
{
    const bhl_ground *gr = &s->ground;
    double x0 = gr->center[0] - gr->half_extent, x1 = gr->center[0] + gr->half_extent;
    double z0 = gr->center[1] - gr->half_extent, z1 = gr->center[1] + gr->half_extent;
    GLfloat y = (GLfloat)gr->y;
    GLfloat quad[18] = {(GLfloat)x0, y, (GLfloat)z0, (GLfloat)x1, y, (GLfloat)z1,
                        (GLfloat)x1, y, (GLfloat)z0, (GLfloat)x0, y, (GLfloat)z0,
                        (GLfloat)x0, y, (GLfloat)z1, (GLfloat)x1, y, (GLfloat)z1};
    glUseProgram(g->prog_depth);
    uniform_mat4(g->ugd.viewproj, s->viewproj);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glBindVertexArray(g->vao_ground);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo_ground);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof quad, quad);
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

/* is this scene the last frame's, but for instance motion below STILL_TOLERANCE */
static int same_as_last(const bhl_gl *g, const bhl_scene *s)
{
    return g->last_valid && g->last_scene && g->last_full == g->full_frame &&
           bhl_scene_still(g->last_scene, s, STILL_TOLERANCE);
}

/* keep r of the finished frame (and its scene) for the next one */
static void keep_last(bhl_gl *g, const bhl_scene *s, const int r[4], const uint8_t *rgba)
{
    g->last_valid = 0;
    if (!g->last_scene && !(g->last_scene = malloc(sizeof *g->last_scene))) return;
    size_t need = (size_t)(r[2] - r[0]) * (size_t)(r[3] - r[1]) * 4;
    if (need > g->last_cap) {
        uint8_t *p = realloc(g->last_px, need);
        if (!p) return;
        g->last_px = p;
        g->last_cap = need;
    }
    bhl_compose_get(rgba, g->width, g->height, r, g->last_px);
    memcpy(g->last_scene, s, sizeof *s);
    memcpy(g->last_rect, r, sizeof g->last_rect);
    g->last_full = g->full_frame;
    g->last_valid = 1;
}

/* the machine in r, tile by tile on a fixed grid (a pixel is always drawn through the same
 * tile): the ground's depth when a mesh dips below it, the instances that reach the tile;
 * resolved, read back and composited over the frame */
static void draw_machine(bhl_gl *g, const bhl_scene *s, const int r[4], uint8_t *rgba)
{
    int boxes[BHL_SCENE_MAX_INST][4];
    for (int i = 0; i < s->n_inst; i++) bhl_scene_instance_rect(s, i, 0, boxes[i]);
    int dips = bhl_scene_below_ground(s, DIP_TOLERANCE);
    for (int ty = r[1] / g->tile * g->tile; ty < r[3]; ty += g->tile)
        for (int tx = r[0] / g->tile * g->tile; tx < r[2]; tx += g->tile) {
            int t[4] = {tx, ty, tx + g->tile, ty + g->tile}, tr[4];
            bhl_rect_and(t, r, tr);
            if (bhl_rect_empty(tr)) continue;
            unsigned char mask[BHL_SCENE_MAX_INST];
            for (int i = 0; i < s->n_inst; i++) {
                int o[4];
                bhl_rect_and(boxes[i], tr, o);
                mask[i] = !bhl_rect_empty(o);
            }
            bind_tile(g, t, tr);
            if (dips) draw_ground_depth(g, s);
            if (g->cull)
                glEnable(GL_CULL_FACE);
            else
                glDisable(GL_CULL_FACE);
            draw_meshes(g, s, mask);
            glDisable(GL_CULL_FACE);
            glFrontFace(GL_CCW);
            GLuint fb = resolve_tile(g, t, tr);
            read_tile(g, fb, t, tr);
            bhl_compose_over(rgba, g->width, g->height, tr, g->tile_px);
        }
}

int bhl_gl_draw(bhl_gl *g, const bhl_scene *s, uint8_t *rgba, char *err, size_t errlen)
{
    if (s->width != g->width || s->height != g->height) {
        snprintf(err, errlen, "GL: scene is %d x %d, context %d x %d", s->width, s->height,
                 g->width, g->height);
        return BHL_EINVAL;
    }
    if (make_current(g)) {
        snprintf(err, errlen, "OSMesa: cannot make the context current");
        return BHL_EUNAVAIL;
    }
    /* the background, when the camera, ground or sky changed; the frame starts as it */
    bg_key key;
    background_key(s, &key);
    if (!g->bg_valid || memcmp(&key, &g->bg_for, sizeof key) != 0) {
        draw_background(g, s);
        g->bg_for = key;
        g->bg_valid = 1;
        g->last_valid = 0;
    }
    memcpy(rgba, g->bg, (size_t)g->width * g->height * 4);
    /* a machine at rest: the last frame again */
    if (same_as_last(g, s)) {
        bhl_compose_put(rgba, g->width, g->height, g->last_rect, g->last_px);
        return BHL_OK;
    }
    /* the rectangles that hold every instance, and them with their shadows */
    const int full[4] = {0, 0, g->width, g->height};
    int r[4], rs[4];
    bhl_scene_screen_rect(s, 1, rs);
    if (g->full_frame)
        memcpy(r, full, sizeof r);
    else
        bhl_scene_screen_rect(s, 0, r);
    /* the shadow on the ground (mask drawn, read back, applied to the background), then the
     * machine over it */
    if (s->shadow.enabled && !bhl_rect_empty(rs)) {
        draw_shadow_mask(g, s);
        bhl_compose_shade(&g->mask, rs, (unsigned)lround(255.0 * (1.0 - s->shadow.keep)), rgba);
    }
    if (!bhl_rect_empty(r)) draw_machine(g, s, r, rgba);
    glDisable(GL_SCISSOR_TEST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        g->last_valid = 0;
        snprintf(err, errlen, "GL: error 0x%x while drawing", (unsigned)e);
        return BHL_EINVAL;
    }
    /* everything this frame changed lies in the union of the two rectangles */
    int changed[4];
    bhl_rect_union(r, rs, changed);
    keep_last(g, s, changed, rgba);
    return BHL_OK;
}

/* ---------------------------------------------------------------- the module's one export */

#ifdef BHL_GL_MODULE
__attribute__((visibility("default"))) const bhl_gl_api *bhl_gl_module_api(void);
const bhl_gl_api *bhl_gl_module_api(void)
{
    static const bhl_gl_api api = {BHL_GL_API_VERSION,  bhl_gl_create, bhl_gl_destroy,
                                   bhl_gl_upload,       bhl_gl_draw,   bhl_gl_set_full_frame,
                                   bhl_gl_renderer_name};
    return &api;
}
#endif
