"""Command line: ``starsieve build|report|compare|stats|export|check-image|mesh compare|info``.

Errors a user can cause print one line to stderr and exit with status 2 (a
bad image given to check-image exits 1); no output file is written by a run
that fails.
"""

from __future__ import annotations

import argparse
import sys

from . import __version__
from .commands.build import cmd_build, cmd_info, cmd_report, cmd_stats
from .commands.certify import cmd_certify
from .commands.common import MAX_SEED, float_in, int_in, positive_int, seed_type
from .commands.compare import cmd_compare, cmd_mesh_compare
from .commands.export import cmd_check_image, cmd_export
from .commands.identify import cmd_identify, cmd_simulate, cmd_solve
from .epoch import EPOCH_RANGE_YR
from .errors import StarsieveError
from .identify.solvers import SOLVERS
from .io.export.formats import FORMATS
from .screening.methods import METHODS
from .screening.steps import PAIR_POLICIES
from .sensor import DETECTION_MARGIN_MAG

__all__ = ["main", "parser"]

EXIT_USAGE = 2
EXIT_INTERNAL = 70  # EX_SOFTWARE: a bug, reported in one line


class _Parser(argparse.ArgumentParser):
    """argparse with its errors in one line, as every other error of starsieve."""

    def error(self, message):
        print(f"starsieve: error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _add_catalog_args(p, epoch_default=2000.0):
    p.add_argument("--catalog", default=None,
                   help="embedded (default: Hipparcos V<=8), hipparcos, bsc5, bigsky, or a path "
                        "(hip_main.dat[.gz], BSC5 xplanet text, .csv, .parquet)")
    _add_reader_args(p, epoch_default)


def _add_reader_args(p, epoch_default=2000.0):
    p.add_argument("--columns", default=None, metavar="NAME=HEADER,...",
                   help="CSV/Parquet column mapping, e.g. ra_deg=RA,dec_deg=DE,vmag=V,id=HIP")
    p.add_argument("--ra-unit", default="deg", choices=("deg", "hours"), help="unit of RA in CSV files (default deg)")
    p.add_argument("--source-epoch", type=float_in(*EPOCH_RANGE_YR), default=None, metavar="YEAR",
                   help="Julian epoch of a CSV or Parquet file's positions (required for CSV; Parquet "
                        "defaults to its epoch_year column)")
    p.add_argument("--epoch", type=float_in(*EPOCH_RANGE_YR), default=epoch_default, metavar="YEAR",
                   help="epoch of the output positions, Julian years in [1900, 2100] (default 2000.0" +
                        ("" if epoch_default else "; a build directory keeps its own") + ")")


def _add_sensor_args(p):
    p.add_argument("--fov", default="15x15", help="field FXxFY in degrees, or one number for a circular field's "
                                                 "diameter (default 15x15)")
    p.add_argument("--mag-limit", type=float_in(-2.0, 30.0), default=5.6, help="limiting V magnitude (default 5.6)")
    p.add_argument("--min-sep", type=float_in(0.0, 10.0), default=1.0,
                   help="close-pair threshold, degrees (default 1.0)")
    p.add_argument("--stars-per-fov", type=int_in(1, 10000), default=15,
                   help="N_B brightest kept per field (default 15)")
    p.add_argument("--min-stars", type=int_in(1, 10000), default=4,
                   help="fewest stars the matcher needs per field (default 4)")
    p.add_argument("--isolation", type=float_in(0.0, 60.0, lo_open=True), default=None, metavar="ARCMIN",
                   help="also drop stars with a neighbour of the source within ARCMIN that a sensor still "
                        "detects (default: no such step)")
    p.add_argument("--isolation-mag", type=float_in(-2.0, 30.0), default=None, metavar="V",
                   help="faintest neighbour that counts for --isolation (default: mag limit + 1)")
    _add_stats_args(p)


def _add_stats_args(p):
    p.add_argument("--boresight", default="123.4,-41.9", help="RA,DEC (deg) of the field for Table 2 "
                                                              "(default 123.4,-41.9)")
    p.add_argument("--stats-samples", type=int_in(1, 10**8), default=100_000,
                   help="independent boresights for the statistics (default 100000)")
    p.add_argument("--seed", type=seed_type, default=0, help=f"random seed, 0..{MAX_SEED} (default 0)")


def _add_camera_args(p, fov=True):
    if fov:
        p.add_argument("--fov", default=None, help="camera field FXxFY, deg (default: the build's, else 15x15)")
    p.add_argument("--width", type=int_in(16, 65536), default=1024, help="detector width, pixels (default 1024)")
    p.add_argument("--height", type=int_in(16, 65536), default=None,
                   help="detector height, pixels (default: from the field's aspect, square pixels)")


def _add_detection_args(p):
    p.add_argument("--detect-mag", type=float_in(-2.0, 25.0), default=None, metavar="V",
                   help="detection limit: half the stars of this V are detected (default: mag limit + "
                        f"{DETECTION_MARGIN_MAG:g})")
    p.add_argument("--detect-sigma", type=float_in(0.0, 2.0), default=0.2, metavar="MAG",
                   help="width of the detection probability Phi((limit - V) / sigma) (default 0.2)")
    p.add_argument("--mag-noise", type=float_in(0.0, 2.0), default=0.1, help="magnitude noise, mag (default 0.1)")
    p.add_argument("--centroid-noise", type=float_in(0.0, 50.0), default=0.3, metavar="PX",
                   help="centroid noise per axis, pixels (default 0.3)")
    p.add_argument("--false-stars", type=float_in(0.0, 1000.0), default=2.0, metavar="N",
                   help="mean false stars per frame, Poisson (default 2)")
    p.add_argument("--blend", type=float_in(0.0, 100.0), default=2.0, metavar="PX",
                   help="stars closer than this merge into one centroid, pixels (default 2)")
    p.add_argument("--focal-error", type=float_in(-0.2, 0.2), default=0.0,
                   help="relative error of the focal length the solver assumes (default 0)")


def parser():
    ap = _Parser(prog="starsieve", description="Navigation star catalogs for star sensors, and the octahedral "
                                               "sky mesh that finds their stars fast.")
    ap.add_argument("--version", action="version", version=f"starsieve {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    options = "; ".join(f"{m.name}: " + ", ".join(o.name for o in m.options) for m in METHODS.values() if m.options)
    b = sub.add_parser("build", help="screen a catalog into a navigation catalog (magnitude, close pairs, "
                                     "brightest per field)")
    _add_catalog_args(b)
    _add_sensor_args(b)
    b.add_argument("--pair-policy", default="fainter-of-pair", choices=PAIR_POLICIES,
                   help="how close pairs are resolved (default fainter-of-pair)")
    b.add_argument("--method", default="mc", choices=tuple(METHODS),
                   help="how step 3 chooses the stars (default mc, the paper's Monte Carlo)")
    b.add_argument("--method-option", action="append", default=[], metavar="KEY=VALUE",
                   help=f"an option of --method, repeatable ({options})")
    b.add_argument("--pool-mag", type=float_in(-2.0, 30.0), default=None, metavar="V",
                   help="a deeper pool: stars from --mag-limit to V that mc, exact and greedy-cover take only where a "
                        "field falls short (at most the sensor's detection limit)")
    b.add_argument("--certify", action="store_true",
                   help="also prove a lower bound on the true field's stars at every attitude (report.json)")
    b.add_argument("--samples", type=positive_int, default=100_000, help="random boresights M (default 100000)")
    b.add_argument("--mag-step", type=float_in(0.0, 5.0, lo_open=True), default=0.1,
                   help="raise of the limit per check round, in (0, 5] (default 0.1)")
    b.add_argument("--out", required=True, help="output directory (catalog.csv, report.json, manifest.json)")
    b.add_argument("--report", action="store_true", help="also write report.html and its figures (needs matplotlib)")
    b.set_defaults(func=cmd_build)

    rp = sub.add_parser("report", help="the HTML design-review report of a build directory")
    rp.add_argument("dir", help="a starsieve build --out directory")
    rp.add_argument("--mesh-level", type=int_in(1, 6), default=3, metavar="1-6",
                    help="level of the mesh figures (default 3)")
    rp.add_argument("--compare", default=None, metavar="DIR",
                    help="a starsieve compare --out directory whose methods the report adds")
    rp.add_argument("--identify", default=None, metavar="DIR",
                    help="a starsieve identify --out directory whose ranking the report adds")
    rp.set_defaults(func=cmd_report)

    s = sub.add_parser("stats", help="stars-per-field statistics of a catalog file or a build directory")
    s.add_argument("catalog", help="catalog name or path (see build --catalog), or a build directory")
    _add_reader_args(s, epoch_default=None)
    s.add_argument("--fov", default=None, help="field FXxFY or a circle's diameter, deg (default: the build's, "
                                               "else 15x15)")
    s.add_argument("--mag-limit", type=float_in(-2.0, 30.0), default=None,
                   help="count only stars with V at most this (default: all)")
    s.add_argument("--min-stars", type=int_in(1, 10000), default=None,
                   help="the matcher's minimum for P(>= k) (default: the build's, else 4)")
    _add_stats_args(s)
    s.add_argument("--json", default=None, metavar="PATH", help="also write the statistics as JSON")
    s.set_defaults(func=cmd_stats)

    c = sub.add_parser("compare", help="the selection methods side by side on one catalog and sensor")
    _add_catalog_args(c)
    _add_sensor_args(c)
    c.add_argument("--methods", default=None, help=f"comma-separated subset of {','.join(METHODS)} (default all)")
    c.add_argument("--samples", type=positive_int, default=100_000, help="random boresights of mc (default 100000)")
    c.add_argument("--convergence", default="1e3,1e4,1e5,1e6,1e7",
                   help="sample counts of the mc-against-exact table ('' for none; default 1e3,...,1e7)")
    c.add_argument("--search-grid", type=float_in(0.1, 10.0), default=1.0, metavar="DEG",
                   help="boresight spacing of the worst-attitude search, deg (default 1.0)")
    c.add_argument("--search-roll-step", type=float_in(0.5, 45.0), default=7.5, metavar="DEG",
                   help="roll step of the worst-attitude search, deg (default 7.5)")
    c.add_argument("--out", required=True, help="output directory (compare.json, compare.md, size_vs_coverage.png)")
    c.set_defaults(func=cmd_compare)

    m = sub.add_parser("mesh", help="the octahedral latitude/longitude sky mesh")
    msub = m.add_subparsers(dest="mesh_command", required=True, parser_class=_Parser)
    mc = msub.add_parser("compare", help="the mesh against an RA/Dec grid, the cube, HTM and HEALPix")
    mc.add_argument("--levels", default="1-8", help="mesh levels, e.g. 1-8 or 3,4,5 (default 1-8)")
    mc.add_argument("--boresights", type=int_in(1, 10**7), default=10_000,
                    help="random fields per size (default 10000)")
    mc.add_argument("--seed", type=seed_type, default=0, help="random seed (default 0)")
    mc.add_argument("--no-healpix", action="store_true", help="leave HEALPix out even if healpy is installed")
    mc.add_argument("--json", default=None, metavar="PATH", help="also write the comparison as JSON")
    mc.set_defaults(func=cmd_mesh_compare)

    e = sub.add_parser("export", help="write a built catalog for other tools or the spacecraft")
    e.add_argument("dir", help="a starsieve build --out directory")
    e.add_argument("--format", required=True, choices=tuple(FORMATS),
                   help="; ".join(f"{f.name}: {f.help}" for f in FORMATS.values()))
    e.add_argument("--out", required=True, help="output file (c-header: PATH gives PATH.c and PATH.h)")
    e.add_argument("--level", type=int_in(1, 12), default=None,
                   help="mesh level of the image, 1-12 (default: chosen from the stars and the field)")
    e.add_argument("--pairs", action="store_true",
                   help="add the pair section (format version 2): every pair of stars up to the field's diagonal "
                        "apart, by angle, with its k-vector, for a lost-in-space matcher")
    e.add_argument("--pair-range", default=None, metavar="MIN,MAX",
                   help="angles of the pair section, deg (default: 0 to the field's diagonal)")
    e.add_argument("--caps", nargs="?", const="auto", default=None, type=_caps_level, metavar="LEVEL",
                   help="add the cell-cap section (format version 3, with the pair section): per cell of a mesh "
                        "level (3-9; default: cells about half the field's radius) the stars a field centred in "
                        "it can see, so a query is one locate and one scan")
    e.set_defaults(func=cmd_export)

    sm = sub.add_parser("simulate", help="star-sensor frames from the full source catalog, with their truth")
    sm.add_argument("source", help="a build directory (its source catalog, epoch and field) or a catalog")
    _add_reader_args(sm, epoch_default=None)
    sm.add_argument("--frames", type=int_in(1, 10**7), required=True, help="number of frames")
    _add_camera_args(sm)
    _add_detection_args(sm)
    sm.add_argument("--seed", type=seed_type, default=0, help="random seed (default 0)")
    sm.add_argument("--out", required=True, help="FRAMES.csv (frame,x,y,mag); FRAMES.truth.json goes beside it")
    sm.set_defaults(func=cmd_simulate)

    so = sub.add_parser("solve", help="identify the stars of centroid frames with a build's navigation catalog")
    so.add_argument("dir", help="a starsieve build --out directory")
    so.add_argument("--centroids", required=True, help="CSV with columns frame,x,y,mag (frame and mag optional)")
    _add_camera_args(so)
    so.add_argument("--solver", default="builtin", choices=tuple(SOLVERS), help="builtin (default), tetra3rs "
                                                                               "or cedar")
    so.add_argument("--centroid-noise", type=float_in(0.0, 50.0), default=0.3, metavar="PX",
                    help="expected centroid noise, pixels: the built-in matcher's tolerances (default 0.3)")
    so.add_argument("--engine", default="python", choices=("python", "c"),
                    help="the built-in matcher's engine: python (the reference, default) or c (the C core)")
    so.add_argument("--solver-option", action="append", default=[], metavar="SOLVER.KEY=VALUE",
                    help="an option of a solver, repeatable, e.g. tetra3rs.match_threshold=1e-7, "
                         "builtin.pattern_stars=14")
    so.add_argument("--show", type=int_in(0, 10**7), default=10, help="frames printed (default 10)")
    so.add_argument("--json", default=None, metavar="PATH", help="every frame's result as JSON")
    so.set_defaults(func=cmd_solve)

    idf = sub.add_parser("identify", help="rank catalogs by what solvers identify on simulated frames")
    _add_catalog_args(idf)
    _add_sensor_args(idf)
    _add_camera_args(idf, fov=False)
    _add_detection_args(idf)
    idf.add_argument("--frames", type=int_in(1, 10**7), default=10_000, help="frames (default 10000)")
    idf.add_argument("--methods", default="magnitude,mc,lattice,greedy-cover",
                     help=f"selection methods ranked, of {','.join(METHODS)} (default magnitude,mc,lattice,greedy-cover)")
    idf.add_argument("--solvers", default="builtin,tetra3rs", help="solvers, of builtin,tetra3rs,cedar "
                                                                  "(default builtin,tetra3rs)")
    idf.add_argument("--solver-option", action="append", default=[], metavar="SOLVER.KEY=VALUE",
                     help="an option of a solver, repeatable, e.g. tetra3rs.match_threshold=1e-7")
    idf.add_argument("--samples", type=positive_int, default=100_000, help="random boresights of mc (default 100000)")
    idf.add_argument("--build", action="append", default=[], metavar="DIR",
                     help="also rank the catalog of this build directory (repeatable; same epoch)")
    idf.add_argument("--sweep-frames", type=int_in(1, 10**7), default=1000,
                     help="frames per point of each sweep (default 1000)")
    idf.add_argument("--no-sweeps", action="store_true", help="rank at the given conditions only")
    idf.add_argument("--out", required=True, help="output directory (identify.json, identify.md, figures)")
    idf.set_defaults(func=cmd_identify)

    ce = sub.add_parser("certify", help="prove the fewest stars the true field of a build holds at any attitude "
                                        "(exit 1 if fewer than --min-stars)")
    ce.add_argument("dir", help="a starsieve build --out directory")
    ce.add_argument("--min-stars", type=int_in(1, 10000), default=None, help="stars to prove (default: the build's)")
    ce.add_argument("--cell", type=float_in(0.05, 10.0), default=1.0, metavar="DEG",
                    help="size of the first cells of boresights, deg (default 1)")
    ce.add_argument("--finest", type=float_in(0.001, 10.0), default=None, metavar="DEG",
                    help="cells short of --min-stars are cut down to this size (default cell / 16)")
    ce.add_argument("--json", default=None, metavar="PATH", help="also write the certificate as JSON")
    ce.set_defaults(func=cmd_certify)

    ci = sub.add_parser("check-image", help="validate a binary catalog image with the C reader (exit 1 if bad)")
    ci.add_argument("file", help="an image written by starsieve export --format binary")
    ci.set_defaults(func=cmd_check_image)

    i = sub.add_parser("info", help="versions and the embedded catalog's provenance")
    i.set_defaults(func=cmd_info)
    return ap


def _caps_level(text, _level=int_in(3, 9)):
    """argparse type of --caps: a mesh level 3-9, or 'auto'."""
    return "auto" if text == "auto" else _level(text)


_caps_level.__name__ = "mesh level"


def main(argv=None):
    for stream in (sys.stdout, sys.stderr):  # a path that is not valid text prints escaped, never fails a run
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        return args.func(args)
    except StarsieveError as exc:
        print(f"starsieve: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("starsieve: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print("starsieve: error: out of memory (is the input a catalog?)", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:
        print(f"starsieve: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # a bug: one line and its own exit code, never a traceback
        print(f"starsieve: internal error: {type(exc).__name__}: {exc} (please report it)", file=sys.stderr)
        return EXIT_INTERNAL
