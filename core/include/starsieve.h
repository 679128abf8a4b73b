/*
 * starsieve core: the octahedral latitude/longitude mesh of Huang et al.
 * (2018) and a catalog index for field-of-view queries.
 *
 * C99, no dependencies beyond libm. Query paths never allocate: callers pass
 * buffers with their capacities. Every function returns an int status
 * (SS_OK = 0, negative on error); ss_status_message() gives its text.
 * Angles are degrees unless a name says otherwise.
 *
 * Reentrant: the core keeps no mutable static or global state. Every call's
 * state lives in its arguments and the caller's work buffers, so tasks may
 * call any function at once on one shared, read-only index or image, each
 * with buffers of its own (tests/t_threads.c; make check fails on any
 * writable static). No call recurses, and none takes more than
 * SS_STACK_BYTES of stack (make check: gcc's call graph with each
 * function's frame, at -O2 on x86-64).
 */
#ifndef STARSIEVE_H
#define STARSIEVE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SS_MAX_LEVEL (16)
#define SS_STACK_BYTES (8192) /* the most stack any call takes, its callees included */
#define SS_PI (3.14159265358979323846)
#define SS_DEG2RAD (SS_PI / 180.0)
#define SS_RAD2DEG (180.0 / SS_PI)
#define SS_MAX_ABS_RA_DEG (1.0e9) /* an RA past this is SS_EDOMAIN, as NaN is: modulo 360 it keeps no digit */

/* Status codes. */
#define SS_OK (0)
#define SS_ELEVEL (-1)     /* level outside 1..SS_MAX_LEVEL */
#define SS_EDOMAIN (-2)    /* an angle or count outside its range, NaN, or an RA past SS_MAX_ABS_RA_DEG */
#define SS_ECELL (-3)      /* cell id outside 0..ss_mesh_n_cells(level)-1 */
#define SS_ETRUNC (-4)     /* output buffer too small: results truncated */
#define SS_ENULL (-5)      /* a required pointer is NULL */
#define SS_EUNSORTED (-6)  /* index arrays are inconsistent */
/* catalog images (ss_image_open) */
#define SS_EIMG_TRUNC (-10)     /* buffer shorter than the header or the image it declares */
#define SS_EIMG_MAGIC (-11)     /* not a starsieve image */
#define SS_EIMG_VERSION (-12)   /* a format version this reader does not know */
#define SS_EIMG_BYTEORDER (-13) /* byte-order mark is not little-endian */
#define SS_EIMG_CRC (-14)       /* CRC-32 mismatch: the image is corrupt */
#define SS_EIMG_LAYOUT (-15)    /* header or record size, level or cell count inconsistent, or a table not
                                 * exactly where the layout puts it (or its padding not zero) */
#define SS_EIMG_SIZE (-16)      /* a table extends beyond the image or into the next */
#define SS_EIMG_ORDER (-17)     /* tables or cell offsets out of order */
#define SS_EIMG_RECORD (-18)    /* a star record is not a unit vector in its cell */
#define SS_EIMG_HEADER (-19)    /* a header field out of range: sensor, epoch, reserved bytes, name */
#define SS_EIMG_TRAILING (-20)  /* bytes after the image's CRC */
#define SS_EIMG_PAIRS (-21)     /* a pair outside the stars or the section's range, out of order, or in the wrong bin */
#define SS_EIMG_CAPS (-22)      /* a cell-cap list past the stars, not ascending or incomplete, or its offsets out of order */
#define SS_EIMG_STARS (-23)     /* fewer than 4 stars, an id of 0 or past 2^63-1, a magnitude outside [-2, 30],
                                 * or a cell's records out of (magnitude, id) order */
#define SS_EIMG_PATTERNS (-24)  /* a flight image's pattern table refused by ss_patterns_attach */

/*
 * ss_status_message: the text of a status.
 *   Given:    status, any int
 *   Returned: a static, constant string (never NULL; "unknown status" for a code not listed)
 */
const char *ss_status_message(int status);

/* ---- mesh ---------------------------------------------------------------- */

/*
 * ss_mesh_n_cells: cells of the mesh at a level.
 *   Given:    level  1..SS_MAX_LEVEL
 *   Returned: 8 * 4^(level-1), or 0 for a bad level.
 */
int64_t ss_mesh_n_cells(int level);

/*
 * ss_mesh_locate: the cell holding a direction, in O(1) arithmetic.
 *   Given:    level        1..SS_MAX_LEVEL
 *             ra_deg       right ascension, any finite value (taken mod 360)
 *             dec_deg      declination in [-90, 90]
 *   Returned: *cell        linear cell id, 0..n_cells-1
 *   Status:   SS_OK, SS_ELEVEL, SS_EDOMAIN (non-finite RA, Dec out of range), SS_ENULL
 *   Notes:    Octants 0-3 are north (RA quadrant 0-3), 4-7 south. Within an
 *             octant, cells are numbered band by band from the pole, band j
 *             (0-based) holding 2j+1 cells left to right in RA, so the id is
 *             octant * 4^(level-1) + j^2 + position. Dec 0 belongs to the
 *             north, RA 90k to the quadrant starting there.
 */
int ss_mesh_locate(int level, double ra_deg, double dec_deg, int64_t *cell);

/*
 * ss_mesh_locate_batch: ss_mesh_locate for n directions.
 *   Returned: cells[n]; *done = directions located (n on success)
 *   Status:   SS_OK, SS_ELEVEL, SS_ENULL, or SS_EDOMAIN with *done the
 *             first bad direction
 */
int ss_mesh_locate_batch(int level, int64_t n, const double *ra_deg, const double *dec_deg, int64_t *cells,
                         int64_t *done);

/*
 * ss_mesh_locate_vec: as ss_mesh_locate for a vector (x, y, z), any length > 0.
 *   Given:    level 1..SS_MAX_LEVEL, xyz[3] finite, not zero
 *   Returned: *cell
 *   Status:   SS_OK, SS_ELEVEL, SS_EDOMAIN (a non-finite or zero vector), SS_ENULL
 */
int ss_mesh_locate_vec(int level, const double xyz[3], int64_t *cell);

/*
 * ss_mesh_code: the paper's 2-D code of a cell.
 *   Given:    level, cell
 *   Returned: *octant (0-7), *lat_code (1 at the equator .. 2^(level-1) at
 *             the pole), *lon_code (1 .. 2j+1, counted from the octant's RA start)
 *   Status:   SS_OK, SS_ELEVEL, SS_ECELL, SS_ENULL
 */
int ss_mesh_code(int level, int64_t cell, int *octant, int *lat_code, int *lon_code);

/*
 * ss_mesh_from_code: inverse of ss_mesh_code.
 *   Status:   SS_OK, SS_ELEVEL, SS_ECELL (a code outside the mesh), SS_ENULL
 */
int ss_mesh_from_code(int level, int octant, int lat_code, int lon_code, int64_t *cell);

/*
 * ss_mesh_vertices: the corners of a cell in the RA/Dec plane.
 *   Returned: ra_deg[3], dec_deg[3]. Edges are straight lines in that
 *             plane. The cell touching a pole has the pole as a whole edge:
 *             its vertices are (ra0, dec_pole), (ra0, dec_b), (ra0 + 90, dec_b)
 *             and it spans the full 90 deg of RA at every Dec.
 *   Status:   SS_OK, SS_ELEVEL, SS_ECELL, SS_ENULL
 */
int ss_mesh_vertices(int level, int64_t cell, double ra_deg[3], double dec_deg[3]);

/*
 * ss_mesh_bounds: RA/Dec bounding box of a cell (degrees).
 *   Status:   SS_OK, SS_ELEVEL, SS_ECELL, SS_ENULL
 */
int ss_mesh_bounds(int level, int64_t cell, double *ra_min, double *ra_max, double *dec_min, double *dec_max);

/*
 * ss_mesh_area: exact spherical area of a cell, steradians.
 *   Given:    level 1..SS_MAX_LEVEL, cell 0 .. ss_mesh_n_cells(level) - 1
 *   Returned: *area_sr (0 on error)
 *   Status:   SS_OK, SS_ELEVEL, SS_ECELL, SS_ENULL
 *   Notes:    The area of a region bounded by straight lines in (RA, Dec) is
 *             the integral of its RA width times cos(Dec) over Dec, done in
 *             closed form.
 */
int ss_mesh_area(int level, int64_t cell, double *area_sr);

