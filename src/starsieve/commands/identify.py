"""``starsieve simulate``, ``solve`` and ``identify``."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from ..errors import StarsieveError
from ..evaluation.rank import rank_catalogs
from ..evaluation.record import input_record, sensor_record, versions
from ..identify.camera import Camera
from ..identify.frames import frames_csv_bytes, read_centroids, read_truth, truth_json_bytes, truth_path
from ..identify.score import score
from ..identify.simulate import Detection, simulate_frames
from ..identify.solvers import SOLVERS, Solver, parse_solver_options
from ..io.outputs import json_bytes
from ..io.rundir import check_output_file, claim, open_run, write_file, write_files
from ..report.figures import figure_bytes, identify_figures
from ..report.tables import ranking_table, sweeps_table
from ..screening.methods import METHODS
from ..sensor import Sensor, parse_fov
from .common import Progress, load_catalog_args, sensor_from


def _detection(args, sensor):
    return Detection(detect_mag=args.detect_mag if args.detect_mag is not None else sensor.detect_mag,
                     detect_sigma=args.detect_sigma, mag_noise=args.mag_noise,
                     centroid_noise_px=args.centroid_noise, false_stars=args.false_stars, blend_px=args.blend,
                     focal_error=args.focal_error)


def _camera(fov, width, height, base=None):
    if fov:
        fx, fy, _ = parse_fov(fov)
    else:
        fx, fy = (base.fov_x_deg, base.fov_y_deg) if base else (15.0, 15.0)
    return Camera.for_field(fx, fy, width, height)


def _source(args):
    """(truth sky at the epoch, sensor the frames are for, provenance) of a build directory or a catalog."""
    given = args.columns or args.source_epoch is not None or args.ra_unit != "deg" or args.epoch is not None
    if Path(args.source).is_dir():
        if given:
            raise StarsieveError("--columns, --ra-unit, --source-epoch and --epoch do not apply to a build "
                                 "directory: its source and epoch are the build's")
        build = open_run(args.source, "build")
        sky = build.source_catalog()
        return sky, build.sensor, {"source": build.report["input"]["source"],
                                   "source_sha256": build.report["input"]["sha256"], "build": str(args.source)}
    args.catalog = args.source
    if args.epoch is None:
        args.epoch = 2000.0
    source, sky = load_catalog_args(args)
    return sky, Sensor(), {"source": source.source, "source_sha256": source.source_sha256}


def cmd_simulate(args):
    out = check_output_file(args.out, inputs=[args.source])
    check_output_file(truth_path(out), inputs=[args.source])
    sky, sensor, prov = _source(args)
    camera = _camera(args.fov, args.width, args.height, sensor)
    det = _detection(args, sensor)
    with Progress() as progress:
        frames = simulate_frames(sky, camera, det, args.frames, seed=args.seed, provenance=prov, progress=progress)
    data = frames_csv_bytes(frames)
    write_files(out.parent if str(out.parent) else ".", {out.name: data,
                                                         truth_path(out).name: truth_json_bytes(frames, data)})
    n = frames.offsets[-1]
    print(f"wrote {out} ({len(frames)} frames, {n} centroids, {n / len(frames):.1f} per frame) and "
          f"{truth_path(out)}")
    print(f"truth sky: {prov['source']} to V {det.faintest_mag:.2f} ({frames.provenance['truth_stars']} stars); "
          f"detection limit V {det.detect_mag:g}; camera {camera.fov_x_deg:g} x {camera.fov_y_deg:.4g} deg on "
          f"{camera.width_px} x {camera.height_px} px")
    return 0


def cmd_solve(args):
    if args.json:
        check_output_file(args.json, "--json", inputs=[args.dir, args.centroids, truth_path(Path(args.centroids))])
    build = open_run(args.dir, "build")
    cent = read_centroids(args.centroids)
    truth = read_truth(args.centroids, cent)
    if truth is not None:  # every frame of the truth, those the CSV has no row of too
        cent = truth
    camera = _camera(args.fov, args.width, args.height, build.sensor)
    if truth is not None and truth.camera.record() != camera.record():
        print(f"starsieve: note: the frames were simulated with camera {truth.camera.record()}; solving with "
              f"{camera.record()}", file=sys.stderr)

    opts = {"centroid_noise_px": args.centroid_noise} if args.solver == "builtin" else {}
    opts.update(parse_solver_options(args.solver_option, running=[args.solver]).get(args.solver, {}))
    solver = Solver(build.catalog, camera, args.solver, engine=args.engine, **opts)
    with Progress() as progress:
        results = solver.solve_frames(cent, progress)
    frames = []
    for k, r in zip(cent.numbers.tolist(), results):
        f = {"frame": k, "solved": r["solved"], "ms": round(r["seconds"] * 1e3, 4), "matches": r["matches"]}
        if r["solved"]:
            f.update(ra_deg=round(r["ra_deg"], 6), dec_deg=round(r["dec_deg"], 6), roll_deg=round(r["roll_deg"], 6))
        else:
            f["reason"] = r["reason"]
        f["ids"] = [int(i) for i in r["ids"]]
        frames.append(f)
    solved = sum(f["solved"] for f in frames)
    for f in frames[:args.show]:
        where = (f"RA {f['ra_deg']:.4f} Dec {f['dec_deg']:+.4f} roll {f['roll_deg']:.3f}, {f['matches']} stars"
                 if f["solved"] else f"not solved: {f['reason']}")
        print(f"frame {f['frame']}: {where} ({f['ms']:.3f} ms)")
    if len(frames) > args.show:
        print(f"... {len(frames) - args.show} more frames" + (f" (all in {args.json})" if args.json else
                                                               " (--json PATH writes them all)"))
    print(f"{args.solver}: {solved} of {len(frames)} frames solved; catalog {len(build.catalog)} stars, "
          f"database {solver.database_bytes} bytes")
    doc = {"solver": args.solver, "camera": camera.record(), "catalog_stars": len(build.catalog),
           "database_bytes": solver.database_bytes, "frames": frames}
    if truth is not None:
        sc = score(truth, results, build.catalog.id)
        doc["score"] = sc
        print(f"against {Path(args.centroids).name.removesuffix('.csv')}.truth.json: available "
              f"{100 * sc['availability']:.2f}%, false identifications {sc['false']}, unsolved {sc['unsolved']}, "
              f"median {sc['ms_per_frame']['median']} ms")
    if args.json:
        write_file(args.json, json_bytes(doc))
    return 0


def cmd_identify(args):
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
    for flag, given, names in (("--methods", methods, METHODS), ("--solvers", solvers, SOLVERS)):
        if not given:
            raise StarsieveError(f"{flag} = {getattr(args, flag[2:])!r} names none of {', '.join(names)}")
    bad = [m for m in methods if m not in METHODS]
    if bad:
        raise StarsieveError(f"--methods: {', '.join(bad)} not among {', '.join(METHODS)}")
    for s in solvers:
        if s not in SOLVERS:
            raise StarsieveError(f"--solvers: {s} is not one of {', '.join(SOLVERS)}")
        if SOLVERS[s].module and importlib.util.find_spec(SOLVERS[s].module) is None:
            raise StarsieveError(f"--solvers: {s} is not installed: {SOLVERS[s].install}")
    solver_options = parse_solver_options(args.solver_option, running=solvers)
    draw = importlib.util.find_spec("matplotlib") is not None
    sensor = sensor_from(args)
    camera = _camera(args.fov, args.width, args.height, sensor)
    det = _detection(args, sensor)

    builds = [(Path(d).name, open_run(d, "build")) for d in args.build]
    with claim(args.out, "identify", inputs=[args.catalog, *args.build]) as run:
        source, sky = load_catalog_args(args)
        extra = []
        for name, b in builds:
            if abs(b.catalog.epoch_yr - sky.epoch_yr) > 1e-9:
                raise StarsieveError(f"--build {name}: its catalog is at epoch {b.catalog.epoch_yr:g}, the frames at "
                                     f"{sky.epoch_yr:g}; give --epoch {b.catalog.epoch_yr:g}")
            extra.append((f"{name} ({b.report['parameters']['method']})", b.catalog))
        with Progress() as progress:
            result = rank_catalogs(sky, sensor, camera, det, methods, solvers, args.frames, args.seed, args.samples,
                                   sweeps=not args.no_sweeps, sweep_frames=args.sweep_frames, progress=progress,
                                   isolation_arcmin=args.isolation, isolation_mag=args.isolation_mag,
                                   solver_options=solver_options, extra_catalogs=extra)
        result.update(versions=versions(), input=input_record(source), sensor=sensor_record(sensor))
        md = ranking_table(result).markdown()
        if result.get("sweeps"):
            md += "\n\nAvailability across conditions (" + str(args.sweep_frames) + " frames a point):\n\n" + \
                sweeps_table(result)
        files = {"identify.json": json_bytes(result), "identify.md": (md + "\n").encode()}
        if draw:
            for name, draw_fn in identify_figures().items():
                files[name] = figure_bytes(draw_fn, result)
        run.commit(files)
    print(md)
    print(f"wrote {', '.join(f'{args.out}/{n}' for n in files)}")
    return 0
