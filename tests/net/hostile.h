/* hostile.h: deterministic random and mutated datagrams for the net tests, and a reference
 * classifier written from docs/protocol.md (independent of src/net/protocol.c) */
#ifndef BHL_TESTS_NET_HOSTILE_H
#define BHL_TESTS_NET_HOSTILE_H

#include "bhl/net.h"
#include "common/util.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* a small deterministic generator (xorshift64*) */
static uint64_t rng = 0x9E3779B97F4A7C15ull;
static inline uint64_t next_u64(void)
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}
static inline double uniform(double lo, double hi)
{
    return lo + (hi - lo) * (double)(next_u64() >> 11) / 9007199254740992.0;
}

/* re-seal a datagram after an edit */
static inline void reseal(uint8_t *b, size_t n)
{
    uint32_t c = bhl_crc32(0, b, n - 4);
    for (int i = 0; i < 4; i++) b[n - 4 + i] = (uint8_t)(c >> (8 * i));
}

/* the reference classifier, straight from docs/protocol.md */
static inline int classify_input(const uint8_t *b, size_t n)
{
    if (n < 8) return BHL_DROP_SIZE;
    if (memcmp(b, "BHLI", 4) != 0) return BHL_DROP_MAGIC;
    if ((b[4] | b[5] << 8) != 1) return BHL_DROP_VERSION;
    if (n != 56 || (b[6] | b[7] << 8) != 56) return BHL_DROP_SIZE;
    uint32_t crc =
        (uint32_t)b[52] | (uint32_t)b[53] << 8 | (uint32_t)b[54] << 16 | (uint32_t)b[55] << 24;
    if (crc != bhl_crc32(0, b, 52)) return BHL_DROP_CRC;
    double v[3];
    for (int k = 0; k < 3; k++) {
        uint64_t u = 0;
        for (int i = 7; i >= 0; i--) u = u << 8 | b[24 + 8 * k + i];
        memcpy(&v[k], &u, 8);
        if (!isfinite(v[k])) return BHL_DROP_NONFINITE;
    }
    if (v[0] < -1 || v[0] > 1 || v[1] < -1 || v[1] > 1 || v[2] < 0 || v[2] > 1)
        return BHL_DROP_RANGE;
    uint32_t buttons =
        (uint32_t)b[48] | (uint32_t)b[49] << 8 | (uint32_t)b[50] << 16 | (uint32_t)b[51] << 24;
    uint32_t client =
        (uint32_t)b[8] | (uint32_t)b[9] << 8 | (uint32_t)b[10] << 16 | (uint32_t)b[11] << 24;
    if (buttons & ~7u || client == 0) return BHL_DROP_RANGE;
    return BHL_DROP_NONE;
}

/* one random or mutated input datagram into b; its length */
static inline size_t make_hostile_input(uint8_t *b, size_t cap, uint32_t client, uint32_t seq)
{
    static const double special[] = {
        NAN, INFINITY, -INFINITY, 1.0000000000000002, -1.0000001, -0.0, 1e308, -1e-320, 2.0, 0.5};
    bhl_input_msg m = {client,
                       seq,
                       next_u64(),
                       uniform(-1, 1),
                       uniform(-1, 1),
                       uniform(0, 1),
                       (uint32_t)next_u64() & BHL_BTN_MASK};
    size_t n = bhl_net_encode_input(&m, b);
    switch (next_u64() % 8) {
    case 0: /* random bytes of a random length */
        n = next_u64() % (cap < 200 ? cap : 200);
        for (size_t i = 0; i < n; i++) b[i] = (uint8_t)next_u64();
        if (n >= 4 && next_u64() % 2) memcpy(b, "BHLI", 4);
        break;
    case 1: /* bit flips, CRC left stale */
        for (int k = 1 + (int)(next_u64() % 3); k > 0; k--)
            b[next_u64() % n] ^= (uint8_t)(1u << (next_u64() % 8));
        break;
    case 2: /* byte changes anywhere, re-sealed */
        for (int k = 1 + (int)(next_u64() % 3); k > 0; k--)
            b[next_u64() % 52] = (uint8_t)next_u64();
        reseal(b, n);
        break;
    case 3: { /* a special value in a float field, re-sealed */
        double v = special[next_u64() % (sizeof special / sizeof special[0])];
        uint64_t u;
        memcpy(&u, &v, 8);
        size_t at = 24 + 8 * (next_u64() % 3);
        for (int i = 0; i < 8; i++) b[at + i] = (uint8_t)(u >> (8 * i));
        reseal(b, n);
        break;
    }
    case 4: /* truncated or extended */
        if (next_u64() % 2)
            n = next_u64() % n;
        else {
            size_t extra = 1 + next_u64() % 64;
            if (n + extra > cap) extra = cap - n;
            for (size_t i = 0; i < extra; i++) b[n + i] = (uint8_t)next_u64();
            n += extra;
        }
        break;
    case 5: /* reserved buttons or client 0, re-sealed */
        if (next_u64() % 2)
            b[48 + next_u64() % 4] |= (uint8_t)(8u << (next_u64() % 5));
        else
            memset(b + 8, 0, 4);
        reseal(b, n);
        break;
    default: /* valid */
        break;
    }
    return n;
}

#endif
