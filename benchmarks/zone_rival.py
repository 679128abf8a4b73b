"""The strongest simple rival of a cone query we could write: a compiled Dec-zone index.

Stars in Dec zones of height h, sorted by RA inside a zone; a cone visits the
zones its Dec range crosses and, in each, binary-searches the RA window of
the cap over that zone (the exact half-width at the zone's widest Dec, with
the RA wrap), then tests the distance of every star of the window. Compiled
here with the system C compiler at -O3, as the C core is; loaded with ctypes.
``ZoneIndex.tuned`` tries several heights and keeps the fastest.
"""

from __future__ import annotations

import ctypes
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from starsieve.sky.geometry import radec_to_unit
from timing import best_over

SOURCE = r"""
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#define D2R (M_PI / 180.0)
#define R2D (180.0 / M_PI)

static int64_t lower(const double *a, int64_t s, int64_t e, double v)
{ while (s < e) { int64_t m = s + (e - s) / 2; if (a[m] < v) s = m + 1; else e = m; } return s; }
static int64_t upper(const double *a, int64_t s, int64_t e, double v)
{ while (s < e) { int64_t m = s + (e - s) / 2; if (a[m] <= v) s = m + 1; else e = m; } return s; }

/* RA half-width (deg) of the cap (centre dec dc, radius r) over Dec [lo, hi], or 180 for all of it */
static double half_width(double dc, double r, double lo, double hi)
{
    if (dc + r >= 90.0 || dc - r <= -90.0) return 180.0;
    double sdc = sin(dc * D2R), cdc = cos(dc * D2R), cr = cos(r * D2R);
    double widest = asin(sdc / cr) * R2D; /* the Dec where the cap is widest */
    double d = widest < lo ? lo : widest > hi ? hi : widest;
    if (d <= dc - r || d >= dc + r) d = d < dc ? dc - r : dc + r;
    double cd = cos(d * D2R), sd = sin(d * D2R);
    double x = (cr - sd * sdc) / (cd * cdc);
    if (x <= -1.0) return 180.0;
    if (x >= 1.0) return 1e-9;
    return acos(x) * R2D + 1e-9;
}

/* branch-free, as the C core's: stars near the cap's edge make the test unpredictable */
static void scan(const double *xyz, const int64_t *id, int64_t a, int64_t b, const double *c, double cr,
                 int64_t *n, int64_t *out, int64_t cap)
{
    int64_t k = *n;
    if (!out) {
        for (int64_t p = a; p < b; p++) k += xyz[3 * p] * c[0] + xyz[3 * p + 1] * c[1] + xyz[3 * p + 2] * c[2] >= cr;
    } else if (k + (b - a) <= cap) {
        for (int64_t p = a; p < b; p++) {
            out[k] = id[p];
            k += xyz[3 * p] * c[0] + xyz[3 * p + 1] * c[1] + xyz[3 * p + 2] * c[2] >= cr;
        }
    } else {
        for (int64_t p = a; p < b; p++)
            if (xyz[3 * p] * c[0] + xyz[3 * p + 1] * c[1] + xyz[3 * p + 2] * c[2] >= cr) {
                if (k < cap) out[k] = id[p];
                k++;
            }
    }
    *n = k;
}

static int cmp_id(const void *a, const void *b)
{ int64_t x = *(const int64_t *)a, y = *(const int64_t *)b; return (x > y) - (x < y); }

/* The floor under every list: counts[k] ids written for each cone k, no search and no test. */
void write_floor(int64_t m, const int64_t *counts, int64_t *out)
{
    int64_t used = 0;
    for (int64_t q = 0; q < m; q++)
        for (int64_t j = 0; j < counts[q]; j++, used++) out[used] = used;
}

/* counts[m]; with out, the stars of cone k into out[offsets[k] ..], ascending when sorted (qsort);
 * returns the stars found */
int64_t zone_query(int64_t nz, double h, const int64_t *start, const double *ra, const double *xyz,
                   const int64_t *id, int64_t m, const double *qra, const double *qdec, double r,
                   int64_t *counts, int64_t *offsets, int64_t *out, int64_t cap, int sorted)
{
    double cr = cos(r * D2R);
    int64_t used = 0;
    if (offsets) offsets[0] = 0;
    for (int64_t q = 0; q < m; q++) {
        double a = qra[q] * D2R, d = qdec[q] * D2R;
        double c[3] = {cos(d) * cos(a), cos(d) * sin(a), sin(d)};
        double lo = qdec[q] - r, hi = qdec[q] + r;
        int64_t z0 = (int64_t)floor(((lo < -90.0 ? -90.0 : lo) + 90.0) / h);
        int64_t z1 = (int64_t)floor(((hi > 90.0 ? 90.0 : hi) + 90.0) / h);
        if (z1 >= nz) z1 = nz - 1;
        int64_t n = 0;
        int64_t *o = out ? out + used : 0;
        for (int64_t z = z0; z <= z1; z++) {
            int64_t s = start[z], e = start[z + 1];
            if (s == e) continue;
            double zlo = -90.0 + z * h, zhi = zlo + h;
            double w = half_width(qdec[q], r, zlo, zhi);
            if (w >= 180.0) { scan(xyz, id, s, e, c, cr, &n, o, cap - used); continue; }
            double l = qra[q] - w, u = qra[q] + w;
            if (l < 0.0) {
                scan(xyz, id, lower(ra, s, e, l + 360.0), e, c, cr, &n, o, cap - used);
                scan(xyz, id, s, upper(ra, s, e, u), c, cr, &n, o, cap - used);
            } else if (u >= 360.0) {
                scan(xyz, id, lower(ra, s, e, l), e, c, cr, &n, o, cap - used);
                scan(xyz, id, s, upper(ra, s, e, u - 360.0), c, cr, &n, o, cap - used);
            } else {
                scan(xyz, id, lower(ra, s, e, l), upper(ra, s, e, u), c, cr, &n, o, cap - used);
            }
        }
        if (sorted && o && used + n <= cap) qsort(o, (size_t)n, sizeof *o, cmp_id);
        counts[q] = n;
        used += n;
        if (offsets) offsets[q + 1] = used;
    }
    return used;
}
"""