/*
 * ss_mesh_cap_cells: every cell that may hold a point of a spherical cap.
 *   Given:    level, ra_deg, dec_deg (centre), radius_deg in (0, 90],
 *             capacity (entries of cells[])
 *   Returned: cells[] ascending, *count (the full number, even when larger
 *             than capacity)
 *   Status:   SS_OK, SS_ETRUNC (only the first `capacity` written), SS_ELEVEL,
 *             SS_EDOMAIN, SS_ENULL
 *   Notes:    Complete: never misses a cell holding a point of the cap
 *             (a margin of 1e-9 deg absorbs rounding). Cells are tested
 *             against the cap band by band in RA/Dec terms. cells[count ..
 *             capacity-1] is working space for the sort (left unspecified).
 */
int ss_mesh_cap_cells(int level, double ra_deg, double dec_deg, double radius_deg, int64_t *cells,
                      int64_t capacity, int64_t *count);

/* ---- catalog index ------------------------------------------------------- */

/*
 * An index over n stars: stars are grouped by cell (cell k holds entries
 * cell_start[k] .. cell_start[k+1]-1) and ordered by RA within a cell.
 * All arrays belong to the caller; ss_index_build fills them. Queries never
 * allocate and take about 4 KB of stack.
 */
typedef struct {
    int level;
    int64_t n_stars;
    const int64_t *cell_start; /* n_cells + 1 */
    const int64_t *star_id;    /* n: the caller's index of each entry */
    const double *ra_deg;      /* n: RA of each entry, [0, 360) */
    const double *xyz;         /* 3n: unit vector of each entry */
    const double *mag;         /* n: magnitude of each entry */
    const float *xyz32;        /* NULL, or 3n: x, y then z of each entry in single precision
                                * (ss_index_attach_f32), which counts test first */
} ss_index;

/*
 * ss_index_build: fill an index from star positions.
 *   Given:    level, n, ra_deg[n] (any finite), dec_deg[n] in [-90, 90],
 *             mag[n] (may be NULL: all 0)
 *   Returned: cell_start[n_cells+1], star_id[n], ra_sorted[n], xyz[3n],
 *             mag_sorted[n] (caller-allocated), and *index pointing at them
 *   Status:   SS_OK, SS_ELEVEL, SS_EDOMAIN (a bad coordinate), SS_ENULL
 *   Notes:    A counting sort by cell (stable: a cell keeps the input order); no
 *             allocation. O(n + cells).
 */
int ss_index_build(int level, int64_t n, const double *ra_deg, const double *dec_deg, const double *mag,
                   int64_t *cell_start, int64_t *star_id, double *ra_sorted, double *xyz, double *mag_sorted,
                   ss_index *index);

/*
 * ss_index_attach_f32: single-precision copies of an index's unit vectors.
 *   Given:    index (built), buf[3 n_stars] (caller-allocated)
 *   Returned: buf (all x, then all y, then all z); index->xyz32 = buf
 *   Status:   SS_OK, SS_ENULL
 *   Notes:    ss_index_count_batch and ss_index_rect_count_batch then test
 *             stars on these (half the bytes, eight at a time on AVX2 hosts),
 *             and so do ss_index_cone and ss_index_cone_batch on AVX-512
 *             hosts (sixteen at a time, the ids packed by compress stores);
 *             each settles in double precision the few stars within 5e-7 of
 *             an edge (scaled by the field's tangents for its sides), where
 *             single precision cannot decide: the counts and lists are the
 *             double test's, star for star and in the same order.
 */
int ss_index_attach_f32(ss_index *index, float *buf);

/*
 * ss_index_check: verify that an index's arrays are consistent (offsets
 * non-decreasing and within n, every entry in its cell, RA sorted in a cell).
 *   Status:   SS_OK, SS_EUNSORTED, SS_ENULL, SS_ELEVEL
 */
int ss_index_check(const ss_index *index);

/* Counters a query may report (pass NULL to skip). */
typedef struct {
    int64_t cells;      /* cells visited */
    int64_t candidates; /* stars whose distance was computed */
    int64_t hits;       /* stars inside the cap */
} ss_query_stats;

/*
 * ss_index_cone: stars within radius_deg of (ra_deg, dec_deg).
 *   Given:    index, centre, radius_deg in (0, 90], capacity of out[]
 *   Returned: out[] the caller's indices, ascending; *count (full number even
 *             when it exceeds capacity); stats if not NULL (accumulated)
 *   Status:   SS_OK, SS_ETRUNC, SS_EDOMAIN, SS_ENULL
 *   Notes:    out[*count .. capacity-1] is working space for the sort, left
 *             unspecified: with room for *count more ids the sort is a radix
 *             sort, else a heapsort in place (the same result, slower).
 */
int ss_index_cone(const ss_index *index, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                  int64_t capacity, int64_t *count, ss_query_stats *stats);

/*
 * ss_index_cone_batch: ss_index_cone for m centres, results packed.
 *   Given:    sorted: non-zero to order each cone's indices ascending (else
 *             they come cell by cell, which saves a sort of large cones)
 *   Returned: offsets[m+1] (cone k is out[offsets[k] .. offsets[k+1]-1]);
 *             *done = cones completed.
 *   Status:   SS_OK, or SS_ETRUNC when cone *done did not fit: call again
 *             from there with a larger buffer. SS_EDOMAIN names no cone:
 *             *done is the first bad centre.
 *   Notes:    Into a buffer of 2^21 ids or more, runs of ids are written
 *             with non-temporal stores (x86-64), past the caches. Sorted, each
 *             cone's list is sorted with the rest of out[] as working space,
 *             as in ss_index_cone; out[] past the lists is left unspecified.
 */
int ss_index_cone_batch(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                        double radius_deg, int sorted, int64_t *offsets, int64_t *out, int64_t capacity,
                        int64_t *done, ss_query_stats *stats);

/*
 * ss_index_count_batch: number of stars in each of m cones (on index->xyz32 when attached:
 *   ss_index_attach_f32, the same counts).
 *   Given:    index, m centres ra_deg[m], dec_deg[m], radius_deg in (0, 90]
 *   Returned: counts[m] (0 from the first bad centre on), *stats (may be NULL)
 *   Status:   SS_OK, SS_EDOMAIN (a bad radius or centre), SS_ENULL
 */
int ss_index_count_batch(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                         double radius_deg, int64_t *counts, ss_query_stats *stats);

/*
 * ss_index_pair_count: pairs of the index's stars at most radius_deg apart
 *   (each pair once; a star is not its own pair), the cone test of
 *   ss_index_count_batch about each star's unit vector, so the count is the
 *   same whichever star of a pair is the centre.
 *   Status:   SS_OK, SS_EDOMAIN (radius not in (0, 90], or an entry's RA not
 *             finite), SS_ENULL
 *   Notes:    Each star counts only the entries after its own, in entry
 *             order: half the stars of its cone, mostly in memory the cone
 *             before it read.
 */
int ss_index_pair_count(const ss_index *index, double radius_deg, int64_t *pairs, ss_query_stats *stats);

/*
 * ss_index_rect_count_batch: stars in each of m true fields: the gnomonic
 *   rectangle of half-sizes half_x_deg x half_y_deg (each in (0, 90)) about the
 *   boresight (ra_deg[k], dec_deg[k]) at roll_deg[k] (axes u, v east and north
 *   at roll 0, turned from east towards north).
 *   Returned: counts[m]
 *   Status:   SS_OK, SS_EDOMAIN (a bad centre, roll or size), SS_ENULL
 *   Notes:    A star is inside when w > 0 and |x| <= tan(half_x) w,
 *             |y| <= tan(half_y) w (w, x, y its components along the boresight,
 *             u and v); stars of the inscribed cap count without the test.
 */
int ss_index_rect_count_batch(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                              const double *roll_deg, double half_x_deg, double half_y_deg, int64_t *counts,
                              ss_query_stats *stats);

/*
 * ss_index_brightest_batch: the n brightest stars of each of m cones.
 *   Returned: out[m*n] row k holding cone k's stars brightest first (ties by
 *             the caller's index), counts[m] = min(n, stars in cone k)
 *   Status:   SS_OK, SS_EDOMAIN, SS_ENULL
 */
int ss_index_brightest_batch(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                             double radius_deg, int64_t n, int64_t *out, int64_t *counts,
                             ss_query_stats *stats);

/*
 * ss_index_brightest_union: mark the n brightest stars of each of m cones
 * (seed 000's step 3: the union over sampled fields).
 *   Given:    scratch[n] working space; chosen[n_stars] (caller's index),
 *             left as given except that chosen stars are set to 1
 *   Returned: counts[m] = min(n, stars in cone k) unless counts is NULL
 *   Status:   SS_OK, SS_EDOMAIN (n < 1, a bad centre or radius), SS_ENULL
 */
int ss_index_brightest_union(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                             double radius_deg, int64_t n, int64_t *scratch, unsigned char *chosen, int64_t *counts,
                             ss_query_stats *stats);

