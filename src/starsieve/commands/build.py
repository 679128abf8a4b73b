"""``starsieve build``, ``report``, ``stats`` and ``info``."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import StarsieveError
from ..evaluation.record import (
    build_record,
    catalog_statistics,
    is_paper_case,
    mesh_geometry,
    input_record,
    sensor_record,
    stats_boresights,
    versions,
)
from ..camera import camera_document, in_band, out_of_band, photometric_system, read_camera
from ..io.outputs import catalog_csv_bytes, json_bytes, sha256_bytes
from ..io.readers._text import sha256_of
from ..io.readers.csvfile import read_csv_bytes
from ..io.readers import READERS
from ..io.readers.embedded import embedded_provenance
from ..io.rundir import check_output_file, claim, open_run, write_file
from ..report.page import report_files
from ..report.tables import certificate_text, shortfall_line, step_label, table1, table2
from ..screening.close_pair_rule import camera_detector, close_pair_rule
from ..screening.methods import METHODS, parse_method_options
from ..screening.pipeline import screen
from ..screening.steps import magnitude_limit
from ..screening.verification_tier import verification_tier
from ..sensor import Sensor, parse_fov
from ..screening.pool_search import POOL_STEP, shallowest_proved_pool
from ..identify.flight import FLIGHT_FILE, check_field_range, flight_of_build
from .common import Progress, catalog_inputs, load_catalog_args, parse_boresight, require, sensor_from


def _mag_name(cat, model):
    """What the build's magnitudes are, for its lines: the camera's band, else the catalog's own (V, or G)."""
    return "band" if model is not None else photometric_system(cat).split(",")[0]


def camera_sensor(args, model):
    """The sensor of a calibrated camera: the largest gnomonic rectangle its detector sees whole, about its
    principal axis and through its lens (every count and proof over it holds for the detector); the rest of
    the screening as the arguments say (their magnitudes in the camera's band)."""
    if args.fov is not None:
        raise StarsieveError("--fov does not apply with --camera: the camera file gives the field")
    if args.width is not None:
        raise StarsieveError("--width does not apply with --camera: the camera file gives the detector")
    fx, fy = model.inscribed_field_deg()
    if not (fx > 0.0 and fy > 0.0):
        raise StarsieveError(f"{args.camera}: principal_point_px = ({model.cx_px:g}, {model.cy_px:g}) lies on the "
                             "detector's edge: no field is centred on the principal axis")
    try:
        args.close_pair_rule = rule = close_pair_rule(round(fx, 6), round(fy, 6), args.min_sep,
                                                      **camera_detector(model))
    except StarsieveError as exc:
        raise StarsieveError(f"{args.camera}: {exc}") from None
    return Sensor(fov_x_deg=round(fx, 6), fov_y_deg=round(fy, 6), mag_limit=args.mag_limit,
                  min_sep_deg=rule["min_sep_deg"], stars_per_fov=args.stars_per_fov, min_stars=args.min_stars)


def camera_params(path, model):
    """What a build records of the camera it was built for: the file, and the band and field it gave."""
    return {"file": str(path), "sha256": sha256_of(path), "fov_x_deg": round(model.fov_x_deg, 6),
            "fov_y_deg": round(model.fov_y_deg, 6), "width_px": model.width_px, "height_px": model.height_px,
            "color_term": model.color_term, "mean_bv": model.mean_color, "system": model.system,
            "detection_limit_mag": model.detection_limit_mag, "centroid_noise_px": model.centroid_noise_px,
            "band": "V + color_term (B-V): --mag-limit and --pool-mag are band magnitudes"}


