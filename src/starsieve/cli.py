"""Command line: ``starsieve build|report|compare|stats|export|check-image|mesh compare|info``.

Errors a user can cause print one line to stderr and exit with status 2;
no output file is written by a run that fails.
"""

from __future__ import annotations

import argparse
import sys

from . import __version__
from .commands.build import cmd_build, cmd_info, cmd_report, cmd_stats
from .commands.compare import cmd_compare, cmd_mesh_compare
from .commands.export import cmd_check_image, cmd_export
from .errors import StarsieveError

__all__ = ["main"]


def _add_catalog_args(p):
    p.add_argument("--catalog", default=None,
                   help="embedded (default: Hipparcos V<=8), hipparcos, bsc5, bigsky, or a path "
                        "(hip_main.dat[.gz], BSC5 xplanet text, .csv, .parquet)")
    p.add_argument("--columns", default=None, metavar="NAME=HEADER,...",
                   help="CSV/Parquet column mapping, e.g. ra_deg=RA,dec_deg=DE,vmag=V,id=HIP")
    p.add_argument("--ra-unit", default="deg", choices=("deg", "hours"), help="unit of RA in CSV files")
    p.add_argument("--epoch", type=float, default=2000.0, help="epoch of the output positions, Julian years "
                                                               "(default 2000.0)")


def _add_sensor_args(p):
    p.add_argument("--fov", default="15x15", help="field FXxFY in degrees, or one number for a circular field's "
                                                 "diameter (default 15x15)")
    p.add_argument("--mag-limit", type=float, default=5.6, help="limiting V magnitude (default 5.6)")
    p.add_argument("--min-sep", type=float, default=1.0, help="close-pair threshold, degrees (default 1.0)")
    p.add_argument("--stars-per-fov", type=int, default=15, help="N_B brightest kept per field (default 15)")
    p.add_argument("--min-stars", type=int, default=4, help="fewest stars the matcher needs per field (default 4)")
    p.add_argument("--boresight", default="123.4,-41.9", help="RA,DEC (deg) of the field for Table 2 "
                                                              "(default 123.4,-41.9)")
    p.add_argument("--stats-samples", type=int, default=100_000,
                   help="independent boresights for the statistics (default 100000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")


def parser():
    from .screening.methods import METHODS
    from .screening.steps import PAIR_POLICIES

    ap = argparse.ArgumentParser(prog="starsieve", description="Navigation star catalogs for star sensors.")
    ap.add_argument("--version", action="version", version=f"starsieve {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="screen a catalog into a navigation catalog (seed 000)")
    _add_catalog_args(b)
    _add_sensor_args(b)
    b.add_argument("--pair-policy", default="fainter-of-pair", choices=PAIR_POLICIES,
                   help="how close pairs are resolved (default fainter-of-pair)")
    b.add_argument("--method", default="mc", choices=METHODS,
                   help="how step 3 chooses the stars (default mc, the paper's Monte Carlo)")
    b.add_argument("--samples", type=int, default=100_000, help="random boresights M (default 100000)")
    b.add_argument("--mag-step", type=float, default=0.1, help="raise of the limit per check round (default 0.1)")
    b.add_argument("--out", required=True, help="output directory (catalog.csv, report.json)")
    b.add_argument("--report", action="store_true", help="also write report.html and its figures (needs matplotlib)")
    b.set_defaults(func=cmd_build)

    rp = sub.add_parser("report", help="the HTML design-review report of a build directory")
    rp.add_argument("dir", help="a starsieve build --out directory")
    rp.add_argument("--mesh-level", type=int, default=3, choices=range(1, 7), metavar="1-6",
                    help="level of the mesh figures (default 3)")
    rp.set_defaults(func=cmd_report)

    s = sub.add_parser("stats", help="stars-per-field statistics of any catalog file")
    s.add_argument("catalog", help="catalog name or path (see build --catalog)")
    s.add_argument("--columns", default=None, help="CSV/Parquet column mapping")
    s.add_argument("--ra-unit", default="deg", choices=("deg", "hours"))
    s.add_argument("--epoch", type=float, default=2000.0, help="epoch, Julian years (default 2000.0)")
    _add_sensor_args(s)
    s.add_argument("--json", default=None, metavar="PATH", help="also write the statistics as JSON")
    s.set_defaults(func=cmd_stats)

    c = sub.add_parser("compare", help="the selection methods side by side on one catalog and sensor")
    _add_catalog_args(c)
    _add_sensor_args(c)
    c.add_argument("--methods", default=None, help=f"comma-separated subset of {','.join(METHODS)} (default all)")
    c.add_argument("--samples", type=int, default=100_000, help="random boresights of mc (default 100000)")
    c.add_argument("--convergence", default="1e3,1e4,1e5,1e6,1e7",
                   help="sample counts of the mc-against-exact table ('' for none)")
    c.add_argument("--out", required=True, help="output directory (compare.json, compare.md, size_vs_coverage.png)")
    c.set_defaults(func=cmd_compare)

    m = sub.add_parser("mesh", help="the seed-001 mesh")
    msub = m.add_subparsers(dest="mesh_command", required=True)
    mc = msub.add_parser("compare", help="the mesh against an RA/Dec grid, the cube, HTM and HEALPix")
    mc.add_argument("--levels", default="1-8", help="seed mesh levels, e.g. 1-8 or 3,4,5 (default 1-8)")
    mc.add_argument("--boresights", type=int, default=10_000, help="random fields per size (default 10000)")
    mc.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    mc.add_argument("--no-healpix", action="store_true", help="leave HEALPix out even if healpy is installed")
    mc.add_argument("--json", default=None, metavar="PATH", help="also write the comparison as JSON")
    mc.set_defaults(func=cmd_mesh_compare)

    from .io.export.formats import FORMATS

    e = sub.add_parser("export", help="write a built catalog for other tools or the spacecraft")
    e.add_argument("dir", help="a starsieve build --out directory")
    e.add_argument("--format", required=True, choices=FORMATS)
    e.add_argument("--out", required=True, help="output file (c-header: PATH gives PATH.c and PATH.h)")
    e.add_argument("--level", type=int, default=None, help="mesh level of the image (default: automatic)")
    e.set_defaults(func=cmd_export)

    ci = sub.add_parser("check-image", help="validate a binary catalog image with the C reader")
    ci.add_argument("file")
    ci.set_defaults(func=cmd_check_image)

    i = sub.add_parser("info", help="versions and the embedded catalog's provenance")
    i.set_defaults(func=cmd_info)
    return ap


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except StarsieveError as exc:
        print(f"starsieve: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("starsieve: interrupted", file=sys.stderr)
        return 130
