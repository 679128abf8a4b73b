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

/* A catalog image's star record (docs/image_format.md): its unit vector as three 2^30-scaled int32, then its
 * magnitude and flags. */
#define SS_RECORD_SIZE (16u)

/* The integer dot product of records i and j of a record table: exact in int64 (2^60 times the cosine of
 * their angle), so the writer and every reader order pairs alike. */
static inline int64_t ss_record_dot(const unsigned char *records, uint32_t i, uint32_t j)
{
    const unsigned char *a = records + (size_t)i * SS_RECORD_SIZE, *b = records + (size_t)j * SS_RECORD_SIZE;
    return (int64_t)rdi32(a) * rdi32(b) + (int64_t)rdi32(a + 4) * rdi32(b + 4) + (int64_t)rdi32(a + 8) * rdi32(b + 8);
}

#endif
