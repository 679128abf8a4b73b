"""``starsieve solve``: the identification of centroid frames or images with a build's navigation catalog.

Exit 0 when a frame is solved, 1 when none is (with a line saying what to look at), 2 on bad input."""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from ..camera import Camera, field_deg, fields_as_share, read_camera
from ..errors import StarsieveError
from ..identify.options import MIN_MATCH_STARS, parse_solver_options
from ..images.pixels import PixelSolver
from ..images.read import image_files, read_image
from ..io.rundir import check_output_file, claim, open_run, write_file
from ..onboard import FLIGHT_FILE

# What a solve of images over a build's flight image does not use (the Python database, the other solvers,
# the scores of simulated frames, FITS headers) is imported where it is used: a solve of one image waits for
# no import it does not need.
from .cameras import camera_fov, check_fov_height, pinhole_of
from .common import Progress, counted, require
from .images import finder_from, parse_fov_error

__all__ = ["cmd_solve", "check_camera_fits"]


def _image_fov(args):
    """(FX, FY or None) --fov gives over the images (None: not given), checked before any image is read; FY is
    checked against the first image's size once it is read."""
    if args.width != 1024 or args.height is not None:
        raise StarsieveError("--width and --height do not apply to --images: the images give their size")
    if not args.fov:
        return None
    return camera_fov(args.fov)


def _build_range(args, build):
    """(field, share): the fields the build serves across the images' width, from its own to its --fov-max,
    as a field known to a share of itself; refused when the build records no range."""
    lo, hi = build.sensor.fov_x_deg, build.report["parameters"].get("fov_max_deg")
    if hi is None:
        raise StarsieveError("--images needs --fov: the field across the images' width, deg (e.g. --fov 11.4 "
                             "--fov-error 5%), or a build made with --fov-max, whose range is searched")
    if args.fov_error is not None:
        raise StarsieveError("--fov-error needs --fov: with no field given the build's range is searched")
    print(f"starsieve: note: no field given: searching the build's range, {lo:g} to {hi:g} deg across",
          file=sys.stderr)
    mid, share = fields_as_share(lo, hi)
    return mid, max(share, 0.001)


def _observation(args):
    """The frames' :class:`~starsieve.observer.Observation` from --time and --velocity (the Earth's velocity
    at --time when no --velocity is given), None with neither."""
    if args.time is None and args.velocity is None:
        return None
    from ..observer import Observation, earth_velocity_km_s, parse_time, parse_velocity

    jd = None if args.time is None else parse_time(args.time)
    if args.velocity is not None:
        return Observation(jd, parse_velocity(args.velocity), "--time" if jd else None, "--velocity")
    return Observation(jd, earth_velocity_km_s(jd), "--time", "the Earth's (annual aberration)")


def _observation_words(obs, build_epoch):
    words = []
    if obs.jd_tt is not None:
        words.append(f"the catalog moved from epoch {build_epoch:g} to {obs.epoch_yr:.4f} (--time)")
    else:
        words.append(f"no --time: the catalog is taken at its epoch, {build_epoch:g}")
    speed = float(np.linalg.norm(obs.velocity_km_s))
    words.append(f"aberration of an observer at {speed:.2f} km/s taken out ({obs.velocity_source})")
    return "; ".join(words)


def _frame_record(k, r, camera, name=None):
    from ..identify.uncertainty import uncertainty_record

    f = {"frame": k, **({"image": name} if name else {}), "solved": r["solved"], "ms": round(r["seconds"] * 1e3, 4),
         "matches": r["matches"]}
    if r["solved"]:
        # ra_deg, dec_deg: the principal axis (the attitude's third row); the image centre's beside it
        f.update(ra_deg=round(r["ra_deg"], 6), dec_deg=round(r["dec_deg"], 6), roll_deg=round(r["roll_deg"], 6))
        ra_c, dec_c = image_centre(camera, r)
        f["image_centre"] = {"ra_deg": round(ra_c, 6), "dec_deg": round(dec_c, 6)}
        if "focal_px" in r:
            f["focal_px"] = round(r["focal_px"], 4)
        if "fit" in r:
            f["fit"] = r["fit"]
        unc = uncertainty_record(r.get("covariance"), r.get("noise_px", 0.0))
        if unc is not None:
            f["uncertainty"] = unc
    else:
        f["reason"] = r["reason"]
    f["ids"] = [int(i) for i in r["ids"]]
    if "x" in r:  # an image's stars: where they were found
        f["x"] = [round(float(v), 4) for v in r["x"]]
        f["y"] = [round(float(v), 4) for v in r["y"]]
    return f


