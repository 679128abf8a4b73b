"""The close-pair distance of a sensor: from its detector, or the paper's 1 deg for the paper's sensor.

Seed 000 drops the fainter star of every pair closer than 1 deg, a rule set for its 15 x 15 deg field on a
1024 px detector. What the rule must keep out are the pairs a camera cannot tell apart, and they are a few of
its pixels apart, not a fixed angle: an 8 deg field with the 1 deg rule empties fields the sky fills. Two
stars are one to the star tracker when

- the detector sees one blob: closer than ``BLEND_FWHM`` full widths at half maximum of its PSF (two equal
  Gaussian stars 2 FWHM apart dip to 12% of their peak between them; a fainter companion blends further
  out, which the second distance covers), or
- the matcher confuses them: closer than twice its match radius at its noisiest rung
  (:func:`starsieve.identify.matcher.widest_match_radius_px`), where one centroid could claim either.

The distance is the larger of the two, in the detector's pixels at the centre of the field (the largest
angle a pixel spans in a pinhole camera), so no two stars of the catalog are confused by this camera. It
is stated in the build's record with what it came from (:func:`close_pair_rule`).
"""

from __future__ import annotations

import math

from ..camera import focal_px as focal_of_field
from ..errors import ParameterError
from ..identify.options import MATCHER_DEFAULTS, widest_match_radius_px

__all__ = ["close_pair_rule", "camera_detector", "PAPER_MIN_SEP_DEG", "PAPER_FOV_DEG", "DETECTOR_WIDTH_PX", "BLEND_FWHM",
           "DEFAULT_PSF_SIGMA_PX"]

PAPER_MIN_SEP_DEG = 1.0  # seed 000's close-pair threshold ...
PAPER_FOV_DEG = (15.0, 15.0)  # ... for its sensor's field ...
DETECTOR_WIDTH_PX = 1024  # ... on its detector: the width a sensor given no detector has
BLEND_FWHM = 2.0  # two stars closer than this many FWHM of the PSF are one detection
DEFAULT_PSF_SIGMA_PX = 1.0  # a PSF no calibration measured: the simulator's (images.render.RenderModel)
FWHM_PER_SIGMA = 2.0 * math.sqrt(2.0 * math.log(2.0))
MAX_MIN_SEP_DEG = 10.0  # the widest close-pair threshold a Sensor takes


def close_pair_rule(fov_x_deg, fov_y_deg, given_deg=None, width_px=None, focal_px=None, psf_sigma_px=None,
                    centroid_noise_px=None):
    """The close-pair distance and what it came from, a dict with ``min_sep_deg`` and ``rule``:

    - ``given``: ``given_deg`` (``--min-sep``), as given;
    - ``paper``: the paper's 1 deg, for the paper's sensor: its 15 x 15 deg field on its 1024 px detector;
    - ``detector``: the larger of the blend and confusion distances (module doc) of the detector: a camera's
      ``focal_px`` and ``width_px``, else ``width_px`` pixels across ``fov_x_deg`` (default
      DETECTOR_WIDTH_PX, the paper's), its PSF (``psf_sigma_px``, default the simulator's) and centroid
      noise (default the matcher's).
    """
    if given_deg is not None:
        return {"rule": "given", "min_sep_deg": float(given_deg)}
    if width_px in (None, DETECTOR_WIDTH_PX) and focal_px is None and (fov_x_deg, fov_y_deg) == PAPER_FOV_DEG:
        return {"rule": "paper", "min_sep_deg": PAPER_MIN_SEP_DEG}
    width = int(width_px or DETECTOR_WIDTH_PX)
    if focal_px is None:
        focal_px = focal_of_field(fov_x_deg, width)
    pixel_deg = math.degrees(1.0 / focal_px)
    psf_from = "camera" if psf_sigma_px is not None else "default"
    sigma = float(psf_sigma_px if psf_sigma_px is not None else DEFAULT_PSF_SIGMA_PX)
    noise = float(centroid_noise_px if centroid_noise_px is not None else MATCHER_DEFAULTS["centroid_noise_px"])
    blend_px = BLEND_FWHM * FWHM_PER_SIGMA * sigma
    confusion_px = 2.0 * widest_match_radius_px(noise)
    sep_px = max(blend_px, confusion_px)
    if sep_px * pixel_deg > MAX_MIN_SEP_DEG:  # what the sensor's close-pair threshold may be
        raise ParameterError(f"pixels of {3600 * pixel_deg:.4g} arcsec, so the stars the detector "
                             f"cannot tell apart ({sep_px:.3g} px) are {sep_px * pixel_deg:.3g} deg apart, past the "
                             f"{MAX_MIN_SEP_DEG:g} deg a close-pair rule may be: a wider detector (or --min-sep)")
    return {"rule": "detector", "min_sep_deg": round(sep_px * pixel_deg, 6), "pixel_arcsec": round(3600 * pixel_deg, 4),
            "width_px": width, "psf_sigma_px": round(sigma, 4), "psf_from": psf_from,
            "blend_px": round(blend_px, 3), "centroid_noise_px": round(noise, 4),
            "confusion_px": round(confusion_px, 3), "min_sep_px": round(sep_px, 3)}


def camera_detector(camera):
    """The keywords of :func:`close_pair_rule` a :class:`~starsieve.camera.Camera` gives: its detector, focal
    length, PSF (when a calibration measured it) and centroid noise."""
    return {"width_px": camera.width_px, "focal_px": camera.focal_px, "psf_sigma_px": camera.psf_sigma_px,
            "centroid_noise_px": camera.centroid_noise_px}
