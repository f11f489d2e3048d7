/* test_render_gl.c: the OSMesa back end and the renderer on llvmpipe, no display: a context
 * can be made; frames have the requested size and are not uniform; moving one body changes
 * pixels only where that body and its shadow were or are; drawing only the machine's
 * rectangle gives the same bytes as drawing the whole frame (every anti-aliasing method); the
 * renderer's errors (meshes, options, output directory, font, GALLIUM_DRIVER) are clear. */
#include "bhl/bhl.h"
#include "bhl/render.h"
#include "check.h"
#include "render/gl.h"
#include "render/scene.h"
#include "render_synth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#define OUT RENDER_OUT "/gl"

static const char *AA_NAME[] = {"none", "msaa", "ssaa"};

/* the renderer through the create call's status (BHL_OK with *r set, else *r = NULL) */
static int renderer_create(const bhl_model *m, const bhl_render_opts *o, bhl_renderer **r,
                           char *err, size_t errlen)
{
    int status;
    *r = bhl_renderer_create(m, o, &status, err, errlen);
    return status;
}

/* frames are RGBA, top row first: the bounding box of the pixels that differ */
static long diff_box(const uint8_t *a, const uint8_t *b, int w, int h, int box[4])
{
    long n = 0;
    box[0] = w, box[1] = h, box[2] = -1, box[3] = -1;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const uint8_t *p = a + 4 * ((size_t)y * w + x), *q = b + 4 * ((size_t)y * w + x);
            if (p[0] == q[0] && p[1] == q[1] && p[2] == q[2]) continue;
            n++;
            if (x < box[0]) box[0] = x;
            if (y < box[1]) box[1] = y;
            if (x > box[2]) box[2] = x;
            if (y > box[3]) box[3] = y;
        }
    return n;
}

static int distinct_colors(const uint8_t *px, int w, int h)
{
    /* distinct values of a coarse 4-bit-per-channel histogram */
    static unsigned char seen[4096];
    memset(seen, 0, sizeof seen);
    int n = 0;
    for (long i = 0; i < (long)w * h; i++) {
        const uint8_t *p = px + 4 * i;
        int k = (p[0] >> 4) << 8 | (p[1] >> 4) << 4 | (p[2] >> 4);
        if (!seen[k]) seen[k] = 1, n++;
    }
    return n;
}

/* a scene and a GL context of the synthetic machine */
typedef struct rig {
    synth_machine sm;
    bhl_scene scene;
    bhl_gl *gl;
    uint8_t *px;
    int w, h;
} rig;

static int rig_open(rig *r, int w, int h, int aa, int samples)
{
    memset(r, 0, sizeof *r);
    char err[BHL_ERRLEN];
    if (synth_create(&r->sm, 24)) return -1;
    bhl_view v = bhl_default_view();
    if (bhl_scene_init(&r->scene, r->sm.model, NULL, &v, w, h, err, sizeof err)) return -1;
    bhl_gl_opts go = {w, h, aa, samples, 1, 0};
    int rc = bhl_gl_create(&go, &r->gl, err, sizeof err);
    if (rc != BHL_OK) {
        fprintf(stderr, "%s\n", err);
        return -1;
    }
    for (int b = 0; b < SYN_N_BODIES; b++) {
        bhl_gl_upload(r->gl, bhl_scene_body_slot(b), r->sm.body_mesh[b], err, sizeof err);
        bhl_scene_set_bounds(&r->scene, bhl_scene_body_slot(b), r->sm.body_mesh[b]->bbox_min,
                             r->sm.body_mesh[b]->bbox_max);
    }
    for (int k = 0; k < r->sm.model->mech.n_context; k++) {
        bhl_gl_upload(r->gl, bhl_scene_context_slot(k), r->sm.context_mesh[k], err, sizeof err);
        bhl_scene_set_bounds(&r->scene, bhl_scene_context_slot(k), r->sm.context_mesh[k]->bbox_min,
                             r->sm.context_mesh[k]->bbox_max);
    }
    r->w = w;
    r->h = h;
    r->px = malloc((size_t)w * h * 4);
    return r->px ? 0 : -1;
}

static void rig_close(rig *r)
{
    bhl_gl_destroy(r->gl);
    free(r->px);
    synth_destroy(&r->sm);
}

static int rig_draw(rig *r, const bhl_pose *p, uint8_t *into)
{
    char err[BHL_ERRLEN];
    if (bhl_scene_update(&r->scene, r->sm.model, p)) return -1;
    int rc = bhl_gl_draw(r->gl, &r->scene, into ? into : r->px, err, sizeof err);
    if (rc != BHL_OK) fprintf(stderr, "%s\n", err);
    return rc;
}