def _frame_line(f, camera):
    if not f["solved"]:
        return f"not solved: {f['reason']}"
    line = f"RA {f['ra_deg']:.4f} Dec {f['dec_deg']:+.4f} roll {f['roll_deg']:.3f}, {f['matches']} stars"
    c = f["image_centre"]
    if (c["ra_deg"], c["dec_deg"]) != (f["ra_deg"], f["dec_deg"]):  # the principal point is not the centre
        line += f" (principal axis; image centre RA {c['ra_deg']:.4f} Dec {c['dec_deg']:+.4f})"
    if "uncertainty" in f:
        u = f["uncertainty"]
        line += f"; 1-sigma {u['cross_arcsec']:.1f}\" across, {u['roll_arcsec']:.0f}\" roll"
    if "fit" in f:
        fit = f["fit"]
        fov = field_deg(fit["focal_px"], camera.width_px)
        terms = {"none": "pinhole", "k1": f"k1 {fit['k1']:+.4f}",
                 "k1k2": f"k1 {fit['k1']:+.4f} k2 {fit['k2']:+.4f}"}[fit["terms"]]
        line += (f"; field {fov:.4f} deg (focal {fit['focal_px']:.1f} px), {terms}, RMS per axis "
                 f"{fit['rms_start_px']:.2f} -> {fit['rms_px']:.2f} px")
    return line


def check_camera_fits(build_dir, sensor, camera, any_field=False, built_for=None, calibrated=False):
    """One line when the solve's camera is not the build's sensor (field, band or detection limit:
    ``built_for`` the build's camera record; ``calibrated``: the camera is a camera file's, whose band and
    limit are known); an error when its field is smaller than the one the catalog was built for (the
    build's stars per field, and its proof, hold for that field only), unless ``any_field``."""
    if built_for and not calibrated:
        print(f"starsieve: note: the catalog was built for the band of {built_for['file']} (V "
              f"{built_for['color_term']:+.3f} (B-V)); this solve names no camera", file=sys.stderr)
    elif calibrated:
        c0, lim0 = (built_for["color_term"], built_for["detection_limit_mag"]) if built_for else (0.0, sensor.detect_mag)
        what = "its band" if built_for else "V"
        if abs(camera.color_term - c0) > 0.05 or abs(camera.detection_limit_mag - lim0) > 0.3:
            print(f"starsieve: note: the camera's band is V {camera.color_term:+.3f} (B-V) to "
                  f"{camera.detection_limit_mag:.2f}, the catalog was built in {what}, V {c0:+.3f} (B-V) to "
                  f"{lim0:.2f}", file=sys.stderr)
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


def _geometry(camera):
    return (camera.width_px, camera.height_px, round(camera.focal_px, 3), round(camera.cx_px, 3),
            round(camera.cy_px, 3), round(camera.k1, 6), round(camera.k2, 6))


def _lens_words(camera):
    w, h, f, cx, cy, k1, k2 = _geometry(camera)
    return f"{w} x {h} px, focal {f:g} px" + (f", principal point ({cx:+g}, {cy:+g}), k1 {k1:+g}, k2 {k2:+g}"
                                              if not camera.is_pinhole else "")


