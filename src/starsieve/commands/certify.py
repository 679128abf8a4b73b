"""``starsieve certify``: a proof of the fewest stars a build's true field holds at any attitude."""

from __future__ import annotations

from ..errors import StarsieveError
from ..camera import read_camera
from ..io.outputs import json_bytes
from ..io.rundir import check_output_file, open_run, write_file
from ..report.tables import certificate_text
from ..sky.certificate import certify


EXIT_OUTCOME = {"proved": 0, "refuted": 1, "undecided": 3}


def cmd_certify(args):
    if args.json:
        check_output_file(args.json, "--json", inputs=[args.dir, *([args.camera] if args.camera else [])])
    if args.finest is not None and args.finest > args.cell:
        raise StarsieveError(f"--finest = {args.finest:g} must not exceed --cell = {args.cell:g}")
    camera = read_camera(args.camera) if args.camera else None  # its detector as calibrated, over the build's catalog
    build = open_run(args.dir, "build")
    sensor = build.sensor
    try:
        cert = certify(build.catalog, sensor, min_stars=args.min_stars, cell_deg=args.cell, finest_deg=args.finest,
                       camera=camera)
    except MemoryError:  # a budget ran out before a decision: undecided, not bad input (and nothing written)
        k = args.min_stars or sensor.min_stars
        print(f"undecided: the machine's memory ran out before the certificate decided {k} stars (try a coarser "
              "--cell)")
        return EXIT_OUTCOME["undecided"]
    print(certificate_text(cert, sensor, camera))
    if args.json:
        write_file(args.json, json_bytes({"build": str(args.dir), "catalog_sha256": build.report["outputs"]
                                          ["catalog.csv"]["sha256"], "stars": len(build.catalog), **cert}))
    return EXIT_OUTCOME[cert["outcome"]]
