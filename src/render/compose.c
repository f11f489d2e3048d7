/* compose.c: the GL-free tile compositor of the GL back end (compose.h) */
#include "render/compose.h"

#include "bhl/bhl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- rectangles */

int bhl_rect_empty(const int r[4])
{
    return r[2] <= r[0] || r[3] <= r[1];
}

void bhl_rect_and(const int a[4], const int b[4], int out[4])
{
    out[0] = a[0] > b[0] ? a[0] : b[0];
    out[1] = a[1] > b[1] ? a[1] : b[1];
    out[2] = a[2] < b[2] ? a[2] : b[2];
    out[3] = a[3] < b[3] ? a[3] : b[3];
}

void bhl_rect_union(const int a[4], const int b[4], int out[4])
{
    if (bhl_rect_empty(b)) {
        memcpy(out, a, 4 * sizeof *out);
    } else if (bhl_rect_empty(a)) {
        memcpy(out, b, 4 * sizeof *out);
    } else {
        int u[4];
        for (int k = 0; k < 4; k++)
            u[k] = k < 2 ? (a[k] < b[k] ? a[k] : b[k]) : (a[k] > b[k] ? a[k] : b[k]);
        memcpy(out, u, sizeof u);
    }
}

/* the first byte of r's top row in the frame */
static size_t top_left(int width, int height, const int r[4])
{
    return ((size_t)(height - r[3]) * width + r[0]) * 4;
}

void bhl_compose_put(uint8_t *rgba, int width, int height, const int r[4], const uint8_t *px)
{
    size_t row = (size_t)(r[2] - r[0]) * 4, h = (size_t)(r[3] - r[1]);
    uint8_t *d = rgba + top_left(width, height, r);
    for (size_t y = 0; y < h; y++) memcpy(d + y * width * 4, px + y * row, row);
}

void bhl_compose_get(const uint8_t *rgba, int width, int height, const int r[4], uint8_t *px)
{
    size_t row = (size_t)(r[2] - r[0]) * 4, h = (size_t)(r[3] - r[1]);
    const uint8_t *s = rgba + top_left(width, height, r);
    for (size_t y = 0; y < h; y++) memcpy(px + y * row, s + y * width * 4, row);
}

void bhl_compose_over(uint8_t *rgba, int width, int height, const int r[4], const uint8_t *px)
{
    int w = r[2] - r[0], h = r[3] - r[1];
    for (int y = 0; y < h; y++) {
        const uint8_t *s = px + (size_t)y * w * 4;
        uint8_t *d = rgba + top_left(width, height, r) + (size_t)y * width * 4;
        for (int x = 0; x < w; x++, s += 4, d += 4) {
            unsigned a = s[3];
            if (a == 255u) {
                d[0] = s[0], d[1] = s[1], d[2] = s[2];
            } else if (a) {
                unsigned keep = 255u - a;
                for (int c = 0; c < 3; c++) {
                    unsigned val = s[c] + bhl_div255(d[c] * keep);
                    d[c] = (uint8_t)(val > 255u ? 255u : val);
                }
            }
        }
    }
}

/* ---------------------------------------------------------------- the shadow mask */

int bhl_mask_init(bhl_shadow_mask *m, int frame_w, int frame_h, int divisor)
{
    memset(m, 0, sizeof *m);
    m->frame_w = frame_w;
    m->frame_h = frame_h;
    m->divisor = divisor;
    m->w = (frame_w + divisor - 1) / divisor;
    m->h = (frame_h + divisor - 1) / divisor;
    size_t n = (size_t)m->w * m->h;
    m->texels = calloc(n, 1);
    m->scratch = malloc(n * sizeof *m->scratch);
    m->x0 = malloc((size_t)frame_w * sizeof *m->x0);
    m->wx = malloc((size_t)frame_w * sizeof *m->wx);
    if (!m->texels || !m->scratch || !m->x0 || !m->wx) {
        bhl_mask_free(m);
        return BHL_ENOMEM;
    }
    /* bilinear weights from the texel centres to the pixel centres, along x */
    for (int x = 0; x < frame_w; x++) {
        double u = (x + 0.5) / divisor - 0.5;
        int x0 = (int)floor(u);
        double f = u - x0;
        if (x0 < 0) x0 = 0, f = 0;
        if (x0 >= m->w - 1) x0 = m->w - 1, f = 0;
        m->x0[x] = x0;
        m->wx[x] = (uint16_t)lround(f * 256);
    }
    return BHL_OK;
}