/* a context, a frame of the right size that is not uniform; the driver is llvmpipe */
static void test_context(void)
{
    rig r;
    CHECK(rig_open(&r, 320, 200, BHL_AA_MSAA, 4) == 0);
    if (!r.gl) return;
    CHECK(strstr(bhl_gl_renderer_name(r.gl), "llvmpipe") != NULL);
    bhl_pose p[BHL_MAX_BODIES];
    synth_poses(&r.sm, 0.3, p);
    /* a guard page of known bytes after the frame: exactly w * h * 4 bytes are written */
    uint8_t *buf = malloc((size_t)320 * 200 * 4 + 64);
    memset(buf, 0xA5, (size_t)320 * 200 * 4 + 64);
    CHECK(rig_draw(&r, p, buf) == BHL_OK);
    int guard_ok = 1;
    for (int i = 0; i < 64; i++) guard_ok &= buf[320 * 200 * 4 + i] == 0xA5;
    CHECK(guard_ok);
    CHECK(distinct_colors(buf, 320, 200) > 20);
    /* opaque everywhere; the sky at the top row, the ground at the bottom row */
    int opaque = 1;
    for (long i = 0; i < 320L * 200; i++) opaque &= buf[4 * i + 3] == 255;
    CHECK(opaque);
    const uint8_t *top = buf + 4 * 160, *bottom = buf + 4 * ((size_t)199 * 320 + 5);
    CHECK(top[2] > top[0]);                    /* bluish sky */
    CHECK(abs(bottom[0] - bottom[2]) < 40);    /* grey ground */
    CHECK(top[0] + top[1] + top[2] > 3 * 150); /* a light sky */
    free(buf);
    rig_close(&r);
}

/* moving only the bucket changes pixels only inside its old and new footprint (with shadow) */
static void test_move_one_body(void)
{
    rig r;
    CHECK(rig_open(&r, 480, 270, BHL_AA_MSAA, 4) == 0);
    if (!r.gl) return;
    bhl_pose p[BHL_MAX_BODIES];
    synth_poses(&r.sm, 0.25, p);
    uint8_t *a = malloc((size_t)480 * 270 * 4), *b = malloc((size_t)480 * 270 * 4);
    CHECK(rig_draw(&r, p, a) == BHL_OK);
    /* the bucket's footprint before and after: its vertices and their shadows on screen */
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) {
            p[SYN_BUCKET].angle += 0.35;
            p[SYN_BUCKET].y += 0.1;
            bhl_scene_update(&r.scene, r.sm.model, p);
        }
        for (int i = 0; i < r.scene.n_inst; i++) {
            const bhl_instance *in = &r.scene.inst[i];
            if (in->body != SYN_BUCKET) continue;
            const bhl_mesh *me = r.sm.body_mesh[SYN_BUCKET];
            for (int q = 0; q < 3 * me->n_tris; q++) {
                double lp[4] = {me->pos[3 * q], me->pos[3 * q + 1], me->pos[3 * q + 2], 1}, w[4];
                bhl_mat4_apply(in->model, lp, w);
                double pts[2][3] = {{w[0], w[1], w[2]}};
                bhl_scene_shadow_point(&r.scene, w, pts[1]);
                for (int e = 0; e < 2; e++) {
                    double px[2];
                    bhl_scene_project(&r.scene, pts[e], px, NULL);
                    if (px[0] < lo[0]) lo[0] = px[0];
                    if (px[0] > hi[0]) hi[0] = px[0];
                    if (px[1] < lo[1]) lo[1] = px[1];
                    if (px[1] > hi[1]) hi[1] = px[1];
                }
            }
        }
    }
    CHECK(rig_draw(&r, p, b) == BHL_OK);
    int box[4];
    long n = diff_box(a, b, 480, 270, box);
    CHECK(n > 200);
    /* 7 pixels of slack: anti-aliased edges and the shadow's soft edge */
    CHECK(box[0] >= floor(lo[0]) - 7 && box[2] <= ceil(hi[0]) + 7);
    CHECK(box[1] >= floor(lo[1]) - 7 && box[3] <= ceil(hi[1]) + 7);
    /* at rest (every pose moved by less than a nanometre): the frame is the last one again,
     * byte for byte */
    uint8_t *c = malloc((size_t)480 * 270 * 4);
    for (int b2 = 0; b2 < SYN_N_BODIES; b2++) p[b2].x += 1e-12;
    CHECK(rig_draw(&r, p, c) == BHL_OK);
    CHECK(memcmp(b, c, (size_t)480 * 270 * 4) == 0);
    free(c);
    /* and back: the first frame again, byte for byte (nothing left over from the move) */
    synth_poses(&r.sm, 0.25, p);
    CHECK(rig_draw(&r, p, b) == BHL_OK);
    CHECK(memcmp(a, b, (size_t)480 * 270 * 4) == 0);
    free(a);
    free(b);
    rig_close(&r);
}