/*
 * ss_index_brightest_union_grouped: as ss_index_brightest_union, for many
 * boresights grouped by the caller (e.g. by mesh cell): each group queries
 * one cap of radius r + its spread, sorts those stars by magnitude, and
 * each member scans that list brightest first until it has n stars.
 *   Given:    order[m], a listing of the boresights (indices 0..m-1) with
 *             group g at order[group_start[g] .. group_start[g+1]-1];
 *             work[work_capacity] (>= n) for the shared lists; a group whose
 *             list does not fit is answered one boresight at a time
 *   Returned: chosen[] as ss_index_brightest_union; counts[m] = min(n, stars
 *             in cone k); stats (hits = stars kept, candidates = distances
 *             computed)
 *   Status:   SS_OK, SS_EDOMAIN (n < 1, work_capacity < n, a bad centre or
 *             radius), SS_EUNSORTED (group_start or order inconsistent), SS_ENULL
 *   Notes:    The same stars as one query per boresight: each member's
 *             field lies inside its group's cap, and the distance test is
 *             the one the other queries use.
 */
int ss_index_brightest_union_grouped(const ss_index *index, int64_t m, const double *ra_deg, const double *dec_deg,
                                     const int64_t *order, int64_t n_groups, const int64_t *group_start,
                                     double radius_deg, int64_t n, int64_t *work, int64_t work_capacity,
                                     unsigned char *chosen, int64_t *counts, ss_query_stats *stats);

/* ---- cell caps: the flight query path --------------------------------- */

/*
 * A cell-cap table over an index: for every cell of a mesh level, the stars
 * within radius_deg + rho of the cell's centre (rho: the cell's radius), its
 * first n_inner[k] within radius_deg - rho. A cone of radius <= radius_deg
 * centred in cell k holds only stars of list k, and every inner star when its
 * radius is radius_deg: a query is one locate and one scan. Lists hold the
 * caller's star indices, inner ones first, each part ascending. All arrays
 * belong to the caller.
 */
typedef struct {
    int level;
    int by_rank;            /* lists in order of the caller's rank (for brightest), no inner part */
    double radius_deg;      /* the largest cone radius the table answers */
    int64_t n_stars;
    const int64_t *start;   /* n_cells + 1: list k is star[start[k] .. start[k+1]-1] */
    const int64_t *n_inner; /* n_cells */
    const int32_t *star;    /* start[n_cells] entries: caller's index */
    const double *xyz;      /* 3 n_stars: unit vectors by the caller's index */
} ss_cellcap;

/*
 * ss_cellcap_geometry: every cell's centre and radius at a level, what a
 *   table's build spends most of its time on at a few thousand stars.
 *   Returned: geometry[SS_CELLCAP_GEOMETRY * n_cells]: per cell its centre's
 *             RA, Dec (degrees) and unit vector, then rho (degrees)
 *   Status:   SS_OK, SS_ELEVEL, SS_ENULL
 */
#define SS_CELLCAP_GEOMETRY (6)
int ss_cellcap_geometry(int level, double *geometry);

/*
 * ss_cellcap_build: fill a table for cones up to radius_deg from an index.
 *   Given:    index, level (of the table's cells), geometry (that level's,
 *             from ss_cellcap_geometry, or NULL to compute it here),
 *             radius_deg in (0, 80], rank[n_stars] and order[n_stars]
 *             (inverse permutations: the caller's order of preference, e.g.
 *             brightest first) or both NULL, scratch[n_stars], capacity of
 *             star[]
 *   Returned: start[n_cells+1], n_inner[n_cells], star[capacity],
 *             xyz[3 n_stars], *n_entries (the entries the table needs), *table
 *   Status:   SS_OK; SS_ETRUNC when capacity < *n_entries (call again with
 *             star[*n_entries]); SS_ELEVEL, SS_EDOMAIN (also: rank and order
 *             not inverse permutations, or a geometry entry out of range),
 *             SS_EUNSORTED, SS_ENULL
 *   Notes:    One cone query per cell; no allocation. With rank, each list
 *             is in rank order and has no inner part (n_inner = 0).
 */
int ss_cellcap_build(const ss_index *index, int level, const double *geometry, double radius_deg,
                     const int64_t *rank, const int64_t *order, int64_t *scratch, int64_t *start, int64_t *n_inner,
                     int32_t *star, int64_t capacity, double *xyz, int64_t *n_entries, ss_cellcap *table);

/*
 * ss_cellcap_check: a table's offsets, counts and star indices stay inside its arrays.
 *   Status:   SS_OK, SS_EUNSORTED, SS_ELEVEL, SS_EDOMAIN, SS_ENULL
 */
int ss_cellcap_check(const ss_cellcap *table);

/*
 * ss_cellcap_count_batch: stars within radius_deg (<= the table's) of each of m centres.
 *   Status:   SS_OK, SS_EDOMAIN (a bad centre or radius: counts before it are set), SS_ENULL
 */
int ss_cellcap_count_batch(const ss_cellcap *table, int64_t m, const double *ra_deg, const double *dec_deg,
                           double radius_deg, int64_t *counts);

/*
 * ss_cellcap_rect_count_batch: ss_index_rect_count_batch through the cell caps: the same
 *   counts, from one locate and one scan of a list a field. The field's circumscribed
 *   radius must be at most the table's.
 *   Status:   SS_OK, SS_EDOMAIN (a bad centre, roll or size, or a field wider than the
 *             table: counts before it are set), SS_ENULL
 */
int ss_cellcap_rect_count_batch(const ss_cellcap *table, int64_t m, const double *ra_deg, const double *dec_deg,
                                const double *roll_deg, double half_x_deg, double half_y_deg, int64_t *counts);

/*
 * ss_cellcap_cone_batch: the stars of each of m cones, packed in out[] (cone k
 *   is out[offsets[k] .. offsets[k+1]-1]), ascending when `sorted`, else the
 *   stars near the cell's centre first. Sorted, the rest of out[] serves as
 *   working space (left unspecified), as in ss_index_cone.
 *   Status:   SS_OK; SS_ETRUNC when cone *done does not fit (nothing of it is
 *             written; call again from there); SS_EDOMAIN, SS_ENULL
 */
int ss_cellcap_cone_batch(const ss_cellcap *table, int64_t m, const double *ra_deg, const double *dec_deg,
                          double radius_deg, int sorted, int64_t *offsets, int64_t *out, int64_t capacity,
                          int64_t *done);

/*
 * ss_cellcap_brightest_union: mark the n first stars (by the table's rank) of
 *   each of m cones in chosen[] (one byte per star, set to 1); counts[m] =
 *   min(n, stars in cone k). Seed 000's step 3: each cone scans its cell's
 *   list in rank order until it has n stars inside.
 *   Status:   SS_OK, SS_EDOMAIN (a table without rank, n < 1, a bad centre
 *             or radius), SS_ENULL
 */
int ss_cellcap_brightest_union(const ss_cellcap *table, int64_t m, const double *ra_deg, const double *dec_deg,
                               double radius_deg, int64_t n, unsigned char *chosen, int64_t *counts);

/* ---- exact selection (ground) ----------------------------------------------- */

/*
 * ss_exact_union: decide stars first .. first+count-1 of the exact union of
 *   "the n_best first stars (by rank) within radius_deg" over every cone
 *   centre (docs/exact_selection.md): chosen[s] = 1 when some centre within
 *   radius_deg of s has fewer than n_best stars ranked before s within
 *   radius_deg; other entries are left as given.
 *   Given:    index over the stars, xyz[3 n] (unit vectors, caller's order),
 *             rank[n] (0 = first; ties already broken), radius_deg in (0, 45],
 *             n_best >= 1, only[n] (decide only where non-zero) or NULL,
 *             work[work_size] with work_size >= 3 n
 *   Status:   SS_OK, SS_EDOMAIN, SS_ETRUNC (work too small), SS_ENULL
 *   Notes:    No allocation. Call it on slices of the stars to report progress.
 */
int ss_exact_union(const ss_index *index, const double *xyz, const int64_t *rank, double radius_deg, int64_t n_best,
                   const unsigned char *only, int64_t first, int64_t count, int64_t *work, int64_t work_size,
                   unsigned char *chosen);

/* ---- the certificate's minimum over roll (ground) --------------------------- */

/* One end of a star's roll interval, for ss_fewest_over_roll's work buffer. */
typedef struct {
    double pos;    /* roll, radians */
    int64_t order; /* sort key after pos: ends before starts, then the order made */
    int64_t delta; /* +1 a start, -1 an end, 0 the probe at roll 0 */
} ss_roll_event;

