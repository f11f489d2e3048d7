/* test_render_compose.c: the GL-free half of the GL back end against arithmetic done here by
 * other means: x/255 rounding over its whole domain, premultiplied "over" against the real-
 * valued formula, rectangles (placement in a frame whose rows run top first while the
 * rectangles' y runs up), the shadow mask's bilinear weights at their exact values, its blur
 * (a constant stays, an impulse spreads as the binomial kernel and keeps its mass), the
 * shadow against 1 - strength * mask; and the scene's GL-free tests (4x4 inverse, a still
 * scene, a mesh below the ground). */
#include "check.h"

#include "render/compose.h"
#include "render/scene.h"

#include "bhl/bhl.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* a small deterministic generator (xorshift) */
static uint32_t rng = 2463534242u;
static uint32_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

static void test_div255(void)
{
    int bad = 0;
    for (unsigned x = 0; x <= 255u * 255u; x++) {
        /* the nearest integer to x / 255 (no ties: 255 is odd) */
        unsigned want = (unsigned)floor((double)x / 255.0 + 0.5);
        if (bhl_div255(x) != want) bad++;
    }
    CHECK(bad == 0);
}

static void test_rects(void)
{
    int a[4] = {0, 0, 10, 8}, b[4] = {5, 2, 20, 4}, o[4];
    bhl_rect_and(a, b, o);
    CHECK(o[0] == 5 && o[1] == 2 && o[2] == 10 && o[3] == 4);
    CHECK(!bhl_rect_empty(o));
    int far[4] = {30, 30, 40, 40};
    bhl_rect_and(a, far, o);
    CHECK(bhl_rect_empty(o));
    bhl_rect_union(a, b, o);
    CHECK(o[0] == 0 && o[1] == 0 && o[2] == 20 && o[3] == 8);
    int none[4] = {3, 3, 3, 9};
    CHECK(bhl_rect_empty(none));
    bhl_rect_union(none, b, o);
    CHECK(memcmp(o, b, sizeof o) == 0);
    bhl_rect_union(a, none, o);
    CHECK(memcmp(o, a, sizeof o) == 0);
}

/* put and get: a rectangle's top row is the frame's row height - y1 */
static void test_put_get(void)
{
    enum { W = 8, H = 4 };
    uint8_t frame[W * H * 4], px[3 * 2 * 4], back[sizeof px];
    memset(frame, 0, sizeof frame);
    for (size_t i = 0; i < sizeof px; i++) px[i] = (uint8_t)(i + 1);
    const int r[4] = {2, 1, 5, 3}; /* x 2..4, rows from the bottom 1..2: top rows 1..2 */
    bhl_compose_put(frame, W, H, r, px);
    int outside = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const uint8_t *p = frame + (y * W + x) * 4;
            int in = x >= 2 && x < 5 && y >= 1 && y < 3;
            if (!in) {
                outside += p[0] | p[1] | p[2] | p[3];
                continue;
            }
            /* the block's row y - 1, column x - 2 */
            const uint8_t *q = px + ((y - 1) * 3 + (x - 2)) * 4;
            CHECK(memcmp(p, q, 4) == 0);
        }
    CHECK(outside == 0);
    bhl_compose_get(frame, W, H, r, back);
    CHECK(memcmp(back, px, sizeof px) == 0);
}

/* over: out = src + dst (1 - a/255), within the half step of 8-bit rounding; opaque pixels are
 * the source exactly, empty ones leave the frame; nothing outside the rectangle moves */
static void test_over(void)
{
    enum { W = 64, H = 48 };
    static uint8_t frame[W * H * 4], before[W * H * 4], px[40 * 30 * 4];
    for (size_t i = 0; i < sizeof frame; i++) frame[i] = (uint8_t)next();
    memcpy(before, frame, sizeof frame);
    const int r[4] = {10, 5, 50, 35};
    for (int i = 0; i < 40 * 30; i++) {
        uint8_t *s = px + i * 4;
        unsigned a = i % 7 == 0 ? 255u : i % 5 == 0 ? 0u : next() % 256;
        s[3] = (uint8_t)a;
        /* premultiplied: no channel above alpha */
        for (int c = 0; c < 3; c++) s[c] = (uint8_t)(a ? next() % (a + 1) : 0);
    }
    bhl_compose_over(frame, W, H, r, px);
    double worst = 0;
    int exact_opaque = 1, untouched = 1;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const uint8_t *d = frame + (y * W + x) * 4, *d0 = before + (y * W + x) * 4;
            int row = H - r[3], in = x >= r[0] && x < r[2] && y >= row && y < H - r[1];
            if (!in) {
                if (memcmp(d, d0, 4) != 0) untouched = 0;
                continue;
            }
            const uint8_t *s = px + ((y - row) * 40 + (x - r[0])) * 4;
            for (int c = 0; c < 3; c++) {
                double want = s[c] + d0[c] * (1.0 - s[3] / 255.0);
                if (want > 255) want = 255;
                double e = fabs(d[c] - want);
                if (e > worst) worst = e;
                if (s[3] == 255 && d[c] != s[c]) exact_opaque = 0;
                if (s[3] == 0 && d[c] != d0[c]) exact_opaque = 0;
            }
            if (d[3] != d0[3]) untouched = 0; /* alpha of the frame is never written */
        }
    CHECK(worst <= 0.5 + 1e-9);
    CHECK(exact_opaque);
    CHECK(untouched);
}