def cmd_build(args):
    if args.report:
        require("matplotlib", "report", "build --report")
    options = parse_method_options(args.method, args.method_option)
    model = read_camera(args.camera) if args.camera else None
    sensor = camera_sensor(args, model) if model else sensor_from(args)
    if args.fov_max is not None and args.fov_max < sensor.fov_x_deg:
        raise StarsieveError(f"--fov-max {args.fov_max:g} is narrower than the field the catalog is built for, "
                             f"{sensor.fov_x_deg:g} deg across: give the widest camera's field across its width")
    if args.fov_max is not None:
        try:
            check_field_range(sensor.fov_x_deg, sensor.fov_y_deg, args.fov_max)
        except StarsieveError as exc:
            raise StarsieveError(str(exc).replace("fov_max_deg = ", "--fov-max ", 1)) from None
    if model is not None and args.method == "greedy-cover" and options.get("objective") == "detections":
        options.setdefault("detect_mag", round(model.detection_limit_mag, 3))  # what this camera detects
    auto_pool = args.pool_mag == "auto"
    if auto_pool:
        top = model.detection_limit_mag if model is not None else None  # None: as deep as the catalog goes
        if top is not None and top < sensor.mag_limit + POOL_STEP - 1e-9:
            raise StarsieveError(f"--pool-mag auto: the detection limit {top:g} is not fainter than --mag-limit "
                                 f"{sensor.mag_limit:g} by {POOL_STEP:g}: no deeper pool to draw on")
        args.pool_mag = round(sensor.mag_limit + POOL_STEP, 3)  # checked below; the search sets it
        args.certify = True
    if args.pool_mag is not None:
        if not METHODS[args.method].takes_pool:
            raise StarsieveError(f"--pool-mag: method {args.method} cannot draw on a deeper pool; use one of "
                                 + ", ".join(k for k, m in METHODS.items() if m.takes_pool))
        if args.pool_mag <= sensor.mag_limit:
            raise StarsieveError(f"--pool-mag = {args.pool_mag:g} must be fainter than --mag-limit = "
                                 f"{sensor.mag_limit:g}")
    boresight = parse_boresight(args.boresight)
    with claim(args.out, "build", inputs=[*catalog_inputs(args.catalog), args.camera]) as run:
        source, cat = load_catalog_args(args)
        for note in cat.notes:
            print(f"starsieve: note: {note['message']}", file=sys.stderr)
        if model is not None:
            cat = in_band(cat, model)
        _note_past_the_catalog(cat, sensor.mag_limit, None if auto_pool else args.pool_mag,
                               _mag_name(cat, model))
        with Progress() as progress:
            def run_screen(pool, depth_steps=None, extra=None, certified_min=None, memo=None):
                return screen(cat, sensor, samples=args.samples, seed=args.seed, pair_policy=args.pair_policy,
                              mag_step=args.mag_step, progress=progress, method=args.method,
                              method_options={**options, **(extra or {})}, isolation_arcmin=args.isolation,
                              isolation_mag=args.isolation_mag, pool_mag=pool, depth_steps=depth_steps,
                              certified_min=certified_min, memo=memo)

            if auto_pool:
                mag = _mag_name(cat, model)
                search = shallowest_proved_pool(
                    cat, sensor, top, run_screen, args.pair_policy, lower_bound_later=args.method == "greedy-cover",
                    tried=lambda pool, n, proved: print(f"pool to {mag} {pool:.2f}: {n} stars, certified {proved} "
                                                        f"(need {sensor.min_stars})", file=sys.stderr))
                if search.stopped:
                    print(f"starsieve: note: --pool-mag auto stops at {mag} {search.pool:.2f}: {search.stopped}",
                          file=sys.stderr)
                result, args.pool_mag = search.result, search.pool
            else:
                result = run_screen(args.pool_mag)
            params = {"catalog": args.catalog or "embedded", "method": args.method, "method_options": options,
                      "fov": sensor.fov_label(), "mag_limit": args.mag_limit, "min_sep_deg": sensor.min_sep_deg,
                      "close_pair_rule": args.close_pair_rule, **({"width_px": args.width} if args.width else {}),
                      "pair_policy": args.pair_policy, "stars_per_fov": args.stars_per_fov,
                      "min_stars": args.min_stars, "samples": args.samples, "seed": args.seed, "epoch_yr": args.epoch,
                      "source_epoch_yr": args.source_epoch, "mag_step": args.mag_step, "columns": args.columns,
                      "ra_unit": args.ra_unit, "isolation_arcmin": args.isolation,
                      "isolation_mag": args.isolation_mag, "pool_mag": args.pool_mag, "certify": args.certify,
                      **({"fov_max_deg": args.fov_max} if args.fov_max is not None else {}),
                      **({"camera": camera_params(args.camera, model)} if model is not None else {})}
            record = build_record(result, source, params, args.stats_samples, boresight, progress=progress,
                                  certify=args.certify, sky=cat)
        if model is not None:  # the camera as calibrated, for the report's section on it
            record["camera"] = camera_document(model)
        nav = out_of_band(result.catalog) if model is not None else result.catalog
        csv = catalog_csv_bytes(nav)
        record["outputs"] = {"catalog.csv": {"stars": len(result.catalog), "sha256": sha256_bytes(csv),
                                             "epoch_yr": result.catalog.epoch_yr}}
        files = {"catalog.csv": csv}
        tier, record["verification"] = verification_tier(cat, result.catalog, _tier_mag(args, sensor, model),
                                                         _mag_name(cat, model), sensor.min_sep_deg, args.pair_policy)
        if tier is not None:
            vcsv = catalog_csv_bytes(out_of_band(tier) if model is not None else tier)
            files["verify.csv"] = vcsv
            record["outputs"]["verify.csv"] = {"stars": len(tier), "sha256": sha256_bytes(vcsv),
                                               "epoch_yr": tier.epoch_yr}
        if args.fov_max is not None:  # a build for a range of cameras: the flight image solve opens in place
            flight = _flight_file(files, record)
            files[FLIGHT_FILE] = flight
            record["outputs"][FLIGHT_FILE] = {"bytes": len(flight), "sha256": sha256_bytes(flight)}
        files["report.json"] = json_bytes(record)
        if args.report:
            files.update(report_files(record, nav))
        run.commit(files)
    sensor = result.sensor
    paper = is_paper_case(record)
    for r in result.rounds:
        mag = _mag_name(cat, model)
        pool = f" (pool to {mag} {args.pool_mag:.2f})" if args.pool_mag is not None else ""
        print(f"round {r['round']}: {mag} <= {r['mag_limit']:.2f}{pool}: stars {' -> '.join(map(str, r['stars']))}; "
              f"fewest in a sampled field {r['fewest_in_sampled_field']} (need {sensor.min_stars})")
    print()
    print(table1(record["steps"], paper=paper))
    print()
    print(table2(record["steps"], boresight, paper=paper and boresight == (123.4, -41.9)))
    rect = record["steps"][-1]["fov"]["rectangle"]
    print(f"\ntrue {sensor.fov_label()} field at random roll: {rect['min']}-{rect['max']} stars, "
          f"P(>= {sensor.min_stars}) = {100 * rect['p_at_least_min_stars']:.3f}%")
    cov = record["coverage"]
    print(f"coverage map ({cov['grid_deg']:g} deg grid x {cov['rolls']} rolls): fewest {cov['fewest']}; "
          f"{cov['holes']} of {cov['boresights']} directions below {sensor.min_stars}")
    if args.certify:
        print(certificate_text(record["certificate"], sensor))
    v = record["verification"]
    if v["stars"]:
        print(f"verification tier: {v['stars']} more stars to {v['mag']} {v['mag_limit']:.2f} ({v['source']}), "
              "what a solution is confirmed against")
    extra = ", report.html" if args.report else ""
    tier_file = (", verify.csv" if "verify.csv" in files else "") + (f", {FLIGHT_FILE}" if FLIGHT_FILE in files else "")
    print(f"wrote {args.out}/catalog.csv ({len(result.catalog)} stars){tier_file}, report.json{extra} and "
          "manifest.json")
    return _proof_outcome(record)