def cmd_solve(args):
    """Exit 0 when a frame is solved, 1 when none is (with a hint), 2 on bad input."""
    if (args.centroids is None) == (args.images is None):
        raise StarsieveError("give one of --centroids FRAMES.csv or --images IMAGE|DIR...")
    # every argument is checked, and every input named, before the first image is read
    paths = image_files(args.images) if args.images else None
    if paths:
        inputs = [args.dir, *paths]
    else:
        from ..identify.frames import truth_path

        inputs = [args.dir, args.centroids, truth_path(Path(args.centroids))]
    if args.wcs is None:
        return _solve(args, paths, inputs, None)
    if paths is None:
        raise StarsieveError("--wcs writes the world coordinates of images: give --images")
    require("astropy", "fits", "--wcs (writing FITS headers)")
    wcs_names(paths)
    if args.json and _inside(args.json, args.wcs):
        raise StarsieveError(f"--json = {args.json!r} is, or lies in, --wcs = {args.wcs!r}, which holds the headers "
                             "alone; give another file")
    with claim(args.wcs, "wcs", inputs=[*inputs, args.camera], flag="--wcs") as run:
        return _solve(args, paths, inputs, run)


def _inside(path, directory):
    """Whether ``path`` is ``directory`` or lies inside it (or is its lock)."""
    p, d = os.path.realpath(path), os.path.realpath(directory).rstrip(os.sep)
    return p == d or p == d + ".lock" or p.startswith(d + os.sep)


def wcs_names(paths):
    """The header file of each image (its name with ``.wcs`` for its suffix), refused when two images would
    share one."""
    names = {}
    for p in paths:
        name = Path(p).stem + ".wcs"
        if name in names:
            raise StarsieveError(f"--wcs: {names[name]} and {p} would both write {name}; give images of distinct "
                                 "names")
        names[name] = p
    return list(names)


