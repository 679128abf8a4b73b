"""Simulated night-sky images, from the full source catalog, with their truth.

Each frame: a boresight uniform on the sphere and a roll uniform in [0, 360) (the same draws as
:func:`~starsieve.identify.simulate.simulate_frames` for the same seed); every star of the sky through the
camera (:class:`~starsieve.camera.Camera`: its focal length, principal point and lens k1, k2, the camera the
images are taken with); its light ``zero_point_e`` 10^(-0.4 m) electrons, m its magnitude in the camera's
band (V + c (B-V), the mean colour for a star without one), in a Gaussian PSF of ``psf_sigma_px``
integrated over each pixel; a sky of ``sky_e`` electrons a pixel; photon
(Poisson) noise on all of it, read noise (Gaussian, ``read_noise_e``); ``hot_pixels`` of the detector (the
same pixels in every frame: they belong to the camera) and ``cosmic_rays`` a frame (short streaks); then
ADU = bias + electrons / gain, clipped at the 16-bit ceiling (saturation). Every draw comes from the seed,
so the same inputs give the same bytes.

Defaults: a star of V 6.5 is about 6 sigma above the sky over its PSF (3.6 sigma in its brightest pixel:
the finder finds most stars to V 6), V 0 fills the brightest pixel to about a third of the well, and V -1
saturates.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass

import numpy as np

from ..camera import Camera, band_of
from ..errors import ParameterError, check_fields
from ..io.astropy_warnings import astropy_module
from ..identify.attitude import attitude_matrix
from ..seeding import generators
from ..sky.fields import FieldIndex
from ..sky.geometry import random_boresights

__all__ = ["ImageModel", "RenderedFrame", "render_frames", "camera_exposure"]

ADU_MAX = 65535


@dataclass(frozen=True)
class ImageModel:
    """The exposure of simulated images (electrons, pixels, ADU): what the camera's model does not hold."""
    psf_sigma_px: float = 1.0
    zero_point_e: float = 1.0e5
    sky_e: float = 100.0
    read_noise_e: float = 5.0
    gain_e_per_adu: float = 1.0
    bias_adu: float = 500.0
    hot_pixels: int = 20
    cosmic_rays: float = 2.0
    faintest_mag: float = 8.0

    def __post_init__(self):
        check_fields(self, (("psf_sigma_px", 0.3, 20.0), ("zero_point_e", 1.0, 1e12), ("sky_e", 0.0, 1e6),
                            ("read_noise_e", 0.0, 1e4), ("gain_e_per_adu", 0.01, 1e4), ("bias_adu", 0.0, 1e4),
                            ("hot_pixels", 0, 100000), ("cosmic_rays", 0.0, 1000.0), ("faintest_mag", -2.0, 25.0)))

    def record(self):
        return asdict(self)


#: what the exposure of a camera is fitted to: the star finder's defaults (images.stars.StarFinder, ss_find.c)
FINDER_THRESHOLD_SIGMA = 3.0  # a detection pixel: its filtered excess past this many times the filtered noise
FINDER_MIN_PIXELS = 3  # a star: this many detection pixels at least
FILTER_KERNEL = np.array([[1.0, 2.0, 1.0], [2.0, 4.0, 2.0], [1.0, 2.0, 1.0]]) / 16.0  # ss_find.c's matched filter
FILTER_NOISE = float(np.sqrt(np.sum(FILTER_KERNEL ** 2)))  # the filtered noise over the pixel noise: 0.375


def _detection_peak(sigma_px, phases=5):
    """What a star of unit light must bring past the finder's noise to be seen half the time: the finder keeps a
    star whose FINDER_MIN_PIXELS-th brightest pixel passes FINDER_THRESHOLD_SIGMA noise raw (fewer read as no
    width: a hot pixel) and, through its 3 x 3 filter, FILTER_NOISE times that; the smaller of those pixels'
    light over its threshold's multiple of the noise, for a Gaussian of ``sigma_px`` integrated over each pixel,
    the median over ``phases`` x ``phases`` sub-pixel places. The noise at which a star of flux F is seen half
    the time is F times this."""
    half = int(math.ceil(4.0 * sigma_px)) + 2
    raw_k, filt_k = [], []
    for fx in (np.arange(phases) + 0.5) / phases - 0.5:
        for fy in (np.arange(phases) + 0.5) / phases - 0.5:
            _, _, stamp = _psf_stamp(fx, fy, 1.0, sigma_px, half)
            pad = np.pad(stamp, 1)
            filt = sum(FILTER_KERNEL[a, b] * pad[a:a + stamp.shape[0], b:b + stamp.shape[1]]
                       for a in range(3) for b in range(3))
            raw_k.append(np.sort(stamp.ravel())[::-1][FINDER_MIN_PIXELS - 1])
            filt_k.append(np.sort(filt.ravel())[::-1][FINDER_MIN_PIXELS - 1])
    return min(float(np.median(raw_k)), float(np.median(filt_k)) / FILTER_NOISE) / FINDER_THRESHOLD_SIGMA


