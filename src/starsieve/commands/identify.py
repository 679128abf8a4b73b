"""``starsieve identify``: catalogs ranked by what the solvers identify on simulated frames or images."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import StarsieveError
from ..evaluation.rank import rank_catalogs
from ..evaluation.record import input_record, sensor_record, versions
from ..identify.solvers import SOLVERS, parse_solver_options
from ..io.outputs import json_bytes
from ..io.rundir import claim, open_run
from ..report.figures import figure_bytes, identify_figures
from ..report.tables import ranking_table, sweeps_table
from ..screening.close_pair_rule import camera_detector
from ..screening.methods import METHODS
from .cameras import detection_of, image_model_of, taken_with
from .common import Progress, catalog_inputs, load_catalog_args, sensor_from

__all__ = ["cmd_identify"]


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
    camera = taken_with(args, sensor, camera_fov=False)  # its field is the sensor's, unless a camera file says
    if args.camera:  # the close pairs this camera cannot tell apart
        sensor = sensor_from(args, rule=camera_detector(camera))
    det = detection_of(args)

    builds = [(Path(d).name, open_run(d, "build")) for d in args.build]
    with claim(args.out, "identify", inputs=[*catalog_inputs(args.catalog), *args.build, args.camera]) as run:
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
                                   solver_options=solver_options, extra_catalogs=extra,
                                   image_model=image_model_of(args, camera if args.camera else None)
                                   if args.images else None)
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
