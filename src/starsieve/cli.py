"""Command line: ``starsieve build|report|compare|stats|export|check-image|mesh compare|info``.

Errors a user can cause print one line to stderr and exit with status 2;
no output file is written by a run that fails.
"""

from __future__ import annotations

import argparse
import contextlib
import sys

from . import __version__
from .errors import StarsieveError

__all__ = ["main"]


def _sensor_from(args):
    from .sensor import Sensor, parse_fov

    fx, fy, shape = parse_fov(args.fov)
    return Sensor(fov_x_deg=fx, fov_y_deg=fy, shape=shape, mag_limit=args.mag_limit, min_sep_deg=args.min_sep,
                  stars_per_fov=args.stars_per_fov, min_stars=args.min_stars)


@contextlib.contextmanager
def _progress(total, desc):
    """A progress bar on stderr when it is a terminal; otherwise silent."""
    if not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit="", leave=False, file=sys.stderr, dynamic_ncols=True) as bar:
        yield bar.update


def _load(args):
    from .epoch import propagate
    from .readers import load_catalog
    from .readers.csvfile import parse_column_mapping

    cat = load_catalog(args.catalog, columns=parse_column_mapping(args.columns), ra_unit=args.ra_unit)
    return cat, propagate(cat, args.epoch)


def _boresight(text):
    try:
        ra, dec = (float(x) for x in text.split(","))
    except ValueError:
        raise StarsieveError(f"boresight = {text!r} is not RA,DEC in degrees (e.g. 123.4,-41.9)") from None
    if not (0 <= ra < 360 and -90 <= dec <= 90):
        raise StarsieveError(f"boresight = {text!r} is outside RA [0, 360), Dec [-90, 90]")
    return ra, dec


def _run_build(args, quiet=False):
    """Screen and report as ``args`` say: (result, source catalog, report dict, catalog CSV bytes)."""
    from .outputs import catalog_csv_bytes, sha256_bytes
    from .pipeline import screen
    from .report import build_report

    sensor = _sensor_from(args)
    boresight = _boresight(args.boresight)
    if args.samples < 1 or args.stats_samples < 1:
        raise StarsieveError("--samples and --stats-samples must be positive")
    source, cat = _load(args)
    if not quiet:
        for note in cat.notes:
            print(f"note: {note['message']}", file=sys.stderr)
    with _progress(args.samples, "boresights") as tick:
        result = screen(cat, sensor, samples=args.samples, seed=args.seed, pair_policy=args.pair_policy,
                        mag_step=args.mag_step, progress=tick, method=args.method)
    params = {"catalog": args.catalog or "embedded", "method": args.method, "fov": args.fov,
              "mag_limit": args.mag_limit,
              "min_sep_deg": args.min_sep, "pair_policy": args.pair_policy, "stars_per_fov": args.stars_per_fov,
              "min_stars": args.min_stars, "samples": args.samples, "seed": args.seed, "epoch_yr": args.epoch,
              "mag_step": args.mag_step}
    if args.columns or args.ra_unit != "deg":
        params.update(columns=args.columns, ra_unit=args.ra_unit)
    with _progress(len(result.steps), "statistics") as tick:
        report = build_report(result, source, params, args.stats_samples, boresight, progress=tick)
    csv = catalog_csv_bytes(result.catalog)
    report["outputs"] = {"catalog.csv": {"stars": len(result.catalog), "sha256": sha256_bytes(csv),
                                         "epoch_yr": result.catalog.epoch_yr}}
    return result, source, report, csv