def _solve(args, paths, inputs, wcs_run):
    fov_error = parse_fov_error(args.fov_error) if args.fov_error is not None else None
    model = None
    if args.camera:
        inputs.append(args.camera)
        given = [f for f, v in (("--fov", args.fov), ("--fov-error", args.fov_error), ("--height", args.height))
                 if v is not None] + (["--width"] if args.width != 1024 else [])
        if given:
            verb = "does" if len(given) == 1 else "do"
            raise StarsieveError(f"{', '.join(given)} {verb} not apply with --camera: the camera file gives the field")
        model = read_camera(args.camera)
    fov = _image_fov(args) if paths and model is None else None
    fov_x = fov[0] if fov else None
    if args.json:
        check_output_file(args.json, "--json", inputs=inputs)
    opts = {}
    if args.solver == "builtin":
        if args.centroid_noise is not None:  # the noise is known: one rung
            opts.update(centroid_noise_px=args.centroid_noise, noise_steps=1)
        elif model is not None:  # measured: the ladder starts there
            opts["centroid_noise_px"] = max(model.centroid_noise_px, 0.1)
    elif args.fov_error is not None:
        raise StarsieveError(f"--fov-error is the built-in matcher's; give {args.solver} its own options "
                             "(--solver-option)")
    opts.update(parse_solver_options(args.solver_option, running=[args.solver]).get(args.solver, {}))
    observation = _observation(args)  # checked before any file is read
    build = open_run(args.dir, "build")
    # no field given, images or centroids alike: a build made for a range of cameras searches its range (a
    # build of one field solves at its own)
    ranged = model is None and not args.fov and (bool(paths) or build.report["parameters"].get("fov_max_deg"))
    # images searched over the range by the C core: the build's flight image, opened in place, is what is
    # searched (nothing built again, the report not read)
    flight = bool(ranged and paths and FLIGHT_FILE in build.files and args.solver == "builtin" and
                  (args.engine or "c") == "c" and observation is None)  # (its stars are at the build's epoch)
    # the catalog and its tier, read unless the flight image holds them
    catalog, verify = (None, None) if flight else (build.catalog, build.verify)
    if observation is not None:  # the sky the frames saw: the catalog at their date, through their observer
        from ..observer import observed

        catalog, verify = observed(catalog, observation), observed(verify, observation)
        print(f"starsieve: note: {_observation_words(observation, build.catalog.epoch_yr)}", file=sys.stderr)
    if flight and args.fov_error is not None:
        raise StarsieveError("--fov-error needs --fov: with no field given the build's range is searched")
    if flight:  # read and hashed while the first image is read
        build.files.prefetch(FLIGHT_FILE)
    if ranged and not flight:
        fov_x, fov_error = _build_range(args, build)
    truth, names = None, None
    if paths:
        t0 = time.perf_counter()
        first = read_image(paths[0], checksum=False)  # the detector's size: the camera checked before the others
        first_seconds = time.perf_counter() - t0
        if model is not None:
            if (first.width, first.height) != (model.width_px, model.height_px):
                raise StarsieveError(f"{first.path}: {first.width} x {first.height} pixels, but the camera of "
                                     f"{args.camera} is {model.width_px} x {model.height_px}")
            camera = model
        elif flight:
            camera = None  # the flight image's search, below
        else:
            if fov:
                check_fov_height(args.fov, *fov, first.width, first.height, f"the images ({first.path}) are")
            camera = Camera.of_field(fov_x, width_px=first.width, height_px=first.height)
    else:
        from ..identify.frames import read_centroids, read_truth

        cent = read_centroids(args.centroids)
        truth = read_truth(args.centroids, cent)
        if truth is not None:  # every frame of the truth, those the CSV has no row of too
            cent = truth
        if model is not None:
            camera = model
        elif ranged:  # the range's middle field across --width, at the build's aspect
            s_ = build.sensor
            aspect = math.tan(math.radians(s_.fov_y_deg) / 2) / math.tan(math.radians(s_.fov_x_deg) / 2)
            camera = Camera.of_field(fov_x, width_px=args.width,
                                     height_px=args.height or int(round(args.width * aspect)))
        else:
            camera = pinhole_of(args.fov, args.width, args.height, build.sensor)
        if truth is not None and _geometry(truth.camera) != _geometry(camera):
            print(f"starsieve: note: the frames were simulated with a camera of {_lens_words(truth.camera)}; solving "
                  f"with one of {_lens_words(camera)}", file=sys.stderr)
    if not ranged:  # (a range starts at the build's own field)
        check_camera_fits(args.dir, build.sensor, camera, args.any_field, build.report["parameters"].get("camera"),
                          calibrated=model is not None)
    distortion = None if args.distortion == "none" or model is not None else args.distortion
    engine = args.engine or ("c" if args.solver == "builtin" else "python")
    search = camera
    if fov_error is not None and args.solver == "builtin":  # the fields F (1 +- E), by pairs or by shape
        from ..identify.search import search_for_share

        plan = search_for_share(camera, fov_error)
        search = plan.camera
        opts.update(plan.options)
    finder = finder_from(args)
    if args.solver == "builtin" and not flight:  # confirmed against the build's verification tier too (a
        opts["verify"] = verify  # flight image holds its own)
    if flight:
        solver = build.files.opened(FLIGHT_FILE, lambda data: PixelSolver.of_flight(
            data, first.width, first.height, finder, distortion, **opts))  # the image checked beside its sha256
        camera = solver.camera
        s = solver.flight_search
        print(f"starsieve: note: no field given: searching the build's range, {s['fov_min_deg']:g} to "
              f"{s['fov_max_deg']:g} deg across (its flight image)", file=sys.stderr)
    if paths:  # frame by frame: each image's time is its read, its stars and its solve
        if flight:
            solve_one = (lambda im: _with_stars(solver.solve(im.pixels)))
        elif args.solver == "builtin" and engine == "c" and finder.engine == "c":
            solver = PixelSolver(catalog, search, finder, distortion, **opts)  # one C call an image
            solve_one = (lambda im: _with_stars(solver.solve(im.pixels)))
        else:
            from ..identify.solvers import Solver
            from ..images.pixels import solve_image

            solver = Solver(catalog, search, args.solver, engine=engine, distortion=distortion, **opts)
            solve_one = (lambda im: solve_image(solver, finder, im))
        with Progress() as progress:
            results, counts = _solve_images(paths, first, first_seconds, solve_one, progress)
        names = [p.name for p in paths]
        cent = _Numbered(len(paths), counts)
    else:
        from ..identify.solvers import Solver

        solver = Solver(catalog, search, args.solver, engine=engine, distortion=distortion, **opts)
        with Progress() as progress:
            results = solver.solve_frames(cent, progress)
    frames = [_frame_record(k, r, camera, names[k] if names else None) for k, r in zip(cent.numbers.tolist(), results)]
    solved = sum(f["solved"] for f in frames)
    for f in frames[:args.show]:
        print(f"{f.get('image', 'frame ' + str(f['frame']))}: {_frame_line(f, camera)} ({f['ms']:.3f} ms)")
    if len(frames) > args.show:
        print(f"... {len(frames) - args.show} more frames" + (f" (all in {args.json})" if args.json else
                                                               " (--json PATH writes them all)"))
    if flight:
        n_catalog, n_tier = solver.flight_search["stars"], solver.flight_search["tier_stars"]
    else:
        tier = opts.get("verify")
        n_catalog, n_tier = len(catalog), (None if tier is None else len(tier))
    more = f" (+ {n_tier} to confirm)" if n_tier else ""
    print(f"{args.solver}: {solved} of {len(frames)} frames solved; catalog {n_catalog} stars{more}, "
          f"database {solver.database_bytes} bytes")
    doc = {"solver": args.solver, "camera": camera.record(), "catalog_stars": n_catalog,
           "verify_stars": n_tier or 0,
           "database_bytes": solver.database_bytes, "frames": frames}
    if observation is not None:
        doc["observation"] = observation.record()
    focal = [f["fit"]["focal_px"] for f in frames if "fit" in f]  # fitted frame by frame
    if len(focal) >= 2:
        med = float(np.median(focal))
        spread = (max(focal) - min(focal)) / med
        doc["focal_px"] = {"median": round(med, 4), "spread": round(spread, 6), "frames": len(focal)}
        print(f"focal length over {len(focal)} solved frames: {med:.1f} px (field "
              f"{field_deg(med, camera.width_px):.4f} deg), spread {100 * spread:.3f}%")
    if truth is not None:
        from ..identify.score import score

        sc = score(truth, results, catalog.id)
        doc["score"] = sc
        print(f"against {Path(args.centroids).name.removesuffix('.csv')}.truth.json: available "
              f"{100 * sc['availability']:.2f}%, false identifications {sc['false']}, unsolved {sc['unsolved']}, "
              f"median {sc['ms_per_frame']['median']} ms")
    if args.json:
        from ..io.outputs import json_bytes

        write_file(args.json, json_bytes(doc))
    if wcs_run is not None and solved:
        files = _wcs_files(paths, results, camera, build)
        wcs_run.commit(files)
        print(f"wrote {args.wcs}: {len(files)} FITS WCS headers (TAN{'-SIP' if _any_lens(results, camera) else ''}), "
              "one a solved image")
    elif wcs_run is not None:
        print(f"starsieve: note: no image solved: nothing written to --wcs {args.wcs}", file=sys.stderr)
    if solved == 0:
        print(f"starsieve: none of the {len(frames)} frames solved: {_unsolved_hint(args, model, cent)}",
              file=sys.stderr)
        return 1
    return 0