/*
 * ss_fewest_over_roll: at each of m boresights, the fewest stars of the true
 *   field shrunk by a margin over every roll, and a roll reaching it (the
 *   certificate's step 3, docs/certificate.md). A star counts when it lies
 *   at least margin (a chord) inside each of the field's four edge planes.
 *   Given:    m boresights g[3 m] (unit vectors), margin[m] in [0, 2)
 *             offsets[m + 1] (0 first, non-decreasing), stars[offsets[m]]:
 *             boresight q's candidate stars are stars[offsets[q] ..
 *             offsets[q + 1] - 1], indices into xyz[3 n] (unit vectors);
 *             they must include every star of the field (e.g. the
 *             circumscribed cone's)
 *             half_x_rad, half_y_rad in (0, pi/2): the field's half-angles
 *             (equal: a square field, whose count repeats every pi/2)
 *             work[work_size]: work_size >= 8 k + 1 for the largest k
 *   Returned: fewest[m]; roll_rad[m] in [0, pi) ([0, pi/2) when square);
 *             *done = boresights finished
 *   Status:   SS_OK, SS_EDOMAIN (a half-angle, margin, offset or star index
 *             out of range, a non-finite boresight), SS_ETRUNC (work too
 *             small), SS_ENULL
 *   Notes:    Roll intervals are taken open (an end is passed before a start
 *             at the same roll), so fewest never exceeds the count at the
 *             roll returned. No allocation.
 */
int ss_fewest_over_roll(int64_t m, const double *g, const double *margin, const int64_t *offsets,
                        const int64_t *stars, int64_t n, const double *xyz, double half_x_rad, double half_y_rad,
                        ss_roll_event *work, int64_t work_size, int64_t *fewest, double *roll_rad, int64_t *done);

#define SS_ROLL_MAX_EDGES (64) /* the edges of a polygon field */

/*
 * ss_fewest_over_roll_polygon: ss_fewest_over_roll for a convex polygon field
 *   about the boresight (a detector seen through its lens, held inside such a
 *   polygon): the intersection of n_edges planes through the eye, each given
 *   by its inward unit normal in the camera frame (x right, y down, z the
 *   boresight); a star counts when it lies at least margin inside each.
 *   Given:    m, g, margin, offsets, stars, n, xyz as ss_fewest_over_roll's;
 *             n_edges in [3, SS_ROLL_MAX_EDGES], normals[3 n_edges] (unit to
 *             1e-9); work[work_size]: work_size >= 4 n_edges k + 1 for the
 *             largest k
 *   Returned: fewest[m]; roll_rad[m] in [0, 2 pi) (a polygon has no period);
 *             *done = boresights finished
 *   Status:   SS_OK, SS_EDOMAIN (as ss_fewest_over_roll's, a normal that is
 *             not unit, n_edges out of range, a field whose pieces over roll
 *             are more than a convex polygon makes), SS_ETRUNC, SS_ENULL
 *   Notes:    A star at angle phi from east through north lies at the camera's
 *             polar angle phi + roll; each edge holds it on an arc of roll,
 *             their intersection is at most n_edges pieces. The count is over
 *             open intervals, as ss_fewest_over_roll's. No allocation.
 */
int ss_fewest_over_roll_polygon(int64_t m, const double *g, const double *margin, const int64_t *offsets,
                                const int64_t *stars, int64_t n, const double *xyz, int n_edges, const double *normals,
                                ss_roll_event *work, int64_t work_size, int64_t *fewest, double *roll_rad,
                                int64_t *done);

/* ---- on-board catalog image (docs/image_format.md) ------------------------ */

#define SS_IMAGE_MAGIC "SSNAVIMG"
#define SS_IMAGE_VERSION (3) /* version 1 (no pair section) and 2 (no cell caps) still open */

/*
 * A pattern table: four-star patterns of an image's records keyed by their shape (the five smaller of
 * their six angles over the largest, sorted, each in one of SS_PAT_BINS bins: key = sum b_k SS_PAT_BINS^k),
 * in an open-addressing table of 2^bits slots, each pattern at or after its home slot (the top bits of
 * key x 0x9E3779B97F4A7C15) with no empty slot between (identify/patterns.py builds it). The arrays are
 * the caller's; ss_patterns_attach checks them once.
 */
#define SS_PAT_BINS (50)
#define SS_PAT_EMPTY (0xFFFFFFFFu)  /* the key of an empty slot */
#define SS_PAT_MAX_KEYS (64)        /* the keys of one combination of centroids looked up at most */
#define SS_PAT_MAX_CANDIDATES (64)  /* the candidates of one combination kept at most */
#define SS_PAT_COMBOS (5)           /* a pattern pass looks at most this many times max_triads combinations */
#define SS_PAT_DISK_FILL (0.8)      /* a pattern's disk: its radius over the inscribed half-field (patterns.py) */

typedef struct {
    const uint32_t *keys;  /* 2^bits keys, SS_PAT_EMPTY where empty */
    const uint32_t *stars; /* 4 x 2^bits image records, ascending within a pattern */
    int bits;              /* 4 .. 28 */
    int longest_run;       /* the furthest a pattern lies from its home slot */
    int64_t patterns;      /* slots in use */
    double fov_min_deg, fov_max_deg; /* the fields across it serves */
} ss_patterns;

/*
 * A validated image: pointers into the caller's buffer (never copied) and
 * its header decoded. Valid while the buffer is.
 */
typedef struct ss_image {
    const ss_patterns *patterns; /* attached by ss_patterns_attach (NULL: none): the scale-free search */
    const struct ss_image *tier; /* attached by ss_tier_attach (NULL: none): the stars that confirm, not search */
    const unsigned char *data, *cells, *stars, *ids;
    const unsigned char *pairs, *kvector; /* version 2's pair section, NULL in version 1 */
    const unsigned char *caps, *cap_entries; /* version 3's cell caps, NULL before */
    uint32_t n_cap_cells, n_cap_entries, cap_entry;
    int cap_level;
    float cap_radius_deg;
    uint32_t size, n_stars;
    uint32_t n_pairs, pair_record, n_bins;
    int64_t key_min, key_max, key_width; /* pairs' keys (2^60 cos angle) and the k-vector's bins */
    float pair_min_deg, pair_max_deg;
    int version;
    int level;
    double epoch_yr;
    float fov_x_deg, fov_y_deg, mag_limit, min_sep_deg, radius_deg;
    unsigned stars_per_fov, min_stars;
    unsigned char source_sha256[32];
    char source_name[33];
} ss_image;

/*
 * ss_crc32: CRC-32 (IEEE 802.3, as zlib's crc32) of n bytes.
 *   Given:    data[n] (n = 0: any pointer)
 *   Returned: the CRC; check value 0xCBF43926 for "123456789"
 */
uint32_t ss_crc32(const void *data, size_t n);

/*
 * ss_image_open: validate an image in buffer[0 .. length-1].
 *   Given:    length, exactly the image's size (its header says it)
 *   Returned: *img (zeroed unless SS_OK)
 *   Status:   SS_OK, SS_ENULL, SS_EIMG_TRUNC, SS_EIMG_TRAILING, SS_EIMG_MAGIC,
 *             SS_EIMG_VERSION, SS_EIMG_BYTEORDER, SS_EIMG_CRC, SS_EIMG_LAYOUT,
 *             SS_EIMG_HEADER, SS_EIMG_SIZE, SS_EIMG_ORDER, SS_EIMG_RECORD,
 *             SS_EIMG_PAIRS (versions 2, 3), SS_EIMG_CAPS (version 3)
 *   Notes:    Reads nothing outside the buffer whatever its content, and
 *             nothing beyond the header before the sizes are checked; no
 *             alignment needed. O(stars): every record is located once.
 *             SS_EIMG_HEADER: a non-finite epoch or one outside 1900-2100,
 *             a field size or radius not in (0, 90] deg, a non-finite
 *             limiting magnitude or close-pair threshold, N_B = 0, min stars
 *             outside 1..N_B, a reserved byte not zero, or a source name with
 *             a byte that is not printable ASCII before its NUL padding.
 */
int ss_image_open(const void *buffer, size_t length, ss_image *img);

/*
 * ss_image_star: record k (0 .. n_stars-1) of an image: catalog id, unit
 *   vector, magnitude, flags (bit 0 variable, bit 1 multiple). Any output
 *   pointer may be NULL. With a verification tier attached, k = n_stars + t
 *   is the tier's record t (the numbering every match of the solver uses).
 *   Status:   SS_OK, SS_ENULL, SS_EDOMAIN (k out of range)
 */
int ss_image_star(const ss_image *img, int64_t k, uint64_t *id, double xyz[3], double *mag, unsigned *flags);

/*
 * ss_tier_attach: attach a verification tier to an opened image. The tier
 *   is another opened image (version 1 is enough) of the stars the camera
 *   detects that the navigation catalog does not hold; the searches still
 *   look up patterns in the image alone, but every attitude they try is
 *   confirmed, and its false-match bound computed, over the stars of both
 *   (ss_image_verify_cone), and the per-frame fit (ss_refit) matches both.
 *   Given:    img and tier opened, tier with no tier of its own, the same
 *             epoch (to 1e-6 yr), n_stars of both below 2^31 together
 *   Returned: img->tier = tier (the caller keeps tier valid while img is)
 *   Status:   SS_OK, SS_ENULL, SS_EDOMAIN
 */