_lib = None


def library():
    """The compiled rival (cc -O3), or None when no C compiler is found."""
    global _lib
    if _lib is None:
        d = Path(tempfile.mkdtemp(prefix="starsieve-zone-"))
        (d / "zone.c").write_text(SOURCE)
        try:
            subprocess.run(["cc", "-O3", "-std=c99", "-D_DEFAULT_SOURCE", "-shared", "-fPIC", "-o", str(d / "zone.so"),
                            str(d / "zone.c"), "-lm"], check=True, capture_output=True)
        except (OSError, subprocess.CalledProcessError):
            return None
        lib = ctypes.CDLL(str(d / "zone.so"))
        p = ctypes.c_void_p
        lib.zone_query.argtypes = [ctypes.c_int64, ctypes.c_double, p, p, p, p, ctypes.c_int64, p, p,
                                   ctypes.c_double, p, p, p, ctypes.c_int64, ctypes.c_int]
        lib.zone_query.restype = ctypes.c_int64
        lib.write_floor.argtypes = [ctypes.c_int64, p, p]
        lib.write_floor.restype = None
        _lib = lib
    return _lib


def _ptr(a):
    return None if a is None else a.ctypes.data_as(ctypes.c_void_p)


class ZoneIndex:
    """Dec zones of ``height_deg``, RA-sorted inside each."""

    def __init__(self, ra_deg, dec_deg, height_deg):
        self.lib = library()
        self.h = float(height_deg)
        self.nz = int(np.ceil(180.0 / self.h))
        zone = np.minimum(((np.asarray(dec_deg) + 90.0) // self.h).astype(np.int64), self.nz - 1)
        order = np.lexsort((np.asarray(ra_deg), zone))
        self.ra = np.ascontiguousarray(np.asarray(ra_deg, float)[order] % 360.0)
        self.xyz = np.ascontiguousarray(radec_to_unit(np.asarray(ra_deg)[order], np.asarray(dec_deg)[order]))
        self.id = np.ascontiguousarray(order.astype(np.int64))
        self.start = np.searchsorted(zone[order], np.arange(self.nz + 1)).astype(np.int64)

    def _run(self, ra, dec, r, counts, offsets=None, out=None, sort=False):
        return self.lib.zone_query(self.nz, self.h, _ptr(self.start), _ptr(self.ra), _ptr(self.xyz), _ptr(self.id),
                                   ra.size, _ptr(ra), _ptr(dec), r, _ptr(counts), _ptr(offsets), _ptr(out),
                                   0 if out is None else out.size, int(sort))

    def count_batch(self, ra, dec, r, counts=None):
        counts = np.empty(ra.size, np.int64) if counts is None else counts
        self._run(ra, dec, r, counts)
        return counts

    def cone_batch(self, ra, dec, r, out, counts=None, offsets=None, sort=False):
        """(offsets, out[:total]) into the caller's buffer ``out`` (must be large enough); each cone's
        ids ascending with ``sort`` (the C library's qsort)."""
        counts = np.empty(ra.size, np.int64) if counts is None else counts
        offsets = np.empty(ra.size + 1, np.int64) if offsets is None else offsets
        used = self._run(ra, dec, r, counts, offsets, out, sort)
        if used > out.size:
            raise ValueError("zone index: output buffer too small")
        return offsets, out[:used]

    @classmethod
    def tuned(cls, ra_deg, dec_deg, r, qra, qdec, heights=None):
        """The zone index whose height counts ``qra``/``qdec`` fastest, among fractions of ``r``."""
        best = None
        for h in heights or [r * f for f in (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0, 2.0)]:
            z = cls(ra_deg, dec_deg, h)
            counts = np.empty(qra.size, np.int64)
            # timed over 0.2 s each: three calls alone let a slow spell of the machine pick a poor height
            t, _ = best_over(lambda: z.count_batch(qra, qdec, r, counts), 0.2)
            if best is None or t < best[0]:
                best = (t, z)
        return best[1]


def write_floor(counts, out):
    """Write counts[k] ids for each cone k into ``out``, as a list must, with nothing else to do."""
    library().write_floor(counts.size, _ptr(np.ascontiguousarray(counts, np.int64)), _ptr(out))