/* the machine's rectangle only == the whole frame, for every method, across a lift cycle */
static void test_rect_equals_full(void)
{
    const int methods[][2] = {{BHL_AA_NONE, 1}, {BHL_AA_MSAA, 4}, {BHL_AA_SSAA, 2}};
    for (size_t mth = 0; mth < sizeof methods / sizeof methods[0]; mth++) {
        rig part, full;
        CHECK(rig_open(&part, 400, 240, methods[mth][0], methods[mth][1]) == 0);
        CHECK(rig_open(&full, 400, 240, methods[mth][0], methods[mth][1]) == 0);
        if (!part.gl || !full.gl) return;
        bhl_gl_set_full_frame(full.gl, 1);
        long differing = 0;
        for (int f = 0; f <= 6; f++) {
            bhl_pose p[BHL_MAX_BODIES];
            synth_poses(&part.sm, f / 6.0, p);
            CHECK(rig_draw(&part, p, NULL) == BHL_OK);
            CHECK(rig_draw(&full, p, NULL) == BHL_OK);
            int box[4];
            differing += diff_box(part.px, full.px, 400, 240, box);
        }
        if (differing)
            fprintf(stderr, "%s: %ld pixels differ\n", AA_NAME[methods[mth][0]], differing);
        CHECK(differing == 0);
        rig_close(&part);
        rig_close(&full);
    }
}