class _Numbered:
    """What the reports need of a run of images: their numbers, and the stars each held (offsets)."""

    def __init__(self, n, counts):
        self.numbers = np.arange(n, dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)

    def __len__(self):
        return int(self.numbers.size)


def _with_stars(r):
    """A PixelSolver's answer with its stars' pixels as the other solvers' (x, y)."""
    r["x"], r["y"] = r["stars"]["x"], r["stars"]["y"]
    return r


def _solve_images(paths, first, first_seconds, solve_one, progress):
    """(results, stars found) of every image, each result's ``seconds`` its read, its stars and its solve (the
    first, read already, ``first_seconds`` to read); the images must share the first's size (one camera)."""
    results, counts = [], []
    for k, path in enumerate(paths):
        t0 = time.perf_counter()
        im = first if k == 0 else read_image(path, checksum=False)
        if (im.width, im.height) != (first.width, first.height):
            raise StarsieveError(f"{path}: {im.width} x {im.height} pixels, but {first.path} is {first.width} x "
                                 f"{first.height}: give the images of one camera")
        r = solve_one(im)
        r["seconds"] = time.perf_counter() - t0 + (first_seconds if k == 0 else 0.0)
        results.append(r)
        counts.append(len(r["ids"]))
        if progress:
            progress(1, len(paths), "images")
    return results, counts