int ss_tier_attach(ss_image *img, const ss_image *tier);

/*
 * ss_image_verify_cone: ss_image_cone over the image's records and then its
 *   tier's (numbered n_stars + t, ascending after the image's own): the
 *   stars a solution is confirmed against.
 *   Status:   as ss_image_cone; SS_ETRUNC with *count the total when past
 *             capacity (out[] holds the first capacity of them)
 */
int ss_image_verify_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                         int64_t capacity, int64_t *count);

/*
 * ss_image_cone: records within radius_deg of (ra_deg, dec_deg), ascending.
 *   Status:   as ss_index_cone (out[] past the records: working space, as there)
 */
int ss_image_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                  int64_t capacity, int64_t *count);

/*
 * ss_image_brightest: the n brightest records of a cap, brightest first (ties by record).
 *   Given:    an opened image, the cap's centre and radius_deg in (0, 90], n >= 1
 *   Returned: out[n], *count = min(n, records in the cap)
 *   Status:   SS_OK, SS_EDOMAIN (n < 1, a bad centre or radius), SS_ENULL
 */
int ss_image_brightest(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t n,
                       int64_t *out, int64_t *count);

/*
 * ss_image_caps_cone: ss_image_cone through a version-3 image's cell caps: the
 *   same records, ascending, from one locate and one scan of the list of the
 *   cell holding the centre.
 *   Status:   SS_OK, SS_ETRUNC (as ss_image_cone), SS_EDOMAIN (no cell-cap
 *             section, radius not in (0, the section's radius], or a bad
 *             centre), SS_ENULL
 */
int ss_image_caps_cone(const ss_image *img, double ra_deg, double dec_deg, double radius_deg, int64_t *out,
                       int64_t capacity, int64_t *count);

/*
 * ss_image_pair_range: the pairs [*first, *last) of a version-2 or 3 image that the
 *   k-vector gives for angles in [lo_deg, hi_deg]: every pair in that range
 *   is among them (the caller tests each with ss_image_pair), sorted by
 *   angle. O(1).
 *   Status:   SS_OK, SS_EDOMAIN (no pair section, or not 0 <= lo_deg <= hi_deg <= 180), SS_ENULL
 */
int ss_image_pair_range(const ss_image *img, double lo_deg, double hi_deg, int64_t *first, int64_t *last);

/*
 * ss_image_pair: pair p's record indices (i < j) and the cosine of its angle.
 *   Status:   SS_OK, SS_EDOMAIN (no pair section or p out of range), SS_ENULL
 */
int ss_image_pair(const ss_image *img, int64_t p, uint32_t *i, uint32_t *j, double *cos_angle);

/*
 * ss_patterns_attach: attach a pattern table to an opened image; ss_identify_lis then searches by shape
 *   over the whole focal range of its widest pass (the pattern pass) instead of by pairs.
 *   Returned: img->patterns = pt
 *   Given:    img (opened), pt (its arrays the caller's, kept while the image is used)
 *   Status:   SS_OK, SS_ENULL, SS_EDOMAIN (bits outside 4 .. 28, a key past SS_PAT_BINS^5, a record past
 *             the image's stars or not ascending, a pattern further than longest_run from its home or
 *             with an empty slot between, no empty slot, a count that is not pt->patterns, a field
 *             range outside 0.1 .. 90 deg); img untouched unless SS_OK
 *   Notes:    Reads every slot once: O(2^bits).
 */
int ss_patterns_attach(ss_image *img, const ss_patterns *pt);

/* ---- the flight image: navigation image, verification tier, patterns -- */

#define SS_FLIGHT_MAGIC "SSFLIGHT"
#define SS_FLIGHT_VERSION (1)

/*
 * An opened flight image: its navigation image with the tier and the pattern
 * table attached (nav.tier = &tier, nav.patterns = &patterns when present), the
 * fields across it serves. It points into itself: do not copy or move it
 * after ss_flight_open.
 */
typedef struct {
    ss_image nav, tier;
    ss_patterns patterns;
    uint32_t size;
    float fov_min_deg, fov_max_deg; /* the fields across (the detector's width) its patterns serve */
    float tier_mag_limit;           /* the tier's faintest magnitude (0 without a tier) */
} ss_flight;

/*
 * ss_flight_open: validate a flight image in buffer[0 .. length-1] and attach
 *   its parts. Layout (docs/image_format.md): a 64-byte header (magic
 *   SSFLIGHT, version, byte-order mark, sizes and offsets, the pattern
 *   table's bits, longest run and count, the range of fields, the tier's
 *   magnitude limit), the navigation image (version 2 or 3), its tier (an
 *   image of any version, or none), its pattern table (2^bits u32 keys, then
 *   4 x 2^bits u32 records, or none), each 8-aligned after the one before,
 *   padding zero, then the CRC-32 of all before it.
 *   Returned: *fl (zeroed unless SS_OK); then ss_identify_lis(&fl->nav, ...)
 *             and ss_solve_pixels search by shape and confirm over the tier
 *   Status:   SS_OK, SS_ENULL, the SS_EIMG_* of the container (as
 *             ss_image_open's) and of each image inside it, SS_EIMG_HEADER
 *             for a range or a tier depth its writer never makes (the
 *             narrowest field under 0.1 deg, the widest past 90 deg or past
 *             what one search spans, a range whose mean focal length is not
 *             the navigation image's field, a table for a range the band
 *             search covers or none for one it does not; a tier depth
 *             outside [-2, 30] or brighter than a tier star), SS_EIMG_LAYOUT
 *             for a navigation image without pairs or a pattern table not
 *             4-aligned in memory, SS_EIMG_BYTEORDER for a pattern table on a
 *             big-endian host, SS_EIMG_PATTERNS (ss_patterns_attach, or a
 *             pattern wider than the widest field's disk, or none half as
 *             wide: a table for another range), SS_EDOMAIN (ss_tier_attach)
 *   Notes:    Reads nothing outside the buffer; O(the parts' own checks).
 */
int ss_flight_open(const void *buffer, size_t length, ss_flight *fl);

/*
 * ss_flight_search: the one search that covers an opened flight image's range of fields on a detector
 *   width_px across: the mean of the focal lengths of its narrowest and widest fields, and the tolerance
 *   that spans both (starsieve.camera.focal_range's numbers); set params.lis.focal_tolerance[0] to it.
 *   Status:   SS_OK, SS_ENULL, SS_EDOMAIN (an image not opened, width_px < 1)
 */
int ss_flight_search(const ss_flight *fl, int width_px, double *focal_px, double *focal_tolerance);

/* A camera: the detector (pixel origin at its centre, x right, y down), the focal length, the principal
 * point's offset from the centre and radial distortion: a camera-frame direction of pinhole coordinates u
 * (focal-length units) lands at the pixel f u (1 + k1 r^2 + k2 r^4) + (cx, cy), r = |u|. */
typedef struct {
    int width_px, height_px;
    double focal_px;
    double cx_px, cy_px;
    double k1, k2;
} ss_camera;

/* ---- lost-in-space identification (on an image with pairs: version 2 or 3) - */

#define SS_LIS_MAX_PATTERN (40)    /* centroids a pattern may draw on (the costliest search: 200 MB of work) */
#define SS_LIS_MAX_CENTROIDS (512) /* centroids a frame may hold */
#define SS_LIS_MAX_STEPS (1 << 24) /* a frame's work a band (pairs read, candidates tested), in steps */
#define SS_LIS_MAX_PIXEL_DEG (0.5) /* the coarsest pixel a search runs on, degrees */
#define SS_LIS_MAX_FIELD_DEG (120.0) /* the widest field (its diagonal), degrees */
#define SS_LIS_MAX_NOISE_STEPS (4) /* rungs of the centroid-noise ladder */
#define SS_LIS_NOISE_STEP (2.5)    /* each rung's noise over the one before */
#define SS_LIS_MAX_FOCAL_TOLERANCE (0.75) /* the widest focal range a pass may search: 90 deg known to 50% */
#define SS_LIS_BAND_TOLERANCE (0.02)     /* a pass wider than this is searched in bands (ss_lis_band) */
/* The one-to-one match's outlier gate (starsieve.camera.match's): a match whose residual is more than
 * SS_MATCH_GATE times the median residual, and more than SS_MATCH_FLOOR_PX, is a neighbour taken for the star. */
#define SS_MATCH_GATE (4.0)
#define SS_MATCH_FLOOR_PX (2.0)

