"""Simulated star-sensor frames, from the full source catalog (never the navigation catalog).

For each frame: a boresight uniform on the sphere and a roll uniform in
[0, 360); the stars of the truth sky that land on the detector, or within
``blend_px`` of its edge, through the camera (:class:`~starsieve.camera.Camera`:
its focal length, principal point and lens, the camera the frames are taken
with, which the solver may know only roughly), each at its magnitude in the
camera's band; stars closer than ``blend_px`` merged into one image at their
flux-weighted mean (named by its brightest member, all members recorded, their
fluxes summed), and the images whose centre is off the detector dropped (a star
just off the edge still merges with its neighbour on it); each image detected
with the camera's probability Phi((limit - m) / width) of its total band
magnitude m; its measured magnitude m + N(0, mag_noise); the camera's centroid
noise N(0, sigma) on each axis; and a Poisson number (mean ``false_stars``) of
false stars, uniform on the detector, with magnitudes uniform between the
limit - 2 and the limit. Centroids come brightest first. Every draw comes from
one seed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..camera import Camera, band_of
from ..errors import ParameterError, check_fields
from ..seeding import generators
from ..sky.fields import FieldIndex
from ..sky.geometry import random_boresights
from .attitude import attitude_matrix

__all__ = ["Detection", "Frames", "simulate_frames", "truth_sky"]


@dataclass(frozen=True)
class Detection:
    """What a simulated frame adds to the stars its camera detects: magnitude noise (mag), false stars a frame
    (the mean of a Poisson count) and the distance within which stars blend into one centroid (pixels). The
    detection limit and the centroid noise are the camera's."""

    mag_noise: float = 0.1
    false_stars: float = 2.0
    blend_px: float = 2.0

    def __post_init__(self):
        check_fields(self, (("mag_noise", 0.0, 2.0), ("false_stars", 0.0, 1000.0), ("blend_px", 0.0, 100.0)))

    def faintest_mag(self, camera):
        """The faintest band magnitude that can be detected at all (6 sigma past the camera's limit)."""
        return camera.detection_limit_mag + 6.0 * camera.detection_width_mag + 4.0 * self.mag_noise


@dataclass
class Frames:
    """Centroids of many frames, grouped by frame, brightest first within a frame.

    ``offsets`` (frames + 1): frame k is rows offsets[k]:offsets[k+1] of
    ``x``, ``y`` (pixels) and ``mag`` (band); ``truth_id`` is each centroid's catalog
    id (0 for a false star; the brightest member of a blend); ``blends`` maps
    the row of a blended centroid to the ids of all its members;
    ``ra_deg``, ``dec_deg``, ``roll_deg`` the true attitude of each frame, ``camera`` the camera that took
    them (the truth: a solver may be told another).
    """

    offsets: np.ndarray
    x: np.ndarray
    y: np.ndarray
    mag: np.ndarray
    truth_id: np.ndarray
    ra_deg: np.ndarray
    dec_deg: np.ndarray
    roll_deg: np.ndarray
    camera: Camera
    detection: Detection
    provenance: dict
    blends: dict = field(default_factory=dict)
    numbers: np.ndarray = None  # each frame's number in its file (None: 0, 1, ...)

    def __len__(self):
        return int(self.offsets.size - 1)

    def attitudes(self):
        return attitude_matrix(self.ra_deg, self.dec_deg, self.roll_deg)

    def record(self):
        return {"frames": len(self), "camera": self.camera.record(), "detection": asdict(self.detection),
                **self.provenance}


def truth_sky(catalog, camera, detection):
    """The stars of the source catalog the camera could ever detect (band magnitude up to
    :meth:`Detection.faintest_mag`)."""
    return catalog.take(np.flatnonzero(band_of(catalog, camera) <= detection.faintest_mag(camera)))


def _blend(x, y, flux, ids, blend_px):
    """Merge centroids closer than ``blend_px`` (transitively) into their flux-weighted mean.

    Returns x, y, flux, the id of each merged centroid's brightest member, the
    ids of every member (a tuple per centroid; one id where nothing merged) and
    the merged centroid of each input."""
    n = x.size
    if n < 2 or blend_px <= 0:
        return x, y, flux, ids, [(int(i),) for i in ids], np.arange(n)
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    close = (dx * dx + dy * dy < blend_px * blend_px)
    if np.count_nonzero(close) == n:
        return x, y, flux, ids, [(int(i),) for i in ids], np.arange(n)
    group = np.arange(n)
    for _ in range(n):  # connected components by repeated min-label propagation
        new = np.min(np.where(close, group[None, :], n), axis=1)
        if np.array_equal(new, group):
            break
        group = new
    labels, inv = np.unique(group, return_inverse=True)
    f = np.bincount(inv, flux)
    bx, by = np.bincount(inv, flux * x) / f, np.bincount(inv, flux * y) / f
    brightest = np.full(labels.size, -1)
    order = np.argsort(-flux, kind="stable")
    for i in order[::-1]:
        brightest[inv[i]] = i
    members = [tuple(int(v) for v in ids[order][inv[order] == g]) for g in range(labels.size)]
    return bx, by, f, ids[brightest], members, inv


