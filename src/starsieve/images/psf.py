"""The width of an image's stars: the Gaussian sigma of its point-spread function, in pixels.

Each of the ``PSF_STARS`` brightest unsaturated stars at least ``PSF_HALF`` pixels from the edge is fitted
in its (2 PSF_HALF + 1)^2 stamp by a circular Gaussian integrated over each pixel (as images.render draws a
star: the optics' sigma, not the pixels' added to it) with a constant sky (light, centre, sigma, sky; scipy's
least squares); the image's PSF is the median sigma of the fits that converge inside the stamp. A
calibration keeps the median over its images (``Camera.psf_sigma_px``): what the camera blurs together sets
the close pairs it cannot tell apart (:mod:`starsieve.screening.close_pair_rule`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["psf_sigma_px", "PSF_STARS", "PSF_HALF"]

PSF_STARS = 9  # the brightest stars fitted (as the C finder's frame PSF: FRAME_PSF_STARS)
PSF_HALF = 6  # a stamp's half width, pixels
SIGMA_RANGE = (0.2, 0.6 * PSF_HALF)  # a fit outside is not a star's PSF (a hot pixel, a blend, the sky)


def _fit(stamp, x0, y0):
    """(sigma, ok) of a circular Gaussian plus sky fitted to ``stamp`` from the centre (x0, y0)."""
    from scipy.optimize import least_squares  # scipy, when a PSF is fitted
    from scipy.special import erf

    sky0 = float(np.median(np.concatenate([stamp[0], stamp[-1], stamp[:, 0], stamp[:, -1]])))
    amp0 = float(stamp.max() - sky0)
    if not amp0 > 0.0:
        return 0.0, False

    cols, rows = np.arange(stamp.shape[1], dtype=float), np.arange(stamp.shape[0], dtype=float)

    def resid(p):  # the light of a Gaussian of total a over each pixel, as images.render draws a star
        a, x, y, s, b = p
        r = np.sqrt(2.0) * s
        gx = 0.5 * (erf((cols + 0.5 - x) / r) - erf((cols - 0.5 - x) / r))
        gy = 0.5 * (erf((rows + 0.5 - y) / r) - erf((rows - 0.5 - y) / r))
        return (a * np.outer(gy, gx) + b - stamp).ravel()

    amp0 *= 2.0 * np.pi * 1.2 ** 2  # the peak's light spread over the starting PSF
    fit = least_squares(resid, [amp0, x0, y0, 1.2, sky0], x_scale=[amp0, 1.0, 1.0, 1.0, max(abs(sky0), 1.0)],
                        bounds=([0.0, 0.0, 0.0, 0.1, -np.inf], [np.inf, stamp.shape[1] - 1.0, stamp.shape[0] - 1.0,
                                                              2.0 * PSF_HALF, np.inf]))
    a, x, y, s, _ = fit.x
    ok = fit.success and SIGMA_RANGE[0] <= s <= SIGMA_RANGE[1] and abs(x - x0) < 1.5 and abs(y - y0) < 1.5
    return float(s), bool(ok)


def psf_sigma_px(pixels, found):
    """The PSF sigma (pixels) of an image (a 2-D array) from its :class:`~starsieve.images.stars.FoundStars`,
    or None when no bright star fits (module doc)."""
    pix = np.asarray(pixels, dtype=np.float64)
    h, w = pix.shape
    sigmas = []
    for k in range(len(found)):
        if len(sigmas) == PSF_STARS:
            break
        if found.saturated[k]:
            continue
        cx, cy = float(found.x[k]) + (w - 1) / 2.0, float(found.y[k]) + (h - 1) / 2.0
        i, j = int(round(cy)), int(round(cx))
        if not (PSF_HALF <= i < h - PSF_HALF and PSF_HALF <= j < w - PSF_HALF):
            continue
        stamp = pix[i - PSF_HALF:i + PSF_HALF + 1, j - PSF_HALF:j + PSF_HALF + 1]
        s, ok = _fit(stamp, cx - (j - PSF_HALF), cy - (i - PSF_HALF))
        if ok:
            sigmas.append(s)
    return float(np.median(sigmas)) if sigmas else None