/* The search: ss_lis_defaults fills its defaults (the Python matcher's). The camera it runs on is an ss_camera
 * of its own (a pinhole: ss_camera_pinhole), given beside it. */
typedef struct {
    double centroid_noise_px;   /* per axis, sigma (of the ladder's first rung) */
    int noise_steps;            /* rungs of the noise ladder, 1 .. SS_LIS_MAX_NOISE_STEPS: a frame no pass
                                   solves is searched again with the noise SS_LIS_NOISE_STEP times larger
                                   (1: the noise is known) */
    double tolerance_px;        /* a pair's angle error, pixels (0: max(1.5, 4 sigma)) */
    double match_radius_px;     /* 0: max(3, 8 sigma) */
    double rms_limit_px;        /* 0: max(1, 2.5 sigma) */
    double focal_tolerance[2];  /* relative focal error of each pass, [0, SS_LIS_MAX_FOCAL_TOLERANCE] */
    int n_passes;               /* 1 or 2 */
    int pattern_stars;          /* brightest centroids of the patterns, 3 .. SS_LIS_MAX_PATTERN */
    int deep_pattern_stars;     /* a last pass over this many (if more than pattern_stars) */
    int max_triads, max_pyramids; /* the work bound of a pass (a fifth in a quick pass) */
    double max_false_probability;
} ss_lis_params;

typedef struct {
    int solved;
    double R[9];                /* ICRS to camera, row-major (its third row: the boresight) */
    double focal_px;            /* as fitted */
    int64_t matches;            /* centroids matched (of the best solution, if unsolved) */
    double false_probability;   /* the accepted (or best) solution's false-match bound */
    int64_t triads, pyramids;   /* work done */
    int64_t steps;              /* ... in steps: at most SS_LIS_MAX_STEPS times the bands of the widest pass */
    int lost_in_space;          /* ss_identify_track: 1 when tracking fell back to the lost-in-space search */
} ss_lis_result;

/*
 * ss_lis_defaults: the search's defaults (those of the Python matcher, MATCHER_DEFAULTS): centroid noise
 *   0.3 px in a ladder of 3 rungs (0.3, 0.75, 1.875 px), focal tolerances 0.001 then 0.01, 2 passes, 10 pattern stars then 16, 200 triads, 100
 *   pyramids, a false-match bound of 1e-7; the camera is given beside them.
 *   Returned: *params, every field set
 */
void ss_lis_defaults(ss_lis_params *params);

/*
 * ss_lis_work_size: int64 entries of work a frame needs at most, for
 *   ss_identify_lis and ss_identify_track alike: the search's context (its
 *   windows' headers, directions and matches, about 17,000 entries) plus
 *   max over passes of C(N, 2) (26 (W + 2) + 48 + D) + 2 W, plus 3 x 65536 (a
 *   triad's triangles) + 3 x 4096 (projections) + 2 (64 x 512 + 64) (match
 *   candidates), where N is the pass's pattern stars and W the most pairs of
 *   the image in one angle window of that pass (2 eps wide, eps = tolerance
 *   + focal tolerance x the largest pair angle; of a banded pass, its shortest
 *   band's), D = stars / 2 + 2 up to 16384
 *   stars (a window's star table), else 0 (and no windows with a pattern table attached: the
 *   pattern pass builds none); at least ss_track_work_size().
 *   Returned: the entries, or 0 for an image without pairs or bad parameters.
 */
int64_t ss_lis_work_size(const ss_image *img, const ss_camera *camera, const ss_lis_params *params);

/*
 * ss_lis_bands: the bands a pass of focal tolerance t is searched in: 1 up to SS_LIS_BAND_TOLERANCE, else
 *   the fewest bands of one ratio, each at most that wide, tiling f (1 - t) .. f (1 + t).
 *   Returned: the bands, 0 for t outside [0, 1) (or NaN)
 */
int ss_lis_bands(double focal_tolerance);

/*
 * ss_lis_band: band b (0 .. ss_lis_bands - 1, in the order searched: the middle first, then outward, the
 *   shorter focal length first of two) of a pass of focal_px and focal_tolerance.
 *   Returned: the band's centre focal length (NaN for b out of range), *band_tolerance (may be NULL)
 *   Notes:    The bands share one ratio (1 + tb) / (1 - tb) and tile the pass exactly; each is searched
 *             with the pass's budget, and its false-match bound counts the pyramids of the bands
 *             searched before it. Python's identify.matcher.focal_bands gives the same numbers.
 */
double ss_lis_band(double focal_px, double focal_tolerance, int b, double *band_tolerance);

/*
 * ss_track_work_size: int64 entries of work ss_identify_track needs when it does not fall back to
 *   lost-in-space (an image without pairs): its context, about 70,000 entries.
 *   Returned: the entries (a constant of the build)
 */
int64_t ss_track_work_size(void);

/*
 * ss_identify_lis: identify one frame from its centroids (pixels, brightest first).
 *   Returned: record[n] (the image record matched to each centroid, -1 if none), *result
 *   Given:    img (with pairs), camera (a pinhole, ss_camera_pinhole: the centroids are through its
 *             lens already), params (ss_lis_defaults, then the caller's), n centroids x_px[n],
 *             y_px[n] (origin at the detector's centre, x right, y down), work[work_size]
 *   Status:   SS_OK (solved or not: result->solved), SS_EDOMAIN (no pair section, n above
 *             SS_LIS_MAX_CENTROIDS, a non-finite centroid, a bad parameter, or a camera past
 *             the search's range: a pixel coarser than SS_LIS_MAX_PIXEL_DEG, a diagonal wider
 *             than SS_LIS_MAX_FIELD_DEG, an angle tolerance above 1 deg), SS_ETRUNC (work too
 *             small: see ss_lis_work_size), SS_ENULL
 *   Notes:    Every triangle and pyramid passes a scale check (its catalog angles one multiple
 *             of its measured ones); a pass's focal tolerance may reach
 *             SS_LIS_MAX_FOCAL_TOLERANCE, searched in bands past SS_LIS_BAND_TOLERANCE
 *             (ss_lis_band); a match past 4 median residuals, or a star two
 *             centroids could be, is dropped before a solution is judged; an unsolved frame is
 *             searched again at each further rung of the noise ladder (noise_steps).
 *             No allocation. Bounded work for every input: max_triads and max_pyramids bound
 *             the search, and every pair read and candidate tested counts a step; at
 *             SS_LIS_MAX_STEPS times the bands of the widest pass the search stops, unsolved
 *             unless solved already
 *             (result->steps), so the outcome is the same on every machine. All state in
 *             work[]: calls with work buffers of their own may run at once.
 */
int ss_identify_lis(const ss_image *img, const ss_camera *camera, const ss_lis_params *params, int64_t n,
                    const double *x_px, const double *y_px, int64_t *record, ss_lis_result *result, int64_t *work,
                    int64_t work_size);

/*
 * ss_identify_track: identify a frame from a prior attitude R_prior (ICRS to camera) known to within
 *   sigma_deg (0 .. 10): the stars of the predicted field through the image's mesh cells, projected;
 *   the image shift most of the 8 brightest centroids agree on (the prior's error moves every star
 *   alike, up to a roll), nearest-neighbour matches, Wahba's attitude, matches at the match radius
 *   and a refit, twice. Solved with 3 matches or more within the RMS limit; otherwise it falls back
 *   to ss_identify_lis (result->lost_in_space then 1), which needs the pair section.
 *   Status:   as ss_identify_lis; work_size >= ss_track_work_size() for tracking alone, and
 *             ss_lis_work_size() for the fallback (SS_ETRUNC below either)
 */
int ss_identify_track(const ss_image *img, const ss_camera *camera, const ss_lis_params *params,
                      const double R_prior[9], double sigma_deg, int64_t n, const double *x_px, const double *y_px,
                      int64_t *record, ss_lis_result *result, int64_t *work, int64_t work_size);


/* ---- the camera (ss_camera.c) -------------------------------------------------------------------------- */

#define SS_CAMERA_UNDISTORT_STEPS (12) /* Newton steps on the radius (starsieve.camera.model.UNDISTORT_STEPS) */

/* (ss_camera: declared with the search, which runs on one) */

/*
 * ss_camera_check: whether a camera is one the core works with.
 *   Status:   SS_OK; SS_EDOMAIN (a detector outside 16 .. 65536 px a side, a focal length outside [1, 1e7] px,
 *             a principal point off the detector, |k1| > 1, |k2| > 10, or a lens that folds back before the
 *             detector's corner: two directions on one pixel); SS_ENULL
 */
int ss_camera_check(const ss_camera *cam);

