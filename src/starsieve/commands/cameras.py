"""The camera a command's arguments describe: the one :class:`~starsieve.camera.Camera` that simulate, solve
and identify hand to every stage, from a camera file or from the flags."""

from __future__ import annotations

import dataclasses
import math
import sys

from ..camera import Camera, field_deg, focal_px, read_camera
from ..errors import StarsieveError
from ..numbers import parse_float

__all__ = ["pinhole_of", "camera_fov", "check_fov_height", "taken_with", "detection_of", "image_model_of", "LENS_FLAGS", "parse_principal_point"]

#: The flags that say what a camera file says: refused beside --camera (its values would be applied twice).
LENS_FLAGS = (("--fov", "fov"), ("--height", "height"), ("--detect-mag", "detect_mag"),
              ("--detect-sigma", "detect_sigma"), ("--centroid-noise", "centroid_noise"), ("--k1", "k1"),
              ("--k2", "k2"), ("--principal-point", "principal_point"), ("--color-term", "color_term"))


FOV_HEIGHT_TOLERANCE = 0.01  # FY of --fov FXxFY against a detector's given height: square pixels, to 1%


def camera_fov(text):
    """(FX, FY or None): a camera's --fov, F across its width or FXxFY (FY None when one number is given); the
    one grammar of every command's camera field (a circle is no camera's)."""
    from ..sensor import parse_fov

    fx, fy, shape = parse_fov(text)
    if shape == "circle":
        raise StarsieveError(f"--fov = {text!r}: a camera's field is a rectangle, FXxFY (or F across)")
    return fx, (fy if "x" in str(text).lower() else None)


def check_fov_height(text, fx, fy, width, height, whose):
    """Refuse --fov FXxFY whose FY is not what a detector ``width`` x ``height`` px (``whose``: what gives that
    size) sees at FX across, square pixels, to FOV_HEIGHT_TOLERANCE: both numbers are used, or refused."""
    if fy is None:
        return
    implied = field_deg(focal_px(fx, width), height)
    if abs(implied - fy) > FOV_HEIGHT_TOLERANCE * fy:
        raise StarsieveError(f"--fov = {text!r}: {whose} {width} x {height} px, over which a field {fx:g} deg across "
                             f"is {implied:.4g} deg high (square pixels), not {fy:g}; give --fov {fx:g}, or "
                             f"{fx:g}x{implied:.4g}")


def pinhole_of(fov, width, height, base=None):
    """The pinhole camera of ``--fov`` (else the ``base`` sensor's field, else 15 x 15) on ``width`` pixels
    (``height``: from the aspect unless given, when --fov's FY must agree with it)."""
    if fov:
        fx, fy = camera_fov(fov)
        if height is not None:
            check_fov_height(fov, fx, fy, width, height, "--width and --height give")
        fy = fx if fy is None and height is None else fy
    else:
        fx, fy = (base.fov_x_deg, base.fov_y_deg) if base else (15.0, 15.0)
    return Camera.of_field(fx, fy, width_px=width, height_px=height)


def parse_principal_point(text):
    """'CX,CY' (pixels from the image centre) -> (cx, cy)."""
    try:
        cx, cy = (parse_float(v) for v in str(text).split(","))
    except ValueError:
        raise StarsieveError(f"--principal-point = {text!r} is not CX,CY in pixels (e.g. 12,-8)") from None
    if not (math.isfinite(cx) and math.isfinite(cy)):
        raise StarsieveError(f"--principal-point = {text!r} is not two finite numbers")
    return cx, cy


def _given(args, camera_fov):
    return [flag for flag, name in LENS_FLAGS if getattr(args, name, None) is not None and
            (camera_fov or name != "fov")] + (["--width"] if getattr(args, "width", 1024) != 1024 else [])


def taken_with(args, sensor, band=None, camera_fov=True):
    """The camera frames or images are taken with: ``--camera``'s, or the flags' over the ``sensor``'s field
    (``--fov`` when ``camera_fov``: the camera's own; the detection limit the sensor's), its band ``band``
    (the record of the camera a build was made for: color_term, mean_bv, system) unless --color-term says
    otherwise; its focal length ``--focal-error`` from the nominal one."""
    if getattr(args, "camera", None):
        given = _given(args, camera_fov)
        if given:
            verb, it = ("does", "it") if len(given) == 1 else ("do", "them")
            raise StarsieveError(f"{', '.join(given)} {verb} not apply with --camera: the camera file gives {it}")
        camera = read_camera(args.camera)
    else:
        nominal = pinhole_of(args.fov if camera_fov else None, args.width, args.height, sensor)
        cx, cy = parse_principal_point(args.principal_point) if getattr(args, "principal_point", None) else (0.0, 0.0)
        band = band or {}
        color = getattr(args, "color_term", None)
        try:
            camera = nominal.replace(
                cx_px=cx, cy_px=cy, k1=getattr(args, "k1", None) or 0.0, k2=getattr(args, "k2", None) or 0.0,
                color_term=band.get("color_term", 0.0) if color is None else color,
                mean_color=band.get("mean_bv", 0.0), system=band.get("system", "V, B-V"),
                detection_limit_mag=args.detect_mag if args.detect_mag is not None else sensor.detect_mag,
                detection_width_mag=args.detect_sigma if args.detect_sigma is not None else 0.2,
                centroid_noise_px=args.centroid_noise if args.centroid_noise is not None else 0.3)
        except StarsieveError as exc:
            raise StarsieveError(f"the camera of these flags: {exc}") from None
    if args.focal_error:
        camera = camera.replace(focal_px=camera.focal_px * (1.0 + args.focal_error))
    return camera


def detection_of(args):
    """What simulated frames add to the camera's stars: magnitude noise, false stars, blends."""
    from ..identify.simulate import Detection

    return Detection(mag_noise=args.mag_noise, false_stars=args.false_stars, blend_px=args.blend)


EXPOSURE_FLAGS = (("--psf-sigma", "psf_sigma", "psf_sigma_px"), ("--zero-point", "zero_point", "zero_point_e"),
                  ("--sky", "sky", "sky_e"), ("--read-noise", "read_noise", "read_noise_e"))


def image_model_of(args, camera=None):
    """The exposure of simulated images: the flags' over ImageModel's defaults; with ``camera`` (a camera file's),
    that camera's own (:func:`~starsieve.images.render.camera_exposure`: its PSF, zero point and a sky at its
    detection limit), each flag given overriding it, and said."""
    from ..images.render import ImageModel, camera_exposure

    given = {field: getattr(args, name) for _, name, field in EXPOSURE_FLAGS if getattr(args, name, None) is not None}
    base = ImageModel(hot_pixels=args.hot_pixels, cosmic_rays=args.cosmic_rays,
                      **({k: v for k, v in given.items() if k == "read_noise_e"}))
    if camera is None:
        return dataclasses.replace(base, **given)
    model = camera_exposure(camera, base)
    over = [flag for flag, name, _ in EXPOSURE_FLAGS if getattr(args, name, None) is not None]
    if over:
        print(f"starsieve: note: {', '.join(over)} {'overrides' if len(over) == 1 else 'override'} the exposure of "
              f"the camera file (PSF, zero point, the sky of its detection limit)", file=sys.stderr)
    return dataclasses.replace(model, **given)