def image_centre(camera, result):
    """(RA, Dec) deg of the detector's centre (pixel (0, 0)) in a solved frame: the principal axis's
    direction unless the camera's principal point is off the centre."""
    from ..sky.geometry import unit_to_radec

    cam = camera.replace(focal_px=result.get("focal_px") or camera.focal_px)
    ra, dec = unit_to_radec(cam.directions(np.zeros(1), np.zeros(1))[0] @ np.asarray(result["R"], float))
    return float(ra), float(dec)


def frame_camera(camera, result):
    """The camera a solved frame was solved through: ``camera`` itself, or, where the solve fitted the frame's
    lens (a camera without one: the fit is about the image centre), that lens at its fitted focal length."""
    fit = result.get("fit")
    if not fit:
        return camera
    if not camera.is_pinhole:
        raise StarsieveError("a frame's fitted lens after a camera's own has no one WCS here")
    return camera.replace(focal_px=fit["focal_px"], k1=fit["k1"], k2=fit["k2"])


def _any_lens(results, camera):
    return any(not frame_camera(camera, r).is_pinhole for r in results if r["solved"])


def _wcs_files(paths, results, camera, build):
    """{name.wcs: FITS bytes} of every solved image: its WCS (the principal axis, the attitude, the lens) and
    cards saying what made it."""
    from .. import __version__
    from ..images.wcs import wcs_file_bytes, wcs_header

    out = {}
    for path, name, f in zip(paths, wcs_names(paths), results):
        if not f["solved"]:
            continue
        cam = frame_camera(camera, f)
        R = f["R"]
        cards = [("MATCHED", f["matches"], "stars identified"),
                 ("HISTORY", f"starsieve {__version__} solve of {ascii_name(Path(path).name)}"),
                 ("HISTORY", f"catalog: {len(build.catalog)} stars at epoch {build.catalog.epoch_yr:g}")]
        if f.get("covariance") is not None:  # the principal axis's random error, per axis (FITS CRDERi, deg)
            from ..identify.uncertainty import axis_sigma_deg

            sigma = axis_sigma_deg(f["covariance"])
            cards[1:1] = [("CRDER1", sigma / max(math.cos(math.radians(f["dec_deg"])), 1e-9),
                           "random error of CRVAL1, deg (of RA)"), ("CRDER2", sigma, "random error of CRVAL2, deg")]
        out[name] = wcs_file_bytes(wcs_header(cam, R, f.get("focal_px"), cards))
    return out


def ascii_name(name):
    """A file name as FITS cards hold text, printable ASCII: every other byte of the name as the file system
    holds it (UTF-8, or bytes that are not) escaped as \\xNN."""
    return "".join(chr(c) if 32 <= c <= 126 and c != 92 else f"\\x{c:02x}" for c in os.fsencode(name))


def _unsolved_hint(args, model, cent):
    """What to try when no frame solves."""
    most = int(np.diff(cent.offsets).max()) if len(cent) else 0
    if most < MIN_MATCH_STARS:
        return (f"no frame holds more than {counted(most, 'star')}, and a match needs {MIN_MATCH_STARS} (more stars: "
                "a deeper detection)")
    if args.solver != "builtin":
        return f"{args.solver} found no match; try the built-in matcher (--solver builtin)"
    if model is not None:
        return "the camera file may not be this camera's (calibrate it from these images)"
    if args.fov_error is None:
        return "the field may be wrong: check --fov, or widen the search with --fov-error 10%"
    return "the field may be wrong: check --fov, or widen --fov-error"


