"""``starsieve build``, ``report``, ``stats`` and ``info``."""

from __future__ import annotations

import argparse
import sys

from ..errors import StarsieveError
from .common import parse_boresight, load_catalog_args, progress_bar, sensor_from


def _run_build(args, quiet=False):
    """Screen and report as ``args`` say: (result, source catalog, report dict, catalog CSV bytes)."""
    from ..io.outputs import catalog_csv_bytes, sha256_bytes
    from ..screening.pipeline import screen
    from ..evaluation.record import build_report

    sensor = sensor_from(args)
    boresight = parse_boresight(args.boresight)
    if args.samples < 1 or args.stats_samples < 1:
        raise StarsieveError("--samples and --stats-samples must be positive")
    source, cat = load_catalog_args(args)
    if not quiet:
        for note in cat.notes:
            print(f"note: {note['message']}", file=sys.stderr)
    with progress_bar(args.samples, "boresights") as tick:
        result = screen(cat, sensor, samples=args.samples, seed=args.seed, pair_policy=args.pair_policy,
                        mag_step=args.mag_step, progress=tick, method=args.method)
    params = {"catalog": args.catalog or "embedded", "method": args.method, "fov": args.fov,
              "mag_limit": args.mag_limit,
              "min_sep_deg": args.min_sep, "pair_policy": args.pair_policy, "stars_per_fov": args.stars_per_fov,
              "min_stars": args.min_stars, "samples": args.samples, "seed": args.seed, "epoch_yr": args.epoch,
              "mag_step": args.mag_step}
    if args.columns or args.ra_unit != "deg":
        params.update(columns=args.columns, ra_unit=args.ra_unit)
    with progress_bar(len(result.steps), "statistics") as tick:
        report = build_report(result, source, params, args.stats_samples, boresight, progress=tick)
    csv = catalog_csv_bytes(result.catalog)
    report["outputs"] = {"catalog.csv": {"stars": len(result.catalog), "sha256": sha256_bytes(csv),
                                         "epoch_yr": result.catalog.epoch_yr}}
    return result, source, report, csv


def cmd_build(args):
    from ..io.outputs import json_bytes, write_files
    from ..report.tables import table1, table2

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
        from ..report.page import write_report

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

    from ..report.page import write_report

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
    from ..report.page import FIGURES

    print(f"wrote {page} and {len(FIGURES)} figures in {d / 'figures'}")
    return 0


def cmd_stats(args):
    from ..io.outputs import json_bytes, write_files
    from ..evaluation.record import catalog_statistics, input_record, sensor_record, stats_boresights, versions
    from ..report.tables import table1, table2

    sensor = sensor_from(args)
    boresight = parse_boresight(args.boresight)
    source, cat = load_catalog_args(args)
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
    from ..io.readers.embedded import embedded_provenance
    from ..evaluation.record import versions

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