/*
 * ss_camera_undistort: pixels as the pinhole of the camera's focal length, centred on its principal axis,
 *   sees them: (x - cx, y - cy) / f undistorted (SS_CAMERA_UNDISTORT_STEPS Newton steps), times f.
 *   Given:    cam, n pixels x_px[n], y_px[n]
 *   Returned: xp_px[n], yp_px[n] (may be x_px and y_px themselves)
 *   Status:   SS_OK, SS_EDOMAIN (a bad camera, n < 0, a non-finite pixel), SS_ENULL
 */
int ss_camera_undistort(const ss_camera *cam, int64_t n, const double *x_px, const double *y_px, double *xp_px,
                        double *yp_px);

/*
 * ss_camera_distort: the inverse: the pixels of pinhole ones (about the principal axis) through the lens.
 *   Status:   as ss_camera_undistort
 */
int ss_camera_distort(const ss_camera *cam, int64_t n, const double *xp_px, const double *yp_px, double *x_px,
                      double *y_px);

/* The camera's geometry: the one place of every projection and field conversion of the core (Python's
 * starsieve.camera.Camera holds the same formulas, tested function for function against these). */

/*
 * ss_camera_pinhole: the pinhole of cam's detector and focal length (no principal point offset, no lens):
 *   the camera a lost-in-space search models once the centroids are through ss_camera_undistort.
 *   Given:    cam (ss_camera_check's)
 *   Returned: the pinhole (a copy; cam untouched)
 */
ss_camera ss_camera_pinhole(const ss_camera *cam);

/*
 * ss_camera_pinhole_uv: the pinhole coordinates (focal-length units) of a camera-frame direction.
 *   Given:    d (any length; z along the boresight)
 *   Returned: *u = d_x / d_z, *v = d_y / d_z (untouched behind the camera)
 *   Status:   1 in front of the camera (d_z > 0), 0 behind it
 */
int ss_camera_pinhole_uv(const double d[3], double *u, double *v);

/*
 * ss_camera_pixel: the pixel (x right, y down, from the detector's centre) of a camera-frame direction
 *   through the camera: its pinhole coordinates, the lens (k1, k2), the principal point.
 *   Given:    cam, d
 *   Returned: *x_px, *y_px (untouched behind the camera)
 *   Status:   1 in front of the camera, 0 behind it
 */
int ss_camera_pixel(const ss_camera *cam, const double d[3], double *x_px, double *y_px);

/*
 * ss_camera_pixel_partials: the partial derivatives of ss_camera_pixel's pixel at a camera-frame direction:
 *   against a small rotation of the direction about the camera's x, y and z axes (d + e x d, radians), and
 *   against the focal length (px), k1 and k2.
 *   Given:    cam, d
 *   Returned: dx[6], dy[6]: d(x_px) and d(y_px) by e_x, e_y, e_z, focal_px, k1, k2 (untouched behind the camera)
 *   Status:   1 in front of the camera, 0 behind it
 */
int ss_camera_pixel_partials(const ss_camera *cam, const double d[3], double dx[6], double dy[6]);

/*
 * ss_camera_sees: ss_camera_pixel, and whether that pixel lands on the detector grown by margin_px, inside
 *   the radius the lens model holds to (twice the detector's corner: starsieve.camera's Camera.project).
 *   Given:    cam, d, margin_px
 *   Returned: *x_px, *y_px (written whenever d is in front of the camera)
 *   Status:   1 seen, 0 not
 */
int ss_camera_sees(const ss_camera *cam, const double d[3], double margin_px, double *x_px, double *y_px);

/*
 * ss_camera_on_detector: whether a pixel lies on the detector grown by margin_px on every side.
 *   Given:    cam, x_px, y_px (from the detector's centre), margin_px
 *   Status:   1 on it, 0 not (a non-finite pixel is not on it)
 */
int ss_camera_on_detector(const ss_camera *cam, double x_px, double y_px, double margin_px);

/*
 * ss_camera_direction: the unit camera-frame direction of a pixel: the principal point and the lens taken
 *   out (ss_camera_undistort's Newton steps), then (u, v, 1) normalised.
 *   Given:    cam, x_px, y_px
 *   Returned: d (unit)
 */
void ss_camera_direction(const ss_camera *cam, double x_px, double y_px, double d[3]);

/*
 * ss_camera_field_deg: the field across `pixels` of a pinhole of focal length focal_px.
 *   Given:    focal_px > 0, pixels > 0
 *   Returned: 2 atan(pixels / 2 / focal_px) in degrees
 */
double ss_camera_field_deg(double focal_px, double pixels);

/*
 * ss_camera_focal_px: ss_camera_field_deg's inverse.
 *   Given:    field_deg in (0, 180), pixels > 0
 *   Returned: pixels / 2 / tan(field_deg / 2)
 */
double ss_camera_focal_px(double field_deg, double pixels);

/*
 * ss_camera_reach_deg: the angle from the principal axis to the detector's corner of a pinhole of cam's
 *   detector at focal length focal_px: the cone that holds every star such a pinhole sees.
 *   Given:    cam (its detector), focal_px > 0
 *   Returned: the angle in degrees
 */
double ss_camera_reach_deg(const ss_camera *cam, double focal_px);

/*
 * ss_camera_focal_range: the one focal length and tolerance that span the fields narrowest_deg ..
 *   widest_deg across `pixels` (starsieve.camera.focal_range's numbers, fields_as_share's range).
 *   Given:    0 < narrowest_deg <= widest_deg < 180, pixels > 0
 *   Returned: *focal_px, the mean of f_n (the narrowest's) and f_w; *tolerance, (f_n - f_w) / (f_n + f_w)
 */
void ss_camera_focal_range(double narrowest_deg, double widest_deg, double pixels, double *focal_px,
                           double *tolerance);

/* ---- stars from pixels (ss_find.c) --------------------------------------------------------------------- */

#define SS_PIXEL_U8 (1)  /* pixels of 8 bits */
#define SS_PIXEL_U16 (2) /* ... 16 bits, native byte order */
#define SS_PIXEL_F64 (3) /* ... doubles (finite) */
#define SS_FIND_MAX_STARS (4096)        /* stars a call may return */
#define SS_FIND_MAX_BLOBS (8192)        /* groups of detection pixels kept (the brightest) */
#define SS_FIND_MAX_PIXELS (64 << 20)   /* pixels a frame may have (64 megapixels) */

typedef struct {
    double threshold_sigma; /* detection: the matched-filtered frame this many noise sigmas up (3) */
    int min_pixels;         /* detection pixels a star covers at least (3) */
    int background_box;     /* background mesh, pixels (64; at most a quarter of the shorter side) */
    double min_width_px;    /* a narrower star is a hot pixel or a cosmic ray (0.3: three pixels in an L are 0.33) */
    double max_elongation;  /* a longer one is a streak (4) */
    int max_stars;          /* the brightest kept (50), at most SS_FIND_MAX_STARS */
    double saturation;      /* a pixel at 0.98 of this is saturated (0: the type's largest value) */
} ss_find_params;

typedef struct {
    double x_px, y_px; /* the centroid: origin at the detector's centre, x right, y down */
    double flux;       /* light above the background, in the frame's units */
    int32_t pixels;    /* detection pixels */
    int32_t saturated; /* 1 if a pixel reached 0.98 of saturation */
} ss_star;

typedef struct {
    int64_t found;      /* stars returned */
    int64_t detections; /* groups of at least min_pixels */
    int64_t rejected;   /* hot pixels repaired, and groups rejected as hot pixels, cosmic rays or streaks */
    double background, background_rms; /* the background map's mean, and the noise of the threshold */
} ss_find_result;

/*
 * ss_find_defaults: the finder's defaults (starsieve.images.stars.StarFinder's).
 *   Returned: *params, every field set
 */
void ss_find_defaults(ss_find_params *params);

/*
 * ss_find_work_size: int64 entries of work ss_find_stars needs for a width x height frame: about 5 bytes a
 *   pixel (a mask byte and a flood-fill entry) plus 30 KiB and 6 rows.
 *   Returned: the entries; 0 for a frame outside the bounds or bad params
 */
int64_t ss_find_work_size(int width, int height, const ss_find_params *params);

/*
 * ss_find_stars: the stars of a frame, brightest first (the steps: ss_find.c's opening comment).
 *   Given:    pixels (type SS_PIXEL_U8, _U16 or _F64; row r at pixels + r * row_stride elements), width and
 *             height (16 .. 65536, at most SS_FIND_MAX_PIXELS), params (ss_find_defaults, then the caller's),
 *             stars[capacity], work[work_size]
 *   Returned: stars[0 .. result->found - 1] (at most min(capacity, max_stars)), *result
 *   Status:   SS_OK; SS_EDOMAIN (a bad parameter or type, row_stride < width, a double that is not finite, a
 *             star's flux past the largest double);
 *             SS_ETRUNC (work_size < ss_find_work_size); SS_ENULL
 *   Notes:    No allocation; work O(pixels), plus O(window) per star returned; all state in work[]: calls with
 *             work buffers of their own may run at once. The noise of a flat integer frame is its
 *             quantisation's (1 / sqrt(12) of a unit). A double frame is read scaled to its own range first:
 *             the frame times any factor, plus any offset, gives the same stars.
 */