SKY_ADU = 2000.0  # where a camera's rendered sky sits above the bias: room for its stars in 16 bits


def camera_exposure(camera, model=None):
    """The :class:`ImageModel` that renders ``camera`` as camera.json gives it (``model``'s other settings kept):
    its PSF (``psf_sigma_px``, where calibrated); a band-0 star of 10^(-0.4 zero_point) ADU, so that the finder's
    instrument magnitudes are the camera's; and the noise that puts the star finder's half-detection at the
    camera's ``detection_limit_mag`` (:func:`_detection_peak`). The noise is the sky's (Poisson)
    and the read noise, with a gain that puts the sky SKY_ADU above the bias. A camera without a zero point (0:
    not calibrated) keeps ``model``'s exposure, its PSF taken where it has one."""
    model = model or ImageModel()
    psf = camera.psf_sigma_px if camera.psf_sigma_px is not None else model.psf_sigma_px
    if not camera.zero_point:
        return dataclasses.replace(model, psf_sigma_px=float(psf))
    limit_adu = 10.0 ** (-0.4 * (camera.zero_point + camera.detection_limit_mag))
    sigma_adu = limit_adu * _detection_peak(psf)
    read = model.read_noise_e
    # (g sigma)^2 = g SKY_ADU + read^2: the gain g (electrons an ADU) of a sky SKY_ADU up with that noise
    gain = (SKY_ADU + math.sqrt(SKY_ADU ** 2 + 4.0 * sigma_adu ** 2 * read ** 2)) / (2.0 * sigma_adu ** 2)
    zp_e, sky = gain * 10.0 ** (-0.4 * camera.zero_point), gain * SKY_ADU
    faintest = max(model.faintest_mag, min(camera.detection_limit_mag + 2.5, 25.0))  # the detection curve whole
    try:
        return dataclasses.replace(model, psf_sigma_px=float(psf), zero_point_e=float(zp_e), sky_e=float(sky),
                                   gain_e_per_adu=float(gain), faintest_mag=float(faintest))
    except ParameterError as exc:
        raise ParameterError(f"camera: its zero point {camera.zero_point:g} and detection limit "
                             f"{camera.detection_limit_mag:g} make no image this renders ({exc})") from None


@dataclass(frozen=True)
class RenderedFrame:
    """One simulated image: ``pixels`` (height, width) uint16, the true attitude, and the stars drawn (those
    whose PSF reaches the detector, a few just off its edge): ``ids``, ``x``, ``y`` (true positions, pixels,
    origin at the centre) and ``vmag`` (the catalog's magnitude), brightest first."""
    pixels: np.ndarray
    ra_deg: float
    dec_deg: float
    roll_deg: float
    ids: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vmag: np.ndarray


def _psf_stamp(x0, y0, flux, sigma, half):
    """A star's electrons on the pixels around it: the Gaussian integrated over each pixel (erf)."""
    from scipy.special import erf  # scipy, when an image is rendered

    cx, cy = int(round(x0)), int(round(y0))
    xs = np.arange(cx - half, cx + half + 1)
    ys = np.arange(cy - half, cy + half + 1)
    s = sigma * math.sqrt(2.0)
    gx = 0.5 * (erf((xs + 0.5 - x0) / s) - erf((xs - 0.5 - x0) / s))
    gy = 0.5 * (erf((ys + 0.5 - y0) / s) - erf((ys - 0.5 - y0) / s))
    return xs, ys, flux * np.outer(gy, gx)


def _hot_pixels(camera, model, rng):
    """The detector's hot pixels: (row, col, ADU above the bias), the same in every frame of a run."""
    n = int(model.hot_pixels)
    return (rng.integers(0, camera.height_px, n), rng.integers(0, camera.width_px, n),
            rng.uniform(2000.0, 30000.0, n))