def _flight_file(files, record):
    """The flight image of the build's files (identify.flight.flight_of_build): its catalog and tier as read back
    from catalog.csv and verify.csv, as ``export --format flight`` reads them, so both write the same bytes."""
    out = record["outputs"]

    def back(name):
        return read_csv_bytes(files[name], name, epoch_yr=float(out[name]["epoch_yr"])) if name in files else None

    v = record.get("verification") or {}
    return flight_of_build(back("catalog.csv"), back("verify.csv"), Sensor.from_record(record["sensor"]),
                           record["parameters"], v.get("mag_limit"))


def _tier_mag(args, sensor, model):
    """(magnitude, where it comes from) of the verification tier: --verify-mag, else what the camera detects
    (its detection limit; without a camera the sensor's assumed one, --mag-limit + DETECTION_MARGIN_MAG, the
    camera simulate assumes), or the pool's depth where that is deeper; None: no tier. Every star a solution
    can match is then one it is confirmed and weighed against: the attitude reaches the bound of the stars
    detected (docs/identification.md)."""
    if args.verify_mag == "none":
        return None
    if args.verify_mag != "auto":
        return float(args.verify_mag), "--verify-mag"
    if model is not None:
        return float(model.detection_limit_mag), "the camera's detection limit"
    if isinstance(args.pool_mag, float) and args.pool_mag > sensor.detect_mag:
        return float(args.pool_mag), "the pool's depth"
    return float(sensor.detect_mag), "the sensor's detection limit"


def _note_past_the_catalog(cat, mag_limit, pool_mag, mag):
    """One line when a limit reaches past the catalog's faintest star: the catalog, not the limit, sets the
    depth then (the embedded catalog stops at V 8)."""
    faintest = float(cat.vmag.max()) if len(cat) else float("nan")
    deepest = max(mag_limit, pool_mag if isinstance(pool_mag, float) else mag_limit)
    if deepest > faintest:
        flag = "--mag-limit" if mag_limit > faintest else "--pool-mag"
        print(f"starsieve: note: {flag} {deepest:g} reaches past the catalog's faintest star ({mag} {faintest:.2f}, "
              f"{cat.source[:60]}): the catalog sets the depth; a deeper catalog (--catalog) goes further",
              file=sys.stderr)


