#!/usr/bin/env python3
"""Locate: starsieve Mesh.locate against healpy ang2pix and cdshealpix lonlat_to_healpix (single
thread), same directions, same run.

    python benchmarks/bench_locate.py [--n 1000000]

Compares levels and nsides of about the same number of cells (8 * 4**(L-1)
against 12 * nside**2). cdshealpix (``pip install '.[bench]'``) is left out
when it is not installed; it takes astropy angles, made once outside the timing.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from starsieve.sky.mesh import Mesh
from skies import uniform
from timing import best_of


def main(argv=None):
    import healpy as hp

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    ra, dec = uniform(args.n, rng)
    try:
        import astropy.units as u
        import cdshealpix
        from astropy.coordinates import Latitude, Longitude
        lon, lat = Longitude(ra, u.deg), Latitude(dec, u.deg)
    except ImportError:
        cdshealpix = None
    print(f"{args.n} directions")
    print(f"{'level':>5}{'cells':>10}{'Mpts/s':>9}{'nside':>7}{'pixels':>10}{'healpy':>8}{'ratio':>7}"
          f"{'cdshealpix':>11}{'ratio':>7}")
    for level, nside in ((4, 4), (6, 16), (8, 64), (12, 1024)):
        m = Mesh(level)
        t_m = best_of(lambda: m.locate(ra, dec), 5)[0]
        t_h = best_of(lambda: hp.ang2pix(nside, ra, dec, lonlat=True, nest=True), 5)[0]
        cds = ""
        if cdshealpix is not None:
            depth = int(np.log2(nside))
            t_c = best_of(lambda: cdshealpix.lonlat_to_healpix(lon, lat, depth, num_threads=1), 5)[0]
            cds = f"{args.n / t_c / 1e6:>11.1f}{t_c / t_m:>6.1f}x"
        print(f"{level:>5}{m.n_cells:>10}{args.n / t_m / 1e6:>9.1f}{nside:>7}{12 * nside**2:>10}"
              f"{args.n / t_h / 1e6:>8.1f}{t_h / t_m:>6.1f}x{cds}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
