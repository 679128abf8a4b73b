"""``starsieve compare`` (selection methods) and ``starsieve mesh compare`` (partitions)."""

from __future__ import annotations

import importlib.util
import sys

from ..errors import StarsieveError
from ..numbers import parse_float, parse_int
from ..evaluation.compare import compare_methods
from ..evaluation.mesh_compare import compare_partitions
from ..evaluation.record import input_record, sensor_record, versions
from ..io.outputs import json_bytes
from ..io.rundir import check_output_file, claim, write_file
from ..report.figures import figure_bytes, size_vs_coverage
from ..report.tables import convergence_table, methods_table, partitions_table
from ..screening.methods import METHODS
from .common import Progress, catalog_inputs, load_catalog_args, sensor_from


def _sample_counts(text):
    counts = []
    for item in filter(None, (t.strip() for t in text.split(","))):
        try:
            x = parse_float(item)
        except ValueError:
            raise StarsieveError(f"--convergence: {item!r} is not a number of boresights (e.g. 1e3,1e4)") from None
        if not (1 <= x <= 1e8) or x != int(x):
            raise StarsieveError(f"--convergence: {item!r} is not a whole number in [1, 1e8]")
        counts.append(int(x))
    return tuple(counts)


def cmd_compare(args):
    methods = tuple(m.strip() for m in args.methods.split(",")) if args.methods else tuple(METHODS)
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise StarsieveError(f"--methods: {', '.join(bad)} not among {', '.join(METHODS)}")
    conv = _sample_counts(args.convergence)
    if "equal-area" in methods and importlib.util.find_spec("healpy") is None:
        raise StarsieveError("method equal-area needs healpy: pip install 'starsieve[healpix]' (or leave it out "
                             "with --methods)")
    draw = importlib.util.find_spec("matplotlib") is not None
    if not draw:
        print("starsieve: note: matplotlib is not installed: tables only (pip install 'starsieve[report]')", file=sys.stderr)
    sensor = sensor_from(args)
    with claim(args.out, "compare", inputs=catalog_inputs(args.catalog)) as run:
        source, cat = load_catalog_args(args)
        with Progress() as progress:
            result = compare_methods(cat, sensor, methods, samples=args.samples, seed=args.seed,
                                     stats_samples=args.stats_samples, convergence_samples=conv, progress=progress,
                                     search={"grid_deg": args.search_grid, "roll_step_deg": args.search_roll_step},
                                     isolation_arcmin=args.isolation, isolation_mag=args.isolation_mag)
        result.update(versions=versions(), input=input_record(source), sensor=sensor_record(sensor))
        md = methods_table(result, sensor.min_stars).markdown()
        if "convergence" in result:
            md += "\n\n" + convergence_table(result).markdown()
        files = {"compare.json": json_bytes(result), "compare.md": (md + "\n").encode()}
        if draw:
            files["size_vs_coverage.png"] = figure_bytes(size_vs_coverage, result, sensor)
        run.commit(files)
    print(md)
    print(f"wrote {', '.join(f'{args.out}/{n}' for n in files)}")
    return 0


def _levels(text):
    try:
        if "-" in text:
            lo, hi = (parse_int(x) for x in text.split("-"))
            levels = list(range(lo, hi + 1))
        else:
            levels = [parse_int(x) for x in text.split(",")]
    except ValueError:
        raise StarsieveError(f"--levels = {text!r} is not a range like 1-8 or a list like 3,4,5") from None
    if not levels or min(levels) < 1 or max(levels) > 10:
        raise StarsieveError(f"--levels = {text!r}: levels must lie in 1..10")
    return levels


def cmd_mesh_compare(args):
    if args.json:
        check_output_file(args.json, "--json")
    levels = _levels(args.levels)
    with Progress() as progress:
        result = compare_partitions(levels=levels, boresights=args.boresights, seed=args.seed,
                                    with_healpix=False if args.no_healpix else None, progress=progress)
    result["versions"] = versions()
    for field in ("8x8", "15x15"):
        print(partitions_table(result, field).markdown())
        print()
    for c in result["claims"]:
        print(f"{'holds' if c['holds'] else 'does not hold'}: {c['claim']} ({c['evidence']})")
    if not result["parameters"]["healpix"]:
        print("starsieve: note: healpy is not installed or left out; HEALPix not compared (pip install healpy)", file=sys.stderr)
    if args.json:
        write_file(args.json, json_bytes(result))
    return 0