def render_frames(sky, camera, model, n_frames, seed=0, progress=None):
    """Yield :class:`RenderedFrame` for ``n_frames`` random attitudes over ``sky`` (a Catalog at the wanted
    epoch), one at a time (an image is megabytes: a run of thousands is never held whole)."""
    if not isinstance(camera, Camera):
        raise ParameterError("camera must be a Camera")
    if not isinstance(n_frames, (int, np.integer)) or not 1 <= n_frames <= 10**7:
        raise ParameterError(f"frames = {n_frames!r} is out of range [1, 10000000]")
    band = band_of(sky, camera)
    keep = np.flatnonzero(band <= model.faintest_mag)
    sky, band = sky.take(keep), band[keep]
    rng_att, rng_noise, rng_cr, rng_hot = generators(seed, 4)
    ra, dec = random_boresights(rng_att, n_frames)
    roll = rng_att.random(n_frames) * 360.0
    R = attitude_matrix(ra, dec, roll)
    w, h = camera.width_px, camera.height_px
    half = int(math.ceil(5.0 * model.psf_sigma_px)) + 1
    radius = min(camera.radius_deg + math.degrees(2.0 * half / camera.focal_px) + 0.05, 89.0)
    xyz = sky.unit_vectors()
    vmag = np.asarray(sky.vmag, float)
    ids = np.asarray(sky.id, np.int64)
    index = FieldIndex(sky.ra_deg, sky.dec_deg, radius_deg=radius)
    hot_r, hot_c, hot_v = _hot_pixels(camera, model, rng_hot)
    offsets, idx = index.cone_batch(ra, dec, radius)
    for k in range(n_frames):
        near = idx[offsets[k]:offsets[k + 1]]
        x, y, on = camera.project(xyz[near] @ R[k].T, margin_px=half)
        near, x, y = near[on], x[on], y[on]
        # pixel coordinates: column x + (w - 1) / 2, row y + (h - 1) / 2 (the frame convention's centre)
        col, row = x + (w - 1) / 2.0, y + (h - 1) / 2.0
        pad = 2 * half  # a star up to half off the edge, and its stamp
        electrons = np.full((h + 2 * pad, w + 2 * pad), float(model.sky_e))
        flux = model.zero_point_e * 10.0 ** (-0.4 * band[near])
        for cx, cy, fl in zip(col.tolist(), row.tolist(), flux.tolist()):
            xs, ys, stamp = _psf_stamp(cx, cy, fl, model.psf_sigma_px, half)
            electrons[ys[0] + pad:ys[-1] + pad + 1, xs[0] + pad:xs[-1] + pad + 1] += stamp
        electrons = electrons[pad:pad + h, pad:pad + w]
        counts = rng_noise.poisson(electrons).astype(np.float64)
        if model.read_noise_e:
            counts += rng_noise.normal(0.0, model.read_noise_e, counts.shape)
        adu = model.bias_adu + counts / model.gain_e_per_adu
        adu[hot_r, hot_c] += hot_v
        for _ in range(rng_cr.poisson(model.cosmic_rays) if model.cosmic_rays else 0):  # short straight streaks
            length = int(rng_cr.integers(1, 7))
            r0, c0 = rng_cr.integers(0, h), rng_cr.integers(0, w)
            ang = rng_cr.uniform(0.0, math.pi)
            rr = np.clip(np.round(r0 + np.arange(length) * math.sin(ang)).astype(int), 0, h - 1)
            cc = np.clip(np.round(c0 + np.arange(length) * math.cos(ang)).astype(int), 0, w - 1)
            adu[rr, cc] += rng_cr.uniform(3000.0, 20000.0)
        pixels = np.clip(np.rint(adu), 0, ADU_MAX).astype(np.uint16)
        o = np.lexsort((ids[near], vmag[near]))  # every star drawn, those just off the edge whose light is on too
        yield RenderedFrame(pixels, float(ra[k]), float(dec[k]), float(roll[k]), ids[near][o], x[o], y[o],
                            vmag[near][o])
        if progress and (k % 64 == 63 or k == n_frames - 1):
            progress(k % 64 + 1, n_frames, "images")


IMAGE_FORMATS = ("tiff", "fits")


def image_file_bytes(pixels, fmt="tiff"):
    """A 16-bit image as the bytes of a TIFF (tifffile, no date or software tag) or FITS (astropy: BZERO
    32768, the standard's unsigned 16 bits) file: the same pixels give the same bytes."""
    import io

    buf = io.BytesIO()
    if fmt == "tiff":
        import tifffile

        tifffile.imwrite(buf, pixels, photometric="minisblack", metadata=None, software=False)
    elif fmt == "fits":
        fits = astropy_module("astropy.io.fits")

        fits.PrimaryHDU(pixels).writeto(buf)
    else:
        raise ParameterError(f"image format {fmt!r} is not one of {', '.join(IMAGE_FORMATS)}")
    return buf.getvalue()


def truth_record(frame, name):
    """A rendered frame's truth, as the truth file of a simulated image run lists it."""
    return {"image": name, "ra_deg": round(frame.ra_deg, 9), "dec_deg": round(frame.dec_deg, 9),
            "roll_deg": round(frame.roll_deg, 9), "ids": frame.ids.tolist(),
            "x": [round(v, 4) for v in frame.x.tolist()], "y": [round(v, 4) for v in frame.y.tolist()],
            "vmag": [round(v, 3) for v in frame.vmag.tolist()]}