def _proof_outcome(record):
    """Exit 1 with one line when a proof the build asked for fell short (the build is written all the same and
    records it), else 0."""
    short = [(c["shortfall"], "the certificate") for c in [record.get("certificate")] if c and c.get("shortfall")]
    short += [(st["record"]["certified_min"]["shortfall"], f"certified_min of {step_label(st['name'])}")
              for st in record["steps"] if (st["record"].get("certified_min") or {}).get("shortfall")]
    for s, what in short[:1]:
        print(f"starsieve: proof failed: {shortfall_line(s, what)}", file=sys.stderr)
    return max((3 if s.get("outcome") == "undecided" else 1 for s, _ in short), default=0)


def cmd_report(args):
    require("matplotlib", "report", "starsieve report")
    methods = ident = None
    if args.compare:
        methods = open_run(args.compare, "compare").json("compare.json")
    if args.identify:
        ident = open_run(args.identify, "identify").json("identify.json")
    open_run(args.dir, "build")  # a build directory, or its own message, before the lock
    with claim(args.dir, "build", flag="DIR") as run:
        build = open_run(args.dir, "build")  # verified under the lock
        files = {k: v for k, v in build.files.items() if k != "report.html" and not k.startswith("figures/")}
        with Progress() as progress:
            stored = build.report.get("mesh")
            mesh = stored if stored and stored["level"] == args.mesh_level else mesh_geometry(args.mesh_level)
            files.update(report_files(build.report, build.catalog, mesh=mesh, methods=methods,
                                      progress=progress, identify=ident))
        run.commit(files)
    n_fig = sum(1 for k in files if k.startswith("figures/"))
    print(f"wrote {Path(args.dir) / 'report.html'} and {n_fig} figures in {Path(args.dir) / 'figures'}")
    return 0


def cmd_stats(args):
    if args.json:
        check_output_file(args.json, "--json", inputs=[args.catalog, *(() if Path(args.catalog).is_dir() else
                                                                      catalog_inputs(args.catalog))])
    boresight = parse_boresight(args.boresight)
    if Path(args.catalog).is_dir():
        build = open_run(args.catalog, "build")
        if args.columns or args.source_epoch is not None or args.ra_unit != "deg" or args.epoch is not None:
            raise StarsieveError("--columns, --ra-unit, --source-epoch and --epoch do not apply to a build directory "
                                 "(its catalog is at the build's epoch)")
        cat = source = build.catalog
        base = build.sensor
    else:
        if args.epoch is None:
            args.epoch = 2000.0
        source, cat = load_catalog_args(args)
        base = Sensor()
    if args.mag_limit is not None:
        cat = magnitude_limit(cat, args.mag_limit).catalog
    fx, fy, shape = parse_fov(args.fov) if args.fov else (base.fov_x_deg, base.fov_y_deg, base.shape)
    min_stars = args.min_stars or base.min_stars
    sensor = Sensor(fov_x_deg=fx, fov_y_deg=fy, shape=shape,
                    mag_limit=args.mag_limit if args.mag_limit is not None else base.mag_limit,
                    min_sep_deg=base.min_sep_deg, stars_per_fov=max(base.stars_per_fov, min_stars),
                    min_stars=min_stars)
    if len(cat) == 0:
        raise StarsieveError(f"{args.catalog}: no stars" + (f" at V <= {args.mag_limit}" if args.mag_limit else ""))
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
                                 "epoch_yr": cat.epoch_yr, "mag_limit": args.mag_limit,
                                 "boresight_deg": list(boresight)},
                  "versions": versions(), "input": input_record(source), "sensor": sensor_record(sensor), **s}
        write_file(args.json, json_bytes(report))
    return 0


def cmd_info(args):
    for k, v in versions().items():
        print(f"{k:<10} {v}")
    prov = embedded_provenance()
    print("\nembedded catalog:")
    for k in ("description", "stars", "epoch_yr", "frame", "selection", "source_file", "source_sha256",
              "source_uncompressed_md5", "sha256", "generator", "licence"):
        print(f"  {k:<24} {prov[k]}")
    for note in prov.get("notes", ()):
        print(f"  note: {note['message']}")
    print("\ncatalog readers (--catalog PATH; by its ending, else BSC5):")
    for r in READERS.values():
        print(f"  {r.name:<10} {', '.join(r.suffixes) or 'any other file':<16} {r.description}")
    return 0
