#!/usr/bin/env python3
"""Cap queries, counts and lists: starsieve's flight path (cell caps) and mesh index against a
compiled Dec-zone index (benchmarks/zone_rival.py), scipy cKDTree and healpy, in the same run.

    python benchmarks/bench_cone.py [--queries 20000] [--sizes 5000,1e5] [--level L] [--double] [--rounds 3]

Catalogs: uniform random skies of 5k, 1e5 and 1e6 stars and, when present,
the Big Sky file (../shared/data). Radii 5.66 and 10.55 deg. Counts: cell
caps and the mesh index, the zone index, cKDTree ``query_ball_point(...,
return_length=True)`` and healpy query_disc + per-pixel buckets + an exact
filter. Lists: each method's cone lists into a reused buffer (cKDTree its
Python lists), and the time to write that many ids with no search at all.
Sorted lists: each cone's ids ascending (the mesh index's default; the zone
index with qsort; cKDTree's lists of a batch are sorted already), checked id
for id. Prints queries per second and ratios, and checks that every method
finds the same number of stars in every cone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from starsieve.sky.geometry import chord_for_angle, radec_to_unit
from starsieve.sky import mesh
from starsieve.sky.mesh import MAX_LEVEL, MeshIndex

sys.path.insert(0, str(Path(__file__).resolve().parent))
import zone_rival  # noqa: E402  (the compiled Dec-zone index, beside this script)
from skies import uniform  # noqa: E402
from timing import best_over  # noqa: E402


MIN_TIME = 0.5


def timed(fn, min_time=None):
    """(best seconds, last result) of repeated calls over ``min_time`` s, at most --min-time."""
    return best_over(fn, MIN_TIME if min_time is None else min(min_time, MIN_TIME))


ROUNDS = 1


def timed_rounds(fns, keep=lambda out: out):
    """{name: (best seconds, kept result)} of the methods ``fns`` timed in turn, --rounds times, so that
    a slow spell of the shared machine falls on every method alike; ``keep`` copies what a method
    returns before the next one overwrites the buffer they share."""
    best = {}
    for _ in range(ROUNDS):
        for name, fn in fns.items():
            t, out = timed(fn)
            if name not in best or t < best[name][0]:
                best[name] = (t, keep(out))
    return best


class HealpyBuckets:
    """healpy query_disc (inclusive) over per-pixel star buckets, then an exact distance filter."""

    def __init__(self, ra, dec, nside):
        import healpy as hp
        self.hp, self.nside = hp, nside
        self.xyz = radec_to_unit(ra, dec)
        pix = hp.ang2pix(nside, ra, dec, lonlat=True, nest=True)
        self.order = np.argsort(pix, kind="stable")
        self.start = np.searchsorted(pix[self.order], np.arange(hp.nside2npix(nside) + 1))

    def counts(self, cra, cdec, r):
        hp, out = self.hp, np.empty(cra.size, np.int64)
        cxyz = radec_to_unit(cra, cdec)
        cos_r = np.cos(np.radians(r))
        for k in range(cra.size):
            pixels = hp.query_disc(self.nside, cxyz[k], np.radians(r), inclusive=True, nest=True)
            idx = np.concatenate([self.order[self.start[p]:self.start[p + 1]] for p in pixels])
            out[k] = np.count_nonzero(self.xyz[idx] @ cxyz[k] >= cos_r)
        return out


def _rate(n, seconds):
    return f"{n / seconds / 1e6:.2f}M" if n / seconds >= 1e6 else f"{n / seconds / 1e3:.0f}k"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=20000)
    ap.add_argument("--sizes", default="5000,100000,1000000")
    ap.add_argument("--no-bigsky", action="store_true", help="skip the Big Sky file even if present")
    ap.add_argument("--min-time", type=float, default=0.5, help="seconds each timing repeats for (best taken)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="times starsieve and the zone index are each timed, in turn (best taken)")
    ap.add_argument("--level", type=int, help="the mesh index at this level instead of its automatic one")
    ap.add_argument("--double", action="store_true",
                    help="the mesh index without its single-precision copies (mesh.F32_FROM), to compare counts")
    args = ap.parse_args(argv)
    if args.level is not None and not 1 <= args.level <= MAX_LEVEL:
        ap.error(f"--level {args.level}: not a mesh level (1 to {MAX_LEVEL})")
    if args.double:
        mesh.F32_FROM = 1 << 62
    if args.rounds < 1:
        ap.error(f"--rounds {args.rounds}: at least 1")
    global MIN_TIME, ROUNDS
    MIN_TIME, ROUNDS = args.min_time, args.rounds
    rng = np.random.default_rng(0)
    skies = [(f"uniform {int(float(s))}", *uniform(int(float(s)), rng)) for s in args.sizes.split(",")]
    bigsky = Path(__file__).resolve().parents[2] / "shared" / "data" / "bigsky.0.4.0.stars.mag11.parquet"
    if bigsky.exists() and not args.no_bigsky:
        from starsieve.io.readers import read_parquet
        cat = read_parquet(bigsky)
        skies.append((f"bigsky {len(cat)}", cat.ra_deg, cat.dec_deg))
    qra, qdec = uniform(args.queries, rng)
    if zone_rival.library() is None:
        print("no C compiler: the zone-index rival is left out")
    print("queries per second, single thread, the same centres for every method; counts checked equal.")
    print("starsieve: the flight path (cell caps, where the lists fit) and the mesh index; zone: a compiled "
          "Dec-zone index of tuned height; kd: scipy cKDTree (counts with return_length=True); write: the "
          "lists' ids written into the same buffer with nothing else done, the floor under every list")
    head = (f"{'catalog':<17}{'r':>6} {'what':<6}{'caps':>8}{'mesh':>8}{'zone (h)':>15}{'kd':>8}"
            f"{'caps/zone':>10}{'best/zone':>10}{'best/kd':>8}{'healpy':>8}{'write':>8}")
    print(head)
    ok = True
    for name, ra, dec in skies:
        tree = cKDTree(radec_to_unit(ra, dec))
        # fewer centres for the big skies, where cKDTree and the Python lists it returns are slow
        nq = min(args.queries, 2000 if ra.size > 200_000 else args.queries)
        q_ra, q_dec = np.ascontiguousarray(qra[:nq]), np.ascontiguousarray(qdec[:nq])
        cq = radec_to_unit(q_ra, q_dec)
        for r in (5.66, 10.55):
            ix = MeshIndex(ra, dec, radius_deg=r) if args.level is None else MeshIndex(ra, dec, level=args.level)
            caps = MeshIndex(ra, dec, radius_deg=r)
            has_caps = caps.prepare_caps(r) is not None
            zone = zone_rival.ZoneIndex.tuned(ra, dec, r, q_ra[:2000], q_dec[:2000]) \
                if zone_rival.library() else None
            buf = np.empty(1024 + nq * ix._expected_hits(r) * 3 // 2, np.int64)  # reused, as a caller would
            fns = {"mesh": lambda: ix.count_batch(q_ra, q_dec, r)}
            if has_caps:
                fns["caps"] = lambda: caps.count_batch(q_ra, q_dec, r)
            if zone:
                fns["zone"] = lambda: zone.count_batch(q_ra, q_dec, r)
            got = timed_rounds(fns)
            t = {k: v[0] for k, v in got.items()}
            counts = {k: v[1] for k, v in got.items()}
            chord = chord_for_angle(r)
            t["kd"], counts["kd"] = timed(lambda: tree.query_ball_point(cq, chord, return_length=True), 0.2)
            hb = HealpyBuckets(ra, dec, nside=64 if ra.size > 50_000 else 16)
            nh = min(nq, 1000)
            t_hp, c_hp = timed(lambda: hb.counts(q_ra[:nh], q_dec[:nh], r), 0.2)
            same = all(np.array_equal(c, counts["mesh"]) for c in counts.values()) and \
                np.array_equal(counts["mesh"][:nh], c_hp)
            ok &= same
            _row(name, r, "count", t, nq, zone, f"{_rate(nh, t_hp):>8}", same)
            fns = {"mesh": lambda: ix.cone_batch(q_ra, q_dec, r, sort=False, out=buf)}
            if has_caps:
                fns["caps"] = lambda: caps.cone_batch(q_ra, q_dec, r, sort=False, out=buf)
            if zone:
                fns["zone"] = lambda: zone.cone_batch(q_ra, q_dec, r, buf)
            got = timed_rounds(fns, keep=lambda out: (out[0].copy(), None))  # the offsets: the sizes
            tl = {k: v[0] for k, v in got.items()}
            lists = {k: v[1] for k, v in got.items()}
            tl["kd"], kd_lists = timed(lambda: tree.query_ball_point(cq, chord, return_length=False), 0.2)
            sizes = [np.diff(v[0]) for v in lists.values()] + [np.array([len(x) for x in kd_lists])]
            same = all(np.array_equal(z, sizes[0]) for z in sizes)
            ok &= same
            floor = ""
            if zone:
                t_w, _ = timed(lambda: zone_rival.write_floor(sizes[0], buf))
                floor = f"{'':>8}{_rate(nq, t_w):>8}"
            _row(name, r, "list", tl, nq, zone, floor, same)
            # each cone's ids ascending: cKDTree's lists already are (multi-point queries sort)
            fns = {"mesh": lambda: ix.cone_batch(q_ra, q_dec, r, sort=True, out=buf)}
            if has_caps:
                fns["caps"] = lambda: caps.cone_batch(q_ra, q_dec, r, sort=True, out=buf)
            if zone:
                fns["zone"] = lambda: zone.cone_batch(q_ra, q_dec, r, buf, sort=True)
            got = timed_rounds(fns, keep=lambda out: (out[0].copy(), out[1].copy()))
            ts = {k: v[0] for k, v in got.items()}
            ts["kd"] = tl["kd"]
            sorted_ids = got["mesh"][1]
            same &= all(np.array_equal(v[1][1], sorted_ids[1]) for v in got.values())
            k0 = np.array([len(x) for x in kd_lists])
            same &= np.array_equal(np.diff(sorted_ids[0]), k0) and all(
                np.array_equal(kd_lists[k], sorted_ids[1][sorted_ids[0][k]:sorted_ids[0][k + 1]]) for k in range(0, nq, 97))
            ok &= same
            _row(name, r, "sorted", ts, nq, zone, "", same)
            sys.stdout.flush()
    return 0 if ok else 1


def _row(name, r, what, t, nq, zone, extra, same):
    best = min(t.get("caps", np.inf), t["mesh"])
    zone_txt = f"{_rate(nq, t['zone'])} ({zone.h:.2f})" if "zone" in t else "-"
    caps_txt = _rate(nq, t["caps"]) if "caps" in t else "-"
    caps_zone = f"{t['zone'] / t['caps']:.1f}x" if "caps" in t and "zone" in t else "-"
    best_zone = f"{t['zone'] / best:.1f}x" if "zone" in t else "-"
    print(f"{name:<17}{r:>6.2f} {what:<6}{caps_txt:>8}{_rate(nq, t['mesh']):>8}{zone_txt:>15}{_rate(nq, t['kd']):>8}"
          f"{caps_zone:>10}{best_zone:>10}{t['kd'] / best:>7.1f}x{extra}{'' if same else '  COUNTS DIFFER'}")


if __name__ == "__main__":
    sys.exit(main())