def cmd_build(args):
    from .outputs import json_bytes, write_files
    from .tables import table1, table2

    result, _, report, csv = _run_build(args)
    sensor = result.sensor
    boresight = tuple(report["parameters"]["boresight_deg"])
    write_files(args.out, {"catalog.csv": csv, "report.json": json_bytes(report)})
    paper = sensor.fov_label() == "15x15" and sensor.stars_per_fov == 15 and abs(sensor.mag_limit - 5.6) < 1e-9 \
        and sensor.min_sep_deg == 1.0
    for r in result.rounds:
        print(f"round {r['round']}: V <= {r['mag_limit']:.2f}: stars {' -> '.join(map(str, r['stars']))}; "
              f"fewest in a sampled field {r['fewest_in_sampled_field']} (need {sensor.min_stars})")
    print()
    print(table1(report["steps"], paper=paper))
    print()
    print(table2(report["steps"], boresight, paper=paper and boresight == (123.4, -41.9)))
    rect = report["steps"][-1]["fov"]["rectangle"]
    print(f"\ntrue {sensor.fov_label()} field at random roll: {rect['min']}-{rect['max']} stars, "
          f"P(>= {sensor.min_stars}) = {100 * rect['p_at_least_min_stars']:.3f}%")
    print(f"wrote {args.out}/catalog.csv ({len(result.catalog)} stars) and {args.out}/report.json")
    if args.report:
        from .html_report import write_report

        page = write_report(result, report, args.out)
        print(f"wrote {page} and its figures")
    return 0


def _args_from_report(params):
    """The build arguments a report.json records (for re-running it)."""
    try:
        return argparse.Namespace(
            catalog=None if params["catalog"] == "embedded" else params["catalog"], fov=params["fov"],
            mag_limit=params["mag_limit"], min_sep=params["min_sep_deg"], pair_policy=params["pair_policy"],
            stars_per_fov=params["stars_per_fov"], min_stars=params["min_stars"], samples=params["samples"],
            seed=params["seed"], epoch=params["epoch_yr"], mag_step=params["mag_step"],
            stats_samples=params["stats_samples"], boresight="{},{}".format(*params["boresight_deg"]),
            columns=params.get("columns"), ra_unit=params.get("ra_unit", "deg"), method=params.get("method", "mc"))
    except (KeyError, TypeError, IndexError) as exc:
        raise StarsieveError(f"report.json: parameters incomplete ({type(exc).__name__}: {exc})") from None


def cmd_report(args):
    import json
    from pathlib import Path

    from .html_report import write_report

    d = Path(args.dir)
    rep_path = d / "report.json"
    if not rep_path.is_file():
        raise StarsieveError(f"{rep_path}: not found (make it with: starsieve build --out {args.dir})")
    try:
        recorded = json.loads(rep_path.read_text())
        params = recorded["parameters"]
        want = recorded["outputs"]["catalog.csv"]["sha256"]
    except (ValueError, KeyError, TypeError) as exc:
        raise StarsieveError(f"{rep_path}: not a starsieve build report ({type(exc).__name__}: {exc})") from None
    # the run is reproducible: redo it from the recorded parameters and check it is the same
    result, _, report, _ = _run_build(_args_from_report(params), quiet=True)
    got = report["outputs"]["catalog.csv"]["sha256"]
    if got != want:
        raise StarsieveError(f"{rep_path}: re-running its parameters gives a different catalog (sha256 {got[:12]} "
                             f"instead of {want[:12]}); the input catalog or starsieve changed")
    page = write_report(result, report, d, mesh_level=args.mesh_level)
    from .html_report import FIGURES

    print(f"wrote {page} and {len(FIGURES)} figures in {d / 'figures'}")
    return 0


def cmd_compare(args):
    from pathlib import Path

    from .compare import compare_methods, convergence_table, markdown_table, size_vs_coverage_figure
    from .methods import METHODS
    from .outputs import json_bytes, write_files
    from .report import input_record, sensor_record, versions

    methods = tuple(m.strip() for m in args.methods.split(",")) if args.methods else METHODS
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise StarsieveError(f"--methods: {', '.join(bad)} not among {', '.join(METHODS)}")
    if args.samples < 1 or args.stats_samples < 1:
        raise StarsieveError("--samples and --stats-samples must be positive")
    sensor = _sensor_from(args)
    source, cat = _load(args)
    conv = tuple(int(float(x)) for x in args.convergence.split(",")) if args.convergence else ()
    with _progress(1, "methods"):
        result = compare_methods(cat, sensor, methods, samples=args.samples, seed=args.seed,
                                 stats_samples=args.stats_samples, convergence_samples=conv)
    result.update(versions=versions(), input=input_record(source), sensor=sensor_record(sensor))
    table = markdown_table(result, sensor.min_stars)
    print(table)
    md = table
    if "convergence" in result:
        print()
        print(convergence_table(result))
        md += "\n\n" + convergence_table(result)
    files = {"compare.json": json_bytes(result), "compare.md": (md + "\n").encode()}
    try:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            png = size_vs_coverage_figure(result, sensor, Path(tmp) / "size_vs_coverage.png")
            files["size_vs_coverage.png"] = Path(png).read_bytes()
    except StarsieveError as exc:  # no matplotlib: tables only
        print(f"note: {exc}", file=sys.stderr)
    write_files(args.out, files)
    print(f"wrote {', '.join(f'{args.out}/{n}' for n in files)}")
    return 0


