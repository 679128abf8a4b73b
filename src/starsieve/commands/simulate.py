"""``starsieve simulate``: frames (centroids) or images from the full source catalog, with their truth."""

from __future__ import annotations

from pathlib import Path

from ..errors import StarsieveError
from ..identify.frames import frames_csv_bytes, truth_json_bytes, truth_path
from ..identify.simulate import simulate_frames
from ..images.read import MAX_PIXELS
from ..images.render import image_file_bytes, render_frames, truth_record
from ..io.outputs import json_bytes
from ..io.rundir import check_output_file, claim, open_run, write_files
from ..sensor import Sensor
from .cameras import detection_of, image_model_of, taken_with
from .common import Progress, catalog_inputs, counted, load_catalog_args, require, source_inputs

__all__ = ["cmd_simulate"]

IMAGE_TRUTH_VERSION = 2  # version 1 held a pinhole camera and the lens in the image model apart


def _source(args):
    """(truth sky at the epoch, sensor the frames are for, provenance, the band of the camera the build was
    made for or None) of a build directory or a catalog."""
    given = args.columns or args.source_epoch is not None or args.ra_unit != "deg" or args.epoch is not None
    if Path(args.source).is_dir():
        if given:
            raise StarsieveError("--columns, --ra-unit, --source-epoch and --epoch do not apply to a build "
                                 "directory: its source and epoch are the build's")
        build = open_run(args.source, "build")
        sky = build.source_catalog()
        prov = {"source": build.report["input"]["source"], "source_sha256": build.report["input"]["sha256"],
                "build": str(args.source)}
        return sky, build.sensor, prov, build.report["parameters"].get("camera")
    args.catalog = args.source
    if args.epoch is None:
        args.epoch = 2000.0
    source, sky = load_catalog_args(args)
    return sky, Sensor(), {"source": source.source, "source_sha256": source.source_sha256}, None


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


def _simulate_images(args, sky, camera, prov):
    require("tifffile" if args.image_format == "tiff" else "astropy", "images", "writing images")
    if camera.width_px * camera.height_px > MAX_PIXELS:
        raise StarsieveError(f"--width x --height: {camera.width_px} x {camera.height_px} pixels is more than the "
                             f"{MAX_PIXELS / 2 ** 20:.0f} megapixels an image may have")
    model = image_model_of(args, camera if args.camera else None)
    names = [f"frame_{k:06d}.{'tif' if args.image_format == 'tiff' else 'fits'}" for k in range(args.frames)]
    head = {"format": "starsieve image truth", "version": IMAGE_TRUTH_VERSION, "camera": camera.record(),
            "model": model.record(), "seed": int(args.seed), **prov}
    with claim(args.images_out, "images", inputs=_source_inputs(args), flag="--images") as run, Progress() as progress:
        frames = render_frames(sky, camera, model, args.frames, seed=args.seed, progress=progress)
        run.commit(_LazyImages(frames, names, args.image_format, head))
    print(f"wrote {args.images_out}: {counted(args.frames, args.image_format.upper() + ' image')} of {camera.width_px} x "
          f"{camera.height_px} px and truth.json ({_camera_words(camera)}, PSF sigma {model.psf_sigma_px:g} px)")
    return 0


def _camera_words(camera):
    words = f"camera {camera.fov_x_deg:.4g} x {camera.fov_y_deg:.4g} deg, focal {camera.focal_px:.1f} px"
    if not camera.is_pinhole:
        words += (f", principal point ({camera.cx_px:+g}, {camera.cy_px:+g}) px, k1 {camera.k1:+g}"
                  + (f", k2 {camera.k2:+g}" if camera.k2 else ""))
    if camera.color_term:
        words += f", band V {camera.color_term:+g} (B-V)"
    return words


def cmd_simulate(args):
    if (args.out is None) == (args.images_out is None):
        raise StarsieveError("give one of --out FRAMES.csv (centroids) or --images OUTDIR (images)")
    if args.images_out is None:
        out = check_output_file(args.out, inputs=_source_inputs(args))
        check_output_file(truth_path(out), inputs=_source_inputs(args))
    sky, sensor, prov, band = _source(args)
    camera = taken_with(args, sensor, band)
    if camera.color_term:
        prov["band_color_term"] = camera.color_term
    if args.images_out is not None:
        return _simulate_images(args, sky, camera, prov)
    det = detection_of(args)
    with Progress() as progress:
        frames = simulate_frames(sky, camera, det, args.frames, seed=args.seed, provenance=prov, progress=progress)
    data = frames_csv_bytes(frames)
    write_files(out.parent if str(out.parent) else ".", {out.name: data,
                                                         truth_path(out).name: truth_json_bytes(frames, data)})
    n = frames.offsets[-1]
    print(f"wrote {out} ({counted(len(frames), 'frame')}, {counted(n, 'centroid')}, {n / len(frames):.1f} per frame) and "
          f"{truth_path(out)}")
    mag = "V" if camera.sees_v else "band"
    print(f"truth sky: {prov['source']} to {mag} {det.faintest_mag(camera):.2f} ({frames.provenance['truth_stars']} "
          f"stars); detection limit {mag} {camera.detection_limit_mag:g}; {_camera_words(camera)} on "
          f"{camera.width_px} x {camera.height_px} px")
    return 0
