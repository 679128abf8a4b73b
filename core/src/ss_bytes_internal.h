/*
 * Little-endian fields read byte by byte (no alignment, any host) and the layout's 8-byte alignment and zero
 * padding: what the catalog image's reader (ss_image.c) and the flight image's (ss_flight.c) share. Nothing
 * here keeps state.
 */
#ifndef SS_BYTES_INTERNAL_H
#define SS_BYTES_INTERNAL_H

#include <stdint.h>
#include <string.h>

static inline uint32_t align8(uint32_t v) { return (v + 7u) & ~7u; }

/* Whether bytes [from, to) of b are zero: the padding between two tables. */
static inline int zero_gap(const unsigned char *b, uint32_t from, uint32_t to)
{
    for (uint32_t k = from; k < to; k++)
        if (b[k] != 0) return 0;
    return 1;
}

static inline uint16_t rd16(const unsigned char *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t rd32(const unsigned char *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t rd64(const unsigned char *p) { return (uint64_t)rd32(p) | ((uint64_t)rd32(p + 4) << 32); }
static inline int64_t rdi64(const unsigned char *p)
{
    uint64_t u = rd64(p);
    int64_t v;
    memcpy(&v, &u, sizeof v);
    return v;
}
static inline int32_t rdi32(const unsigned char *p)
{
    uint32_t u = rd32(p);
    return u <= 0x7fffffffu ? (int32_t)u : -(int32_t)(~u) - 1;
}
static inline double rdf64(const unsigned char *p)
{
    uint64_t u = rd64(p);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}
static inline float rdf32(const unsigned char *p)
{
    uint32_t u = rd32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

#endif