def cmd_stats(args):
    from .outputs import json_bytes, write_files
    from .report import catalog_statistics, input_record, sensor_record, stats_boresights, versions
    from .tables import table1, table2

    sensor = _sensor_from(args)
    boresight = _boresight(args.boresight)
    source, cat = _load(args)
    ra, dec, roll = stats_boresights(args.seed, args.stats_samples)
    s = catalog_statistics(cat, sensor, ra, dec, roll, boresight)
    step = {"name": "catalog", **s}
    print(table1([step], paper=False))
    print()
    print(table2([step], boresight, paper=False))
    for shape in ("inscribed", "rectangle"):
        f = s["fov"][shape]
        print(f"{shape}: {f['min']}-{f['max']} stars, mode {f['mode']}, mean {f['mean']:.1f}, "
              f"P(>= {sensor.min_stars}) = {100 * f['p_at_least_min_stars']:.3f}%")
    pdb = s["pair_database"]
    print(f"pair database (pairs closer than {pdb['radius_deg']:.4f} deg): {pdb['entries']} entries, "
          f"{pdb['bytes']} bytes")
    if args.json:
        report = {"parameters": {"catalog": args.catalog, "seed": args.seed, "stats_samples": args.stats_samples,
                                 "epoch_yr": args.epoch, "boresight_deg": list(boresight)},
                  "versions": versions(), "input": input_record(source), "sensor": sensor_record(sensor), **s}
        from pathlib import Path

        p = Path(args.json)
        write_files(p.parent if str(p.parent) else ".", {p.name: json_bytes(report)})
    return 0


def cmd_info(args):
    from .readers.embedded import embedded_provenance
    from .report import versions

    for k, v in versions().items():
        print(f"{k:<10} {v}")
    prov = embedded_provenance()
    print("\nembedded catalog:")
    for k in ("description", "stars", "epoch_yr", "frame", "selection", "source_file", "source_sha256",
              "source_uncompressed_md5", "sha256", "generator", "licence"):
        print(f"  {k:<24} {prov[k]}")
    for note in prov.get("notes", ()):
        print(f"  note: {note['message']}")
    return 0


def _levels(text):
    try:
        if "-" in text:
            lo, hi = (int(x) for x in text.split("-"))
            levels = list(range(lo, hi + 1))
        else:
            levels = [int(x) for x in text.split(",")]
    except ValueError:
        raise StarsieveError(f"levels = {text!r} is not a range like 1-8 or a list like 3,4,5") from None
    if not levels or min(levels) < 1 or max(levels) > 10:
        raise StarsieveError(f"levels = {text!r}: levels must lie in 1..10")
    return levels


def cmd_mesh_compare(args):
    from .mesh_compare import compare_partitions, markdown_table
    from .outputs import json_bytes, write_files
    from .report import versions

    if args.boresights < 1:
        raise StarsieveError(f"--boresights = {args.boresights} must be positive")
    result = compare_partitions(levels=_levels(args.levels), boresights=args.boresights, seed=args.seed,
                                with_healpix=False if args.no_healpix else None)
    result["versions"] = versions()
    for field in ("8x8", "15x15"):
        print(markdown_table(result, field))
        print()
    for c in result["claims"]:
        print(f"{'holds' if c['holds'] else 'does not hold'}: {c['claim']} ({c['evidence']})")
    if not result["parameters"]["healpix"]:
        print("note: healpy is not installed; HEALPix left out (pip install healpy)", file=sys.stderr)
    if args.json:
        from pathlib import Path

        p = Path(args.json)
        write_files(p.parent if str(p.parent) else ".", {p.name: json_bytes(result)})
    return 0