/* the bilinear weights at divisor 2: pixel x's centre is at texel coordinate x/2 - 1/4 */
static void test_mask_weights(void)
{
    bhl_shadow_mask m;
    CHECK(bhl_mask_init(&m, 10, 5, 2) == BHL_OK);
    CHECK(m.w == 5 && m.h == 3);
    /* x 0: clamped to texel 0; x 1: 1/4 of the way to texel 1; x 2: 3/4; x 3: texel 1 + 1/4;
     * x 8: 3/4 of the way from texel 3 to 4; the last pixel (9): past the last texel's
     * centre, clamped */
    CHECK(m.x0[0] == 0 && m.wx[0] == 0);
    CHECK(m.x0[1] == 0 && m.wx[1] == 64);
    CHECK(m.x0[2] == 0 && m.wx[2] == 192);
    CHECK(m.x0[3] == 1 && m.wx[3] == 64);
    CHECK(m.x0[7] == 3 && m.wx[7] == 64);
    CHECK(m.x0[8] == 3 && m.wx[8] == 192);
    CHECK(m.x0[9] == 4 && m.wx[9] == 0);
    bhl_mask_free(&m);
    CHECK(m.texels == NULL);
    bhl_mask_free(&m); /* twice: a no-op */
}

static void test_mask_blur(void)
{
    bhl_shadow_mask m;
    CHECK(bhl_mask_init(&m, 40, 30, 2) == BHL_OK);
    /* a constant stays itself, edges included */
    memset(m.texels, 200, (size_t)m.w * m.h);
    bhl_mask_blur(&m);
    int off = 0;
    for (int i = 0; i < m.w * m.h; i++) off += m.texels[i] != 200;
    CHECK(off == 0);
    /* an impulse in the middle: the separable kernel (1 4 6 4 1)^2 / 256, rounded */
    memset(m.texels, 0, (size_t)m.w * m.h);
    int cx = 10, cy = 7;
    m.texels[cy * m.w + cx] = 255;
    bhl_mask_blur(&m);
    const int k[5] = {1, 4, 6, 4, 1};
    int mismatch = 0;
    long sum = 0;
    for (int y = 0; y < m.h; y++)
        for (int x = 0; x < m.w; x++) {
            int dx = x - cx, dy = y - cy;
            double want = 0;
            if (abs(dx) <= 2 && abs(dy) <= 2) want = 255.0 * k[dx + 2] * k[dy + 2] / 256.0;
            if (fabs(m.texels[y * m.w + x] - want) > 0.5 + 1e-9) mismatch++;
            sum += m.texels[y * m.w + x];
        }
    CHECK(mismatch == 0);
    CHECK(labs(sum - 255) <= 13); /* 25 taps, each within half a step */
    /* flip: the rows reversed, twice is the identity */
    for (int i = 0; i < m.w * m.h; i++) m.texels[i] = (uint8_t)(i / m.w);
    bhl_mask_flip(&m);
    CHECK(m.texels[0] == m.h - 1 && m.texels[(m.h - 1) * m.w] == 0);
    bhl_mask_flip(&m);
    int same = 1;
    for (int i = 0; i < m.w * m.h; i++) same &= m.texels[i] == (uint8_t)(i / m.w);
    CHECK(same);
    bhl_mask_free(&m);
}

/* the shadow: a full mask darkens by (1 - strength/255), an empty one leaves the frame; only the
 * rectangle is touched; a mask that is full on its left half only grades across the edge */