int ss_find_stars(const void *pixels, int type, int width, int height, int64_t row_stride, const ss_find_params *params,
                  ss_star *stars, int64_t capacity, ss_find_result *result, int64_t *work, int64_t work_size);


/* ---- the per-frame fit (ss_refit.c) and pixels to attitude (ss_solve.c) ------------------------------- */

typedef struct {
    double R[9];                      /* ICRS to camera, row-major */
    double focal_px, k1, k2;          /* the fitted lens (about the detector's centre) */
    double sigma_focal_px, sigma_k1, sigma_k2; /* their 1-sigma uncertainties, from the fit's residuals */
    int64_t matches;                  /* centroids matched at the end */
    double rms_start_px, rms_px;      /* RMS per axis over the search's matches: its pinhole, the fit */
    int order;                        /* the distortion terms fitted: 0 none, 1 k1, 2 k1 and k2 */
} ss_refit_result;

/*
 * ss_refit_work_size: int64 entries of work ss_refit needs for n centroids on img.
 *   Returned: the entries (about 35,000 + 130 n)
 */
int64_t ss_refit_work_size(const ss_image *img, int64_t n);

/*
 * ss_refit: fit a solved frame's focal length, `terms` of radial distortion (0: none, 1: k1, 2: k1 and k2) and
 *   attitude to every centroid it matches, matching again with each fit (ss_refit.c's opening comment).
 *   Given:    img, cam (the detector; its principal point and lens are taken as 0: give pinhole centroids),
 *             n centroids x_px[n], y_px[n] (pinhole pixels from the centre), the search's R, focal_px and its
 *             n_matches (>= 4) matches centroid[] -> record[], match_radius_px, work[work_size]
 *   Returned: *res; out_centroid[], out_record[] (n at most): its matches (res->matches of them)
 *   Status:   SS_OK, SS_EDOMAIN (a bad camera, terms, count, match or number), SS_ETRUNC (work), SS_ENULL
 *   Notes:    No allocation; bounded: 4 rounds of each order tried, each over at most 4096 stars of the field.
 */
int ss_refit(const ss_image *img, const ss_camera *cam, int terms, int64_t n, const double *x_px, const double *y_px,
             const double R[9], double focal_px, int64_t n_matches, const int64_t *centroid, const int64_t *record,
             double match_radius_px, int64_t *out_centroid, int64_t *out_record, ss_refit_result *res, int64_t *work,
             int64_t work_size);

typedef struct {
    ss_camera camera;      /* the camera the frame is taken with: its lens is taken out before the search */
    ss_find_params find;   /* the star finder */
    ss_lis_params lis;     /* the search (its focal_px, width_px and height_px are the camera's) */
    int refit_terms;       /* -1: no per-frame fit; 0: the focal length; 1: and k1; 2: and k2 */
    double refit_radius_px; /* the fit's match radius (0: max(3, 8 x the search's centroid noise)) */
} ss_solve_params;

typedef struct {
    int solved;
    double R[9];           /* ICRS to camera (the camera's principal axis: its third row) */
    double focal_px, k1, k2; /* the search's focal length, or the fit's lens (about the pinhole's centre) */
    int64_t stars;         /* stars found */
    int64_t matches;       /* stars identified */
    int second_look;       /* 1: the stars are the second look's (SS_SECOND_LOOK_*), the first solved nothing */
    double false_probability;
    double covariance[9];  /* the attitude's, rad^2 about the camera's x, y and z axes (ss_attitude_covariance);
                              zero where the matches cannot give one */
    double noise_px;       /* the centroids' noise per axis the solution's residuals infer (0: none inferred) */
    ss_find_result find;
    ss_lis_result lis;
    ss_refit_result refit;
} ss_solve_result;

/*
 * ss_attitude_covariance: the covariance of a solved frame's attitude R from its m matches: the pixel least
 *   squares of a small rotation e about the camera's axes (R = (I + [e]x) R_true to first order) beside the lens
 *   terms the frame fitted, which share its uncertainty, the noise the residuals' own (ss_uncertainty.c).
 *   Given:    img, lens (the solution's pinhole: focal_px, k1, k2; principal point 0), terms (-1: no lens term
 *             fitted; 0: the focal length; 1: and k1; 2: and k2), R[9], m matches centroid[m] -> record[m]
 *             (image records), the n centroids' pinhole pixels x_px[n], y_px[n] (from the centre)
 *   Returned: cov[9] (rad^2, row-major; zero unless SS_OK), *noise_px (per axis: sqrt(SSR / (2m - p)))
 *   Status:   SS_OK, SS_EDOMAIN (terms, fewer matches than the parameters, a centroid or record index out
 *             of range, a star behind the camera, a geometry that fixes no attitude), SS_ENULL
 *   Notes:    No allocation; m <= SS_LIS_MAX_CENTROIDS.
 */
int ss_attitude_covariance(const ss_image *img, const ss_camera *lens, int terms, const double R[9], int64_t m,
                           const int64_t *centroid, const int64_t *record, int64_t n, const double *x_px,
                           const double *y_px, double cov[9], double *noise_px);

/*
 * ss_solve_defaults: the finder's and the search's defaults, no per-frame fit.
 *   Returned: *params, every field set (the camera's 0: the caller's to fill)
 */
void ss_solve_defaults(ss_solve_params *params);

/*
 * ss_solve_work_size: int64 entries of work ss_solve_pixels (and ss_solve_centroids) needs.
 *   Returned: the most of the finder's, the search's and the fit's, plus 6144; 0 for a bad camera or an
 *             image without pairs
 */
int64_t ss_solve_work_size(const ss_image *img, const ss_solve_params *params);

/*
 * ss_solve_pixels: pixels to attitude: the frame's stars, through the camera to its pinhole, identified
 *   against img, and the fit of the frame's lens if asked (ss_solve.c).
 *   Given:    img (with pairs), params (ss_solve_defaults, then the camera), pixels (type SS_PIXEL_*, width x
 *             height: the camera's detector, rows row_stride elements apart), stars[capacity], record[capacity],
 *             work[work_size]
 *   Returned: stars[0 .. res->stars - 1] (raw centroids, brightest first), record[] (the image record each is,
 *             -1 if none), *res
 *   Status:   SS_OK (solved or not: res->solved), SS_EDOMAIN (a bad camera or parameter, pixels not of the
 *             camera's size), SS_ETRUNC (work), SS_ENULL; the steps' own statuses
 *   Notes:    No allocation; bounded by the finder's and the search's bounds (twice: a frame that gives
 *             fewer than SS_SECOND_LOOK_STARS stars and solves nothing is looked at once more, its stars
 *             found at SS_SECOND_LOOK_SIGMA times the threshold, and searched again); all state in work[].
 */
#define SS_SECOND_LOOK_STARS (12)
#define SS_SECOND_LOOK_SIGMA (0.8)
int ss_solve_pixels(const ss_image *img, const ss_solve_params *params, const void *pixels, int type, int width,
                    int height, int64_t row_stride, ss_star *stars, int64_t capacity, int64_t *record,
                    ss_solve_result *res, int64_t *work, int64_t work_size);

/*
 * ss_solve_centroids: ss_solve_pixels from its second step: n stars already found, at raw pixels x_px[n],
 *   y_px[n] (brightest first, origin at the detector's centre), through the camera's lens, identified and
 *   fitted. res->find is zero.
 *   Status:   as ss_solve_pixels; SS_EDOMAIN for n above SS_LIS_MAX_CENTROIDS or a non-finite centroid
 */
int ss_solve_centroids(const ss_image *img, const ss_solve_params *params, int64_t n, const double *x_px,
                       const double *y_px, int64_t *record, ss_solve_result *res, int64_t *work, int64_t work_size);

/*
 * ss_attitude_angles: the boresight and roll of an ICRS-to-camera rotation R (rows: the detector's x, y and
 *   boresight axes in ICRS): the boresight's RA in [0, 360) and Dec, and the roll in [0, 360), the angle
 *   from north to the detector's y axis (down), turned towards east (ss_solve.c).
 *   Given:    R[9], row-major
 *   Returned: *ra_deg, *dec_deg, *roll_deg
 *   Notes:    At a pole the RA is that of the boresight's (tiny) x, y part, and the roll is measured from
 *             that meridian's north.
 */
void ss_attitude_angles(const double R[9], double *ra_deg, double *dec_deg, double *roll_deg);

#ifdef __cplusplus
}
#endif
#endif /* STARSIEVE_H */
