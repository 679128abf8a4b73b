"""``starsieve compare`` (selection methods) and ``starsieve mesh compare`` (partitions)."""

from __future__ import annotations

import sys

from ..errors import StarsieveError
from .common import load_catalog_args, progress_bar, sensor_from


def cmd_compare(args):
    from pathlib import Path

    from ..evaluation.compare import compare_methods, convergence_table, markdown_table, size_vs_coverage_figure
    from ..screening.methods import METHODS
    from ..io.outputs import json_bytes, write_files
    from ..evaluation.record import input_record, sensor_record, versions

    methods = tuple(m.strip() for m in args.methods.split(",")) if args.methods else METHODS
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise StarsieveError(f"--methods: {', '.join(bad)} not among {', '.join(METHODS)}")
    if args.samples < 1 or args.stats_samples < 1:
        raise StarsieveError("--samples and --stats-samples must be positive")
    sensor = sensor_from(args)
    source, cat = load_catalog_args(args)
    conv = tuple(int(float(x)) for x in args.convergence.split(",")) if args.convergence else ()
    with progress_bar(1, "methods"):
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
    from ..sky.mesh_compare import compare_partitions, markdown_table
    from ..io.outputs import json_bytes, write_files
    from ..evaluation.record import versions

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