void bhl_mask_free(bhl_shadow_mask *m)
{
    free(m->texels);
    free(m->scratch);
    free(m->x0);
    free(m->wx);
    memset(m, 0, sizeof *m);
}

void bhl_mask_blur(bhl_shadow_mask *m)
{
    int w = m->w, h = m->h;
    uint16_t *tmp = m->scratch;
    /* along x into tmp (x16), then along y back into the mask (/256) */
    for (int y = 0; y < h; y++) {
        const uint8_t *s = m->texels + (size_t)y * w;
        uint16_t *t = tmp + (size_t)y * w;
        for (int x = 0; x < w; x++) {
            int a = x > 1 ? x - 2 : 0, b = x > 0 ? x - 1 : 0;
            int c = x + 1 < w ? x + 1 : w - 1, d = x + 2 < w ? x + 2 : w - 1;
            t[x] = (uint16_t)(s[a] + 4 * s[b] + 6 * s[x] + 4 * s[c] + s[d]);
        }
    }
    for (int x = 0; x < w; x++)
        for (int y = 0; y < h; y++) {
            int a = y > 1 ? y - 2 : 0, b = y > 0 ? y - 1 : 0;
            int c = y + 1 < h ? y + 1 : h - 1, d = y + 2 < h ? y + 2 : h - 1;
            unsigned v = tmp[(size_t)a * w + x] + 4u * tmp[(size_t)b * w + x] +
                         6u * tmp[(size_t)y * w + x] + 4u * tmp[(size_t)c * w + x] +
                         tmp[(size_t)d * w + x];
            m->texels[(size_t)y * w + x] = (uint8_t)((v + 128u) >> 8);
        }
}

void bhl_mask_flip(bhl_shadow_mask *m)
{
    for (int y = 0; y < m->h / 2; y++) {
        uint8_t *a = m->texels + (size_t)y * m->w, *b = m->texels + (size_t)(m->h - 1 - y) * m->w;
        for (int x = 0; x < m->w; x++) {
            uint8_t t = a[x];
            a[x] = b[x];
            b[x] = t;
        }
    }
}

/* the mask rows around frame row fy (top first) and the weight of the lower one (/256) */
static void mask_rows(const bhl_shadow_mask *m, int fy, const uint8_t **m0, const uint8_t **m1,
                      unsigned *wy)
{
    double v = (fy + 0.5) / m->divisor - 0.5;
    int y0 = (int)floor(v);
    *wy = (unsigned)lround((v - y0) * 256);
    if (y0 < 0) y0 = 0, *wy = 0;
    if (y0 >= m->h - 1) y0 = m->h - 1, *wy = 0;
    *m0 = m->texels + (size_t)y0 * m->w;
    *m1 = m->texels + (size_t)(y0 + (*wy ? 1 : 0)) * m->w;
}

/* the mask, bilinearly, at frame column x between rows m0 and m1: 0..255 */
static inline unsigned mask_at(const bhl_shadow_mask *m, const uint8_t *m0, const uint8_t *m1,
                               unsigned wy, int x)
{
    int x0 = m->x0[x];
    unsigned wx = m->wx[x], x1 = x0 + (wx ? 1 : 0);
    if (!(m0[x0] | m0[x1] | m1[x0] | m1[x1])) return 0;
    unsigned top = m0[x0] * (256 - wx) + m0[x1] * wx;
    unsigned bot = m1[x0] * (256 - wx) + m1[x1] * wx;
    return (top * (256 - wy) + bot * wy + 32768u) >> 16;
}

void bhl_compose_shade(const bhl_shadow_mask *m, const int r[4], unsigned strength, uint8_t *rgba)
{
    for (int fy = m->frame_h - r[3]; fy < m->frame_h - r[1]; fy++) {
        const uint8_t *m0, *m1;
        unsigned wy;
        mask_rows(m, fy, &m0, &m1, &wy);
        uint8_t *d = rgba + ((size_t)fy * m->frame_w + r[0]) * 4;
        for (int x = r[0]; x < r[2]; x++, d += 4) {
            unsigned a = mask_at(m, m0, m1, wy, x);
            if (!a) continue;
            unsigned keep = 255u - bhl_div255(strength * a);
            for (int c = 0; c < 3; c++) d[c] = (uint8_t)bhl_div255(d[c] * keep);
        }
    }
}
