/* wire.h: little-endian byte encoding of integers and IEEE-754 doubles, byte by byte, so
 * datagrams and recordings have one layout on every host (no struct copies, no alignment) */
#ifndef BHL_NET_WIRE_H
#define BHL_NET_WIRE_H

#include <stdint.h>
#include <string.h>

static inline void bhl_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void bhl_put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static inline void bhl_put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

/* a double as its IEEE-754 bit pattern (the value is copied, not the struct layout) */
static inline void bhl_put_f64(uint8_t *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v);
    bhl_put_u64(p, v);
}

static inline uint16_t bhl_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t bhl_get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int i = 0; i < 4; i++) v |= (uint32_t)p[i] << (8 * i);
    return v;
}

static inline uint64_t bhl_get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i);
    return v;
}

static inline double bhl_get_f64(const uint8_t *p)
{
    uint64_t v = bhl_get_u64(p);
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

#endif