def _build_dir(path):
    """(catalog, sensor, provenance) of a ``starsieve build --out`` directory."""
    import json
    from pathlib import Path

    from .readers.csvfile import read_csv
    from .sensor import Sensor

    d = Path(path)
    cat_path, rep_path = d / "catalog.csv", d / "report.json"
    for p in (cat_path, rep_path):
        if not p.is_file():
            raise StarsieveError(f"{p}: not found (make it with: starsieve build --out {path})")
    try:
        rep = json.loads(rep_path.read_text())
        sen, inp = rep["sensor"], rep["input"]
        epoch = rep["outputs"]["catalog.csv"]["epoch_yr"]
        sensor = Sensor(fov_x_deg=sen["fov_x_deg"], fov_y_deg=sen["fov_y_deg"], shape=sen["shape"],
                        mag_limit=sen["mag_limit"], min_sep_deg=sen["min_sep_deg"],
                        stars_per_fov=sen["stars_per_fov"], min_stars=sen["min_stars"])
    except (ValueError, KeyError, TypeError) as exc:
        raise StarsieveError(f"{rep_path}: not a starsieve build report ({type(exc).__name__}: {exc})") from None
    cat = read_csv(cat_path, epoch_yr=epoch)
    name = str(rep.get("parameters", {}).get("catalog", ""))
    return cat, sensor, {"source": inp.get("source", ""), "sha256": inp.get("sha256", ""), "name": name}


def cmd_export(args):
    from pathlib import Path

    from .export.formats import export_files
    from .export.image import HEADER_SIZE
    from .mesh import MAX_LEVEL, auto_level
    from .outputs import write_files

    cat, sensor, prov = _build_dir(args.dir)
    level = args.level or auto_level(len(cat), sensor.circumscribed_radius_deg)
    if not 1 <= level <= min(MAX_LEVEL, 12):
        raise StarsieveError(f"--level = {level} is out of range [1, 12]")
    out = Path(args.out)
    name = out.name if args.format != "c-header" else out.name.removesuffix(".c").removesuffix(".h")
    files = export_files(args.format, cat, sensor, prov, name, level)
    write_files(out.parent if str(out.parent) else ".", files)
    for fname, data in files.items():
        print(f"wrote {out.parent / fname} ({len(data)} bytes)")
    if args.format in ("binary", "c-header"):
        n = max(len(cat), 1)
        size = len(files.get(name, b"")) or len(next(iter(files.values())))
        print(f"image: {len(cat)} stars, mesh level {level} ({8 * 4 ** (level - 1)} cells), "
              f"16-byte records + 8-byte ids; {(size - HEADER_SIZE - 4) / n:.2f} bytes per star with the cell "
              f"table" if args.format == "binary" else f"image: {len(cat)} stars, mesh level {level}")
    return 0


def cmd_check_image(args):
    from pathlib import Path

    from .export.image import check_image

    p = Path(args.file)
    if not p.is_file():
        raise StarsieveError(f"{p}: not found")
    data = p.read_bytes()
    status, message, h = check_image(data)
    if status != 0:
        print(f"{p}: bad image: {message} (status {status})")
        return 1
    print(f"{p}: good image, {h['size']} bytes, CRC-32 ok")
    print(f"  stars {h['stars']}, mesh level {h['level']} ({h['cells']} cells), epoch {h['epoch_yr']:.2f}")
    print(f"  sensor {h['fov_x_deg']:g}x{h['fov_y_deg']:g} deg (radius {h['radius_deg']:.4f}), "
          f"V <= {h['mag_limit']:.2f}, min sep {h['min_sep_deg']:g} deg, N_B {h['stars_per_fov']}, "
          f"min stars {h['min_stars']}")
    print(f"  source {h['source_name'] or '-'}, sha256 {h['source_sha256'].hex()}")
    return 0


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
    from .methods import METHODS
    from .steps import PAIR_POLICIES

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

    from .export.formats import FORMATS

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