/* the renderer object: options, meshes, output directory, font, driver */
static void test_renderer_errors(void)
{
    synth_machine sm;
    CHECK(synth_create(&sm, 12) == 0);
    char err[BHL_ERRLEN];
    bhl_renderer *r = NULL;
    bhl_render_opts o = bhl_render_default_opts();
    synth_render_opts(&sm, &o);
    o.width = 8;
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_EINVAL);
    CHECK(r == NULL);
    CHECK_STREQ(err, "frame size 8 x 720: each side must be 16..8192 pixels");
    o = bhl_render_default_opts();
    synth_render_opts(&sm, &o);
    o.aa_samples = 2;
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_EINVAL);
    CHECK_STREQ(err, "MSAA: 2 samples; llvmpipe has 4");

    /* no font: BHL_EUNAVAIL, saying what to install */
    o = bhl_render_default_opts();
    synth_render_opts(&sm, &o);
    o.width = 64, o.height = 48;
    o.font = "/nonexistent/DejaVuSans.ttf";
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_EUNAVAIL);
    CHECK_STREQ(err, "HUD font /nonexistent/DejaVuSans.ttf: No such file or directory (install "
                     "fonts-dejavu-core, give another font, or turn the HUD off)");
    /* a file that is not a font */
    o.font = BHL_SOURCE_DIR "/tests/render/test_render_gl.c";
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_EUNAVAIL);
    CHECK(strstr(err, "not a font FreeType can read") != NULL);
    /* without the HUD the font does not matter */
    o.hud = 0;
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_OK);
    bhl_renderer_destroy(r);
    r = NULL;

    /* GALLIUM_DRIVER naming a driver OSMesa cannot use (Mesa itself would crash) */
    setenv("GALLIUM_DRIVER", "zink", 1);
    o = bhl_render_default_opts();
    synth_render_opts(&sm, &o);
    o.width = 64, o.height = 48;
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_EUNAVAIL);
    CHECK_STREQ(err, "OSMesa: GALLIUM_DRIVER=zink cannot drive off-screen rendering (llvmpipe or "
                     "softpipe only); unset it");
    unsetenv("GALLIUM_DRIVER");

    /* a model without a render block */
    bhl_model bare = *sm.model;
    bare.render.present = 0;
    CHECK(renderer_create(&bare, &o, &r, err, sizeof err) == BHL_EINVAL);
    CHECK_STREQ(err, "synthetic: render: missing (materials, ground and view envelope)");

    /* meshes from files: a missing one, then a corrupt one (the importer's messages) */
    bhl_model *fm = malloc(sizeof *fm);
    *fm = *sm.model;
    snprintf(fm->mesh_dir, sizeof fm->mesh_dir, "%s", OUT);
    snprintf(fm->mech.bodies[0].mesh, sizeof fm->mech.bodies[0].mesh, "missing.stl");
    o = bhl_render_default_opts();
    o.width = 64, o.height = 48;
    CHECK(renderer_create(fm, &o, &r, err, sizeof err) == BHL_EINVAL);
    CHECK(strncmp(err, OUT "/missing.stl: ", strlen(OUT "/missing.stl: ")) == 0);
    fprintf(stderr, "missing mesh: %s\n", err);
    FILE *f = fopen(OUT "/corrupt.stl", "wb");
    CHECK(f != NULL);
    if (f) {
        fputs("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 zero\n", f);
        fclose(f);
    }
    snprintf(fm->mech.bodies[0].mesh, sizeof fm->mech.bodies[0].mesh, "corrupt.stl");
    /* assimp 5.2 leaks two objects when it rejects a file: ask in a child process that leaves
     * with _exit (no leak check there), so the sanitizer builds still check everything else */
    int fds[2];
    CHECK(pipe(fds) == 0);
    pid_t pid = fork();
    if (pid == 0) {
        bhl_renderer *cr = NULL;
        char cerr[BHL_ERRLEN];
        int crc = renderer_create(fm, &o, &cr, cerr, sizeof cerr);
        char msg[BHL_ERRLEN + 16];
        int n = snprintf(msg, sizeof msg, "%d %s", crc, cerr);
        if (write(fds[1], msg, (size_t)n) < 0) _exit(2);
        _exit(0);
    }
    close(fds[1]);
    char msg[BHL_ERRLEN + 16] = "";
    ssize_t got = read(fds[0], msg, sizeof msg - 1);
    close(fds[0]);
    waitpid(pid, NULL, 0);
    msg[got > 0 ? got : 0] = '\0';
    int crc = atoi(msg);
    const char *cmsg = strchr(msg, ' ') ? strchr(msg, ' ') + 1 : "";
    CHECK(crc == BHL_EINVAL);
    CHECK(strncmp(cmsg, OUT "/corrupt.stl: ", strlen(OUT "/corrupt.stl: ")) == 0);
    fprintf(stderr, "corrupt mesh: %s\n", cmsg);
    free(fm);

    /* the output directory: under a regular file; removed while writing */
    o = bhl_render_default_opts();
    synth_render_opts(&sm, &o);
    o.width = 64, o.height = 48;
    CHECK(renderer_create(sm.model, &o, &r, err, sizeof err) == BHL_OK);
    if (r) {
        f = fopen(OUT "/a-file", "wb");
        if (f) fclose(f);
        CHECK(bhl_renderer_output(r, OUT "/a-file/frames") == BHL_EIO);
        CHECK_STREQ(bhl_renderer_error(r),
                    OUT "/a-file/frames: cannot create the output directory: Not a directory");
        bhl_pose p[BHL_MAX_BODIES];
        synth_poses(&sm, 0.5, p);
        CHECK(bhl_renderer_draw(r, p, NULL) == BHL_OK);
        CHECK(bhl_renderer_write(r, 0) == BHL_EINVAL); /* no output yet */
        CHECK(bhl_renderer_output(r, OUT "/gone") == BHL_OK);
        CHECK(bhl_renderer_write(r, 0) == BHL_OK);
        CHECK(bhl_renderer_finish(r) == BHL_OK);
        struct stat st;
        CHECK(stat(OUT "/gone/frame_000000.png", &st) == 0);
        unlink(OUT "/gone/frame_000000.png");
        rmdir(OUT "/gone");
        CHECK(bhl_renderer_draw(r, p, NULL) == BHL_OK);
        CHECK(bhl_renderer_write(r, 1) == BHL_OK); /* queued; fails on the worker */
        CHECK(bhl_renderer_finish(r) == BHL_EIO);
        CHECK_STREQ(bhl_renderer_error(r),
                    OUT "/gone/frame_000001.png: cannot write: No such file or directory");
        /* sticky: the next frame is refused at once */
        CHECK(bhl_renderer_draw(r, p, NULL) == BHL_OK);
        CHECK(bhl_renderer_write(r, 2) == BHL_EIO);
        /* a pose that is not finite */
        p[0].x = INFINITY;
        CHECK(bhl_renderer_draw(r, p, NULL) == BHL_EINVAL);
        CHECK_STREQ(bhl_renderer_error(r), "draw: a body pose is not finite");
        bhl_renderer_destroy(r);
    }
    bhl_renderer_destroy(NULL);
    synth_destroy(&sm);
}

int main(void)
{
    mkdir(OUT, 0777);
    test_context();
    test_move_one_body();
    test_rect_equals_full();
    test_renderer_errors();
    return CHECK_DONE();
}