static void test_shade(void)
{
    enum { W = 20, H = 10 };
    uint8_t frame[W * H * 4];
    bhl_shadow_mask m;
    CHECK(bhl_mask_init(&m, W, H, 2) == BHL_OK);
    memset(m.texels, 255, (size_t)m.w * m.h);
    memset(frame, 180, sizeof frame);
    const int r[4] = {2, 2, 18, 8};
    unsigned strength = 100;
    bhl_compose_shade(&m, r, strength, frame);
    int bad = 0;
    double want = 180.0 * (1.0 - strength / 255.0);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const uint8_t *p = frame + (y * W + x) * 4;
            int in = x >= 2 && x < 18 && y >= H - 8 && y < H - 2;
            for (int c = 0; c < 3; c++)
                if (in ? fabs(p[c] - want) > 1.0 : p[c] != 180) bad++;
            if (p[3] != 180) bad++;
        }
    CHECK(bad == 0);
    /* the left half of the mask full: full shadow left, none right, monotonic between */
    memset(frame, 200, sizeof frame);
    for (int y = 0; y < m.h; y++)
        for (int x = 0; x < m.w; x++) m.texels[y * m.w + x] = x < m.w / 2 ? 255 : 0;
    const int all[4] = {0, 0, W, H};
    bhl_compose_shade(&m, all, 255, frame);
    const uint8_t *row = frame + 5 * W * 4;
    CHECK(row[0] == 0);
    CHECK(row[(W - 1) * 4] == 200);
    int monotonic = 1;
    for (int x = 1; x < W; x++) monotonic &= row[x * 4] >= row[(x - 1) * 4];
    CHECK(monotonic);
    bhl_mask_free(&m);
}

/* ---------------------------------------------------------------- the scene's GL-free tests */

static void test_invert(void)
{
    double m[16], inv[16], p[16];
    for (int trial = 0; trial < 50; trial++) {
        for (int i = 0; i < 16; i++) m[i] = (double)(next() % 2001) / 1000.0 - 1.0;
        for (int i = 0; i < 4; i++) m[i * 5] += 4; /* well conditioned */
        CHECK(bhl_mat4_invert(m, inv) == 1);
        bhl_mat4_mul(m, inv, p);
        double e = 0;
        for (int i = 0; i < 16; i++) e = fmax(e, fabs(p[i] - (i % 5 == 0 ? 1.0 : 0.0)));
        CHECK(e < 1e-12);
    }
    double sing[16] = {1, 2, 3, 4, 2, 4, 6, 8, 0, 0, 1, 0, 0, 0, 0, 1};
    for (int i = 0; i < 16; i++) inv[i] = 7;
    CHECK(bhl_mat4_invert(sing, inv) == 0);
    CHECK(inv[0] == 7);
}

static void test_scene_tests(void)
{
    static bhl_scene a, b;
    memset(&a, 0, sizeof a);
    a.n_inst = 2;
    for (int i = 0; i < 2; i++) {
        a.inst[i].mesh = i;
        bhl_mat4_identity(a.inst[i].model);
        a.inst[i].model[13] = 1.0; /* 1 m up */
        a.has_bounds[i] = 1;
        for (int k = 0; k < 3; k++) a.bounds_min[i][k] = -0.5, a.bounds_max[i][k] = 0.5;
    }
    a.ground.y = 0;
    /* the meshes reach from 0.5 m to 1.5 m */
    CHECK(!bhl_scene_below_ground(&a, 1e-3));
    a.inst[1].model[13] = 0.4999; /* 0.1 mm below: within the tolerance */
    CHECK(!bhl_scene_below_ground(&a, 1e-3));
    a.inst[1].model[13] = 0.49;
    CHECK(bhl_scene_below_ground(&a, 1e-3));
    a.inst[1].model[13] = 1.0;
    a.has_bounds[0] = 0; /* no bounds: it may reach anywhere */
    CHECK(bhl_scene_below_ground(&a, 1e-3));
    a.has_bounds[0] = 1;
    /* still: the same scene; one entry moved within and beyond the tolerance; a material */
    b = a;
    CHECK(bhl_scene_still(&a, &b, 1e-9));
    b.inst[0].model[12] += 5e-10;
    CHECK(bhl_scene_still(&a, &b, 1e-9));
    b.inst[0].model[12] += 1e-9;
    CHECK(!bhl_scene_still(&a, &b, 1e-9));
    b = a;
    b.inst[1].material = 1;
    CHECK(!bhl_scene_still(&a, &b, 1e-9));
    b = a;
    b.viewproj[3] = 1e-300;
    CHECK(!bhl_scene_still(&a, &b, 1e-9));
    b = a;
    b.n_inst = 1;
    CHECK(!bhl_scene_still(&a, &b, 1e-9));
}

int main(void)
{
    test_div255();
    test_rects();
    test_put_get();
    test_over();
    test_mask_weights();
    test_mask_blur();
    test_shade();
    test_invert();
    test_scene_tests();
    return CHECK_DONE();
}
