/* compose.h: the GL-free half of the GL back end: rectangles of the frame, the shadow mask
 * (blurred, sampled bilinearly), the shadow laid on the background and the machine's
 * premultiplied tiles composited over it, all in 8-bit fixed point:
 *   out = machine + background * (1 - strength * mask) * (1 - alpha)
 *
 * Frames are RGBA, 4 bytes a pixel, rows top first.  Rectangles are OpenGL's: {x0, y0, x1, y1}
 * in pixels with y up from the frame's bottom, half-open ([x0, x1) x [y0, y1)).  A block of
 * pixels "of r" is r's pixels tightly packed, top row first (what glReadPixels gives with
 * GL_MESA_pack_invert). */
#ifndef BHL_RENDER_COMPOSE_H
#define BHL_RENDER_COMPOSE_H

#include <stddef.h>
#include <stdint.h>

/* x / 255 rounded to the nearest, exact for 0 <= x <= 255 * 255 */
static inline unsigned bhl_div255(unsigned x)
{
    x += 128u;
    return (x + (x >> 8)) >> 8;
}

/* ---------------------------------------------------------------- rectangles */

int bhl_rect_empty(const int r[4]);
/* the intersection (empty when they do not meet) */
void bhl_rect_and(const int a[4], const int b[4], int out[4]);
/* the smallest rectangle holding both (an empty one adds nothing) */
void bhl_rect_union(const int a[4], const int b[4], int out[4]);

/* the pixels of r copied from px into the frame, or from the frame into px */
void bhl_compose_put(uint8_t *rgba, int width, int height, const int r[4], const uint8_t *px);
void bhl_compose_get(const uint8_t *rgba, int width, int height, const int r[4], uint8_t *px);

/* px (premultiplied RGBA of r) over the frame: out = src + dst (1 - alpha); opaque and empty
 * pixels take the short ways */
void bhl_compose_over(uint8_t *rgba, int width, int height, const int r[4], const uint8_t *px);

/* ---------------------------------------------------------------- the shadow mask */

/* the shadowed ground at 1/divisor of the frame's resolution per axis (rounded up), rows top
 * first, 255 where the shadow falls; and, per frame column, the bilinear weights from the
 * texel centres to the pixel centres */
typedef struct bhl_shadow_mask {
    int w, h;             /* texels */
    int frame_w, frame_h; /* pixels */
    int divisor;
    uint8_t *texels;   /* w * h */
    int *x0;           /* per frame column: the texel left of its centre */
    uint16_t *wx;      /* per frame column: the weight of the one right of it, /256 */
    uint16_t *scratch; /* w * h, for the blur */
} bhl_shadow_mask;

/* BHL_OK or BHL_ENOMEM (nothing then left allocated) */
int bhl_mask_init(bhl_shadow_mask *m, int frame_w, int frame_h, int divisor);
void bhl_mask_free(bhl_shadow_mask *m);

/* a 5-tap binomial filter (1 4 6 4 1)/16 along each axis, the edges clamped (a soft penumbra
 * that hides the stair steps of the low-resolution mask) */
void bhl_mask_blur(bhl_shadow_mask *m);
/* the rows in the reverse order (a mask read bottom row first) */
void bhl_mask_flip(bhl_shadow_mask *m);

/* the shadow on the frame in r: every pixel times (1 - strength mask), mask sampled
 * bilinearly at the pixel (strength 0..255) */
void bhl_compose_shade(const bhl_shadow_mask *m, const int r[4], unsigned strength, uint8_t *rgba);

#endif
