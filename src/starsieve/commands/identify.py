"""``starsieve simulate``, ``solve`` and ``identify``."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np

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
from ..images.camera import band_magnitudes, read_camera
from ..images.read import MAX_PIXELS, image_files, read_image
from ..images.render import ImageModel, image_file_bytes, render_frames, truth_record
from .common import Progress, catalog_inputs, load_catalog_args, require, sensor_from, source_inputs
from .images import centroids_of_images, finder_from, parse_fov_error


def _camera_setup(args, sky, prov=None):
    """(sky, Camera, model): the sky in the band the frames are seen in, once: --camera's (then its pinhole
    Camera and its model), else the band of the camera the build was made for (``prov["build_camera"]``),
    else V; ``prov`` records the colour term used."""
    model = read_camera(args.camera) if getattr(args, "camera", None) else None
    built = (prov or {}).pop("build_camera", None)
    if model is not None:
        color, mean_bv = model.color_term, model.band.get("mean_bv", 0.0)
    elif built:
        color, mean_bv = built["color_term"], built["mean_bv"]
    else:
        return sky, None, None
    if prov is not None:
        prov["band_color_term"] = color
    sky = sky.replace(vmag=band_magnitudes(sky.vmag, sky.bv, color, mean_bv))
    return sky, (model.pinhole if model is not None else None), model


def _detection(args, sensor, model=None):
    if model is not None:  # the camera's own: its limit, the width of its fall, its centroid noise
        return Detection(detect_mag=model.detection_limit_mag, detect_sigma=min(model.detection_width_mag, 2.0),
                         mag_noise=args.mag_noise, centroid_noise_px=model.centroid_noise_px,
                         false_stars=args.false_stars, blend_px=args.blend, focal_error=args.focal_error)
    return Detection(detect_mag=args.detect_mag if args.detect_mag is not None else sensor.detect_mag,
                     detect_sigma=args.detect_sigma, mag_noise=args.mag_noise,
                     centroid_noise_px=args.centroid_noise, false_stars=args.false_stars, blend_px=args.blend,
                     focal_error=args.focal_error)


def _camera(fov, width, height, base=None):
    if fov:
        fx, fy, shape = parse_fov(fov)
        if shape == "circle":
            raise StarsieveError(f"--fov = {fov!r}: a camera's field is a rectangle, FXxFY (or F across)")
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
        prov = {"source": build.report["input"]["source"], "source_sha256": build.report["input"]["sha256"],
                "build": str(args.source)}
        cam = build.report["parameters"].get("camera")
        if cam:  # built for a camera's band: _camera_setup shows the sky as that camera sees it
            prov["build_camera"] = cam
        return sky, build.sensor, prov
    args.catalog = args.source
    if args.epoch is None:
        args.epoch = 2000.0
    source, sky = load_catalog_args(args)
    return sky, Sensor(), {"source": source.source, "source_sha256": source.source_sha256}


def _source_inputs(args):
    """The files simulate reads: the catalog (a build's own source catalog too) and the camera."""
    files = [args.source, *([args.camera] if args.camera else [])]
    if Path(args.source).is_dir():
        return files + source_inputs(args.source)
    return files + (catalog_inputs(args.source) if args.source != "embedded" else [])


class _LazyImages(dict):
    """The files of a simulated image run, rendered one at a time as the commit writes them (a run of
    thousands of images is never held whole): names known up front, bytes made on first access, in
    order; truth.json last, once every frame is drawn."""

    def __init__(self, frames, names, fmt, head):
        super().__init__({n: None for n in [*names, "truth.json"]})
        self._frames, self._fmt, self._head, self._truth = frames, fmt, head, []

    def __getitem__(self, name):
        if name == "truth.json":
            for _ in self._frames:  # the commit writes in name order: every frame is drawn by now
                raise RuntimeError("truth.json asked for before its images")
            return json_bytes({**self._head, "frames": self._truth})
        fr = next(self._frames)
        self._truth.append(truth_record(fr, name))
        return image_file_bytes(fr.pixels, self._fmt)


def _image_model(args):
    require("sep", "images", "finding stars")
    return ImageModel(psf_sigma_px=args.psf_sigma, zero_point_e=args.zero_point, sky_e=args.sky,
                      read_noise_e=args.read_noise, hot_pixels=args.hot_pixels, cosmic_rays=args.cosmic_rays,
                      k1=args.k1, focal_error=args.focal_error, color_term=args.color_term)


def _simulate_images(args, sky, sensor, prov, cam=None, cam_model=None):
    require("tifffile" if args.image_format == "tiff" else "astropy", "images", "writing images")
    camera = cam or _camera(args.fov, args.width, args.height, sensor)
    if camera.width_px * camera.height_px > MAX_PIXELS:
        raise StarsieveError(f"--width x --height: {camera.width_px} x {camera.height_px} pixels is more than the "
                             f"{MAX_PIXELS / 2 ** 20:.0f} megapixels an image may have")
    model = _image_model(args)
    if cam_model is not None:  # the camera's lens (its sky is already in its band)
        model = dataclasses.replace(model, k1=cam_model.k1)
    names = [f"frame_{k:06d}.{'tif' if args.image_format == 'tiff' else 'fits'}" for k in range(args.frames)]
    head = {"format": "starsieve image truth", "version": 1, "camera": camera.record(), "model": model.record(),
            "seed": int(args.seed), **prov}
    with claim(args.images_out, "images", inputs=_source_inputs(args)) as run, Progress() as progress:
        frames = render_frames(sky, camera, model, args.frames, seed=args.seed, progress=progress)
        run.commit(_LazyImages(frames, names, args.image_format, head))
    print(f"wrote {args.images_out}: {args.frames} {args.image_format.upper()} images of {camera.width_px} x "
          f"{camera.height_px} px and truth.json (camera {camera.fov_x_deg:g} x {camera.fov_y_deg:.4g} deg, PSF "
          f"sigma {model.psf_sigma_px:g} px, focal error {model.focal_error:+g}, k1 {model.k1:+g})")
    return 0


def cmd_simulate(args):
    if (args.out is None) == (args.images_out is None):
        raise StarsieveError("give one of --out FRAMES.csv (centroids) or --images OUTDIR (images)")
    if args.camera and (args.fov or args.width != 1024 or args.height is not None or args.detect_mag is not None):
        raise StarsieveError("--fov, --width, --height and --detect-mag do not apply with --camera: the camera "
                             "file gives them")
    if args.images_out is not None:
        sky, sensor, prov = _source(args)
        sky, cam, model = _camera_setup(args, sky, prov)
        return _simulate_images(args, sky, sensor, prov, cam, model)
    out = check_output_file(args.out, inputs=_source_inputs(args))
    check_output_file(truth_path(out), inputs=_source_inputs(args))
    sky, sensor, prov = _source(args)
    sky, cam, model = _camera_setup(args, sky, prov)
    camera = cam or _camera(args.fov, args.width, args.height, sensor)
    det = _detection(args, sensor, model)
    with Progress() as progress:
        frames = simulate_frames(sky, camera, det, args.frames, seed=args.seed, provenance=prov, progress=progress)
    if model is not None:  # through the camera's lens: its distortion and principal point
        frames.x, frames.y = model.project(frames.x / camera.focal_px, frames.y / camera.focal_px)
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


def _image_fov(args):
    """The field --fov gives across the images' width, checked before any image is read."""
    if not args.fov:
        raise StarsieveError("--images needs --fov: the field across the images' width, deg (e.g. --fov 11.4 "
                             "--fov-error 5%)")
    if args.width != 1024 or args.height is not None:
        raise StarsieveError("--width and --height do not apply to --images: the images give their size")
    fx, _, shape = parse_fov(args.fov)
    if shape == "circle":
        raise StarsieveError(f"--fov = {args.fov!r}: an image's field is given across its width (e.g. --fov 11.4)")
    return fx


def _frame_record(k, r, name=None):
    f = {"frame": k, **({"image": name} if name else {}), "solved": r["solved"], "ms": round(r["seconds"] * 1e3, 4),
         "matches": r["matches"]}
    if r["solved"]:
        f.update(ra_deg=round(r["ra_deg"], 6), dec_deg=round(r["dec_deg"], 6), roll_deg=round(r["roll_deg"], 6))
        if "focal_px" in r:
            f["focal_px"] = round(r["focal_px"], 4)
        if "fit" in r:
            f["fit"] = r["fit"]
    else:
        f["reason"] = r["reason"]
    f["ids"] = [int(i) for i in r["ids"]]
    return f


def _frame_line(f, camera):
    if not f["solved"]:
        return f"not solved: {f['reason']}"
    line = f"RA {f['ra_deg']:.4f} Dec {f['dec_deg']:+.4f} roll {f['roll_deg']:.3f}, {f['matches']} stars"
    if "fit" in f:
        fit = f["fit"]
        fov = 2.0 * math.degrees(math.atan(camera.width_px / 2.0 / fit["focal_px"]))
        terms = {"none": "pinhole", "k1": f"k1 {fit['k1']:+.4f}",
                 "k1k2": f"k1 {fit['k1']:+.4f} k2 {fit['k2']:+.4f}"}[fit["terms"]]
        line += (f"; field {fov:.4f} deg (focal {fit['focal_px']:.1f} px), {terms}, RMS "
                 f"{fit['rms_start_px']:.2f} -> {fit['rms_px']:.2f} px")
    return line


def check_camera_fits(build_dir, sensor, camera, any_field=False, built_for=None, model=None):
    """One line when the solve's camera is not the build's sensor (field, band or detection limit:
    ``built_for`` the build's camera record, ``model`` the solve's calibrated camera); an error when its field
    is smaller than the one the catalog was built for (the build's stars per field, and its proof, hold for
    that field only), unless ``any_field``."""
    if built_for and model is None:
        print(f"starsieve: note: the catalog was built for the band of {built_for['file']} (V "
              f"{built_for['color_term']:+.3f} (B-V)); this solve names no camera", file=sys.stderr)
    elif model is not None:
        c0, lim0 = (built_for["color_term"], built_for["detection_limit_mag"]) if built_for else (0.0, sensor.detect_mag)
        what = "its band" if built_for else "V"
        if abs(model.color_term - c0) > 0.05 or abs(model.detection_limit_mag - lim0) > 0.3:
            print(f"starsieve: note: the camera's band is V {model.color_term:+.3f} (B-V) to {model.detection_limit_mag:.2f}, "
                  f"the catalog was built in {what}, V {c0:+.3f} (B-V) to {lim0:.2f}", file=sys.stderr)
    fx, fy = camera.fov_x_deg, camera.fov_y_deg
    smaller = fx < sensor.fov_x_deg * 0.98 or fy < sensor.fov_y_deg * 0.98
    built = f"{sensor.fov_x_deg:g} x {sensor.fov_y_deg:g} deg"
    if smaller and not any_field:
        raise StarsieveError(f"the catalog of {build_dir} was built for a {built} field; this camera's is "
                             f"{fx:.4g} x {fy:.4g} deg, smaller, and the stars the build keeps per field (and any "
                             "proof of them) do not hold in it: build for this camera, or give --any-field")
    if abs(fx / sensor.fov_x_deg - 1) > 0.01 or abs(fy / sensor.fov_y_deg - 1) > 0.01:
        print(f"starsieve: note: the camera's field is {fx:.4g} x {fy:.4g} deg, the build's {built}"
              + (" (smaller: --any-field)" if smaller else ""), file=sys.stderr)


def _centroids_through(model, cent):
    """Centroids as the pinhole of a calibrated camera sees them (principal point to the centre, the
    distortion out): what the matcher's pinhole model expects."""
    x, y = model.to_pinhole(cent.x, cent.y)
    cent.x, cent.y = x, y
    return cent


def cmd_solve(args):
    """Exit 0 when a frame is solved, 1 when none is (with a hint), 2 on bad input."""
    if (args.centroids is None) == (args.images is None):
        raise StarsieveError("give one of --centroids FRAMES.csv or --images IMAGE|DIR...")
    # every argument is checked, and every input named, before the first image is read
    paths = image_files(args.images) if args.images else None
    inputs = [args.dir, *(paths or [args.centroids, truth_path(Path(args.centroids))])]
    fov_error = parse_fov_error(args.fov_error) if args.fov_error is not None else None
    model = None
    if args.camera:
        inputs.append(args.camera)
        given = [f for f, v in (("--fov", args.fov), ("--fov-error", args.fov_error), ("--height", args.height))
                 if v is not None] + (["--width"] if args.width != 1024 else [])
        if given:
            raise StarsieveError(f"{', '.join(given)} do not apply with --camera: the camera file gives the field")
        model = read_camera(args.camera)
    fov_x = _image_fov(args) if paths and model is None else None
    if args.json:
        check_output_file(args.json, "--json", inputs=inputs)
    opts = {}
    if args.solver == "builtin":
        if args.centroid_noise is not None:  # the noise is known: one rung
            opts.update(centroid_noise_px=args.centroid_noise, noise_steps=1)
        elif model is not None:  # measured: the ladder starts there
            opts["centroid_noise_px"] = max(model.centroid_noise_px, 0.1)
        if fov_error is not None:
            opts["focal_tolerance"] = (fov_error,)
    elif args.fov_error is not None:
        raise StarsieveError(f"--fov-error is the built-in matcher's; give {args.solver} its own options "
                             "(--solver-option)")
    opts.update(parse_solver_options(args.solver_option, running=[args.solver]).get(args.solver, {}))
    build = open_run(args.dir, "build")
    truth, names = None, None
    if paths:
        first = read_image(paths[0])  # the detector's size, so the camera is checked before the images are
        if model is not None:
            if (first.width, first.height) != (model.width_px, model.height_px):
                raise StarsieveError(f"{first.path}: {first.width} x {first.height} pixels, but the camera of "
                                     f"{args.camera} is {model.width_px} x {model.height_px}")
            camera = model.pinhole
        else:
            camera = Camera(fov_x, first.width, first.height)
    else:
        cent = read_centroids(args.centroids)
        truth = read_truth(args.centroids, cent)
        if truth is not None:  # every frame of the truth, those the CSV has no row of too
            cent = truth
        if model is not None:
            camera = model.pinhole
        else:
            camera = _camera(args.fov, args.width, args.height, build.sensor)
            if truth is not None and truth.camera.record() != camera.record():
                print(f"starsieve: note: the frames were simulated with camera {truth.camera.record()}; solving "
                      f"with {camera.record()}", file=sys.stderr)
    check_camera_fits(args.dir, build.sensor, camera, args.any_field, build.report["parameters"].get("camera"), model)
    distortion = None if args.distortion == "none" or model is not None else args.distortion
    engine = args.engine or ("c" if args.solver == "builtin" else "python")
    solver = Solver(build.catalog, camera, args.solver, engine=engine, distortion=distortion, **opts)
    if paths:
        images, _, cent = centroids_of_images(paths, finder_from(args), first=first)
        names = [Path(im.path).name for im in images]
    if model is not None:
        cent = _centroids_through(model, cent)
    with Progress() as progress:
        results = solver.solve_frames(cent, progress)
    frames = [_frame_record(k, r, names[k] if names else None) for k, r in zip(cent.numbers.tolist(), results)]
    solved = sum(f["solved"] for f in frames)
    for f in frames[:args.show]:
        print(f"{f.get('image', 'frame ' + str(f['frame']))}: {_frame_line(f, camera)} ({f['ms']:.3f} ms)")
    if len(frames) > args.show:
        print(f"... {len(frames) - args.show} more frames" + (f" (all in {args.json})" if args.json else
                                                               " (--json PATH writes them all)"))
    print(f"{args.solver}: {solved} of {len(frames)} frames solved; catalog {len(build.catalog)} stars, "
          f"database {solver.database_bytes} bytes")
    doc = {"solver": args.solver, "camera": camera.record(), "catalog_stars": len(build.catalog),
           "database_bytes": solver.database_bytes, "frames": frames}
    focal = [f["fit"]["focal_px"] for f in frames if "fit" in f]  # fitted frame by frame
    if len(focal) >= 2:
        med = float(np.median(focal))
        spread = (max(focal) - min(focal)) / med
        doc["focal_px"] = {"median": round(med, 4), "spread": round(spread, 6), "frames": len(focal)}
        print(f"focal length over {len(focal)} solved frames: {med:.1f} px (field "
              f"{2.0 * math.degrees(math.atan(camera.width_px / 2.0 / med)):.4f} deg), spread "
              f"{100 * spread:.3f}%")
    if truth is not None:
        sc = score(truth, results, build.catalog.id)
        doc["score"] = sc
        print(f"against {Path(args.centroids).name.removesuffix('.csv')}.truth.json: available "
              f"{100 * sc['availability']:.2f}%, false identifications {sc['false']}, unsolved {sc['unsolved']}, "
              f"median {sc['ms_per_frame']['median']} ms")
    if args.json:
        write_file(args.json, json_bytes(doc))
    if solved == 0:
        print(f"starsieve: none of the {len(frames)} frames solved: {_unsolved_hint(args, model, cent)}",
              file=sys.stderr)
        return 1
    return 0


def _unsolved_hint(args, model, cent):
    """What to try when no frame solves."""
    most = int(np.diff(cent.offsets).max()) if len(cent) else 0
    if most < 4:
        return f"no frame holds more than {most} stars, and a match needs 4 (more stars: a deeper detection)"
    if args.solver != "builtin":
        return f"{args.solver} found no match; try the built-in matcher (--solver builtin)"
    if model is not None:
        return "the camera file may not be this camera's (calibrate it from these images)"
    if args.fov_error is None:
        return "the field may be wrong: check --fov, or widen the search with --fov-error 10%"
    return "the field may be wrong: check --fov, or widen --fov-error"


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
    cam_model = read_camera(args.camera) if args.camera else None
    if cam_model is not None:
        camera, det = cam_model.pinhole, _detection(args, sensor, cam_model)

    builds = [(Path(d).name, open_run(d, "build")) for d in args.build]
    with claim(args.out, "identify", inputs=[*catalog_inputs(args.catalog), *args.build, args.camera]) as run:
        source, sky = load_catalog_args(args)
        if cam_model is not None:
            sky, _, _ = _camera_setup(args, sky)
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
                                   image_model=_image_model(args) if args.images else None)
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