def simulate_frames(sky, camera, detection, n_frames, seed=0, provenance=None, progress=None):
    """:class:`Frames` of ``n_frames`` random attitudes over the truth ``sky`` (a Catalog at the wanted epoch);
    ``progress(done, total, stage)`` is told the frames done."""
    if not isinstance(n_frames, (int, np.integer)) or not 1 <= n_frames <= 10**7:
        raise ParameterError(f"frames = {n_frames!r} is out of range [1, 10000000]")
    if not isinstance(camera, Camera):
        raise ParameterError("camera must be a starsieve.Camera")
    sky = truth_sky(sky, camera, detection)
    band = band_of(sky, camera)
    rng_att, rng_det, rng_noise, rng_false, rng_fmag = generators(seed, 5)
    ra, dec = random_boresights(rng_att, n_frames)
    roll = rng_att.random(n_frames) * 360.0
    R = attitude_matrix(ra, dec, roll)
    edge = detection.blend_px  # a star just off the detector still merges with one just on it
    radius = min(camera.radius_deg + math.degrees(2.0 * edge / camera.focal_px) + 0.01, 89.0)
    xyz = sky.unit_vectors()
    index = FieldIndex(sky.ra_deg, sky.dec_deg, radius_deg=radius)
    offsets, idx = index.cone_batch(ra, dec, radius)
    owner = np.repeat(np.arange(n_frames), np.diff(offsets))
    d = np.einsum("kij,kj->ki", R[owner], xyz[idx])
    x, y, on = camera.project(d, margin_px=edge)
    owner, idx, x, y = owner[on], idx[on], x[on], y[on]
    # false detections (hot pixels, particle hits) on the detector, and the stars: what lies closer than the
    # blend distance makes one image, merged first (true fluxes); a star image is then detected by its total
    # brightness, as a sensor would; an image holding a false detection is always there
    n_false = rng_false.poisson(detection.false_stars, n_frames) if detection.false_stars else np.zeros(n_frames, int)
    fx = (rng_false.random(n_false.sum()) - 0.5) * camera.width_px
    fy = (rng_false.random(n_false.sum()) - 0.5) * camera.height_px
    fmag = camera.detection_limit_mag - 2.0 * rng_fmag.random(n_false.sum())
    f_owner = np.repeat(np.arange(n_frames), n_false)
    own = np.concatenate([owner, f_owner])
    order = np.argsort(own, kind="stable")
    own = own[order]
    ax, ay = np.concatenate([x, fx])[order], np.concatenate([y, fy])[order]
    aflux = np.concatenate([10.0 ** (-0.4 * band[idx]), 10.0 ** (-0.4 * fmag)])[order]
    aid = np.concatenate([sky.id[idx], np.full(f_owner.size, -1, np.int64)])[order]  # -1: a false detection
    starts = np.searchsorted(own, np.arange(n_frames + 1))
    parts = {k: [] for k in ("x", "y", "mag", "id", "own", "false")}
    members = []
    for k in range(n_frames):
        sl = slice(starts[k], starts[k + 1])
        bx, by, bf, bid, mem, _ = _blend(ax[sl], ay[sl], aflux[sl], aid[sl], detection.blend_px)
        parts["x"].append(bx)
        parts["y"].append(by)
        parts["mag"].append(-2.5 * np.log10(bf) if bf.size else bf)
        parts["id"].append(np.maximum(bid, 0))  # an image whose brightest member is false is a false star
        parts["own"].append(np.full(bx.size, k))
        parts["false"].append(np.array([-1 in m for m in mem], bool))
        members.extend(tuple(v for v in m if v >= 0) for m in mem)
        if progress and (k % 256 == 255 or k == n_frames - 1):
            progress(k % 256 + 1, n_frames, "frames")
    cat = {k: np.concatenate(v) if v else np.zeros(0) for k, v in parts.items()}
    sx, sy, smag = cat["x"].astype(float), cat["y"].astype(float), cat["mag"].astype(float)
    sid, sown, sfalse = cat["id"].astype(np.int64), cat["own"].astype(np.int64), cat["false"].astype(bool)
    p_detect = camera.detection_probability(smag)
    on = (np.abs(sx) <= camera.width_px / 2.0) & (np.abs(sy) <= camera.height_px / 2.0)  # images off the edge go
    keep = np.flatnonzero(on & (sfalse | (rng_det.random(sx.size) < p_detect)))
    sx, sy, smag, sid, sown, sfalse = sx[keep], sy[keep], smag[keep], sid[keep], sown[keep], sfalse[keep]
    members = [members[i] for i in keep.tolist()]
    if detection.mag_noise:
        smag = smag + np.where(sfalse, 0.0, rng_noise.normal(0.0, detection.mag_noise, smag.size))
    # every centroid of every frame, frame by frame, brightest (as measured) first
    order = np.lexsort((smag, sown))
    x, y, mag, truth = sx[order], sy[order], smag[order], sid[order]
    # a centroid may take the id of any star merged into it
    blends = {row: list(members[i]) for row, i in enumerate(order.tolist())
              if len(members[i]) > 1 or (members[i] and truth[row] == 0)}
    out_off = np.searchsorted(sown[order], np.arange(n_frames + 1)).astype(np.int64)
    if camera.centroid_noise_px:
        x = x + rng_noise.normal(0.0, camera.centroid_noise_px, x.size)
        y = y + rng_noise.normal(0.0, camera.centroid_noise_px, y.size)
    prov = dict(provenance or {}, seed=int(seed), truth_stars=len(sky))
    return Frames(out_off, x, y, mag, truth, ra, dec, roll, camera, detection, prov, blends)
