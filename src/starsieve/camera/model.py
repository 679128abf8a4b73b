"""The one model of a star camera: its detector, its lens, the brightness it sees and what it detects.

Geometry (docs/conventions.md): the camera frame has z along the principal axis, x right, y down. A
direction d in it has pinhole coordinates u = (d_x / d_z, d_y / d_z) and lands at the pixel

    f u (1 + k1 r^2 + k2 r^4) + (cx, cy),    r = |u|,

measured from the image centre (x right, y down); (cx, cy) is the principal point's offset from the centre.
A pinhole camera has cx = cy = k1 = k2 = 0. The field across ``n`` pixels of a pinhole of focal length f is
2 atan(n / 2 / f) (:func:`field_deg`, :func:`focal_px`: the conversion's one place).

Brightness, in the camera's own band: a star's band magnitude is V + ``color_term`` (B-V) (G + c (BP-RP)
when ``system`` is Gaia's); a star without a colour takes ``mean_color``. Its instrument magnitude
-2.5 log10(ADU) is ``zero_point`` + band magnitude.

Detection: half the stars of band magnitude ``detection_limit_mag`` are found, P = Phi((limit - m) /
``detection_width_mag``); ``centroid_noise_px`` is the centroid error per axis (sigma).

A calibrated camera (``starsieve calibrate``) also carries ``calibration``: the fit's uncertainties and
records, kept with the model and written back to camera.json (:mod:`.file`), never used to compute.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..errors import ParameterError

__all__ = ["Camera", "field_deg", "fields_as_share", "focal_px", "focal_range", "widest_field_deg", "pinhole_uv", "pixels_of", "distort", "undistort", "one_to_one_out_to", "SYSTEMS",
           "MAX_PIXEL_DEG", "MAX_FIELD_DEG", "RANGES"]

SYSTEMS = ("V, B-V", "G, BP-RP")  # the photometric systems a band is measured in: Hipparcos's and Gaia's
MAX_PIXEL_DEG = _core.LIS_MAX_PIXEL_DEG  # SS_LIS_MAX_PIXEL_DEG of the C core: the coarsest pixel a search runs on
MAX_FIELD_DEG = _core.LIS_MAX_FIELD_DEG  # SS_LIS_MAX_FIELD_DEG: the widest diagonal
UNDISTORT_STEPS = _core.CAMERA_UNDISTORT_STEPS  # Newton steps on the radius, Python's and ss_camera_undistort's


def focal_px(fov_deg, pixels):
    """The focal length (pixels) of a pinhole whose field across ``pixels`` is ``fov_deg``."""
    return (pixels / 2.0) / math.tan(math.radians(fov_deg) / 2.0)


def focal_range(fov_deg, share, pixels):
    """(focal, tolerance): a field ``fov_deg`` across ``pixels`` known to ``share`` of itself spans the
    fields fov (1 - share) .. fov (1 + share); their focal lengths f_hi .. f_lo are ``focal`` (their mean)
    times 1 +- ``tolerance`` ((f_hi - f_lo) / (f_hi + f_lo)): the focal length a search starts from and the
    tolerance that covers exactly that range of fields."""
    if not (math.isfinite(share) and 0.0 <= share < 1.0):
        raise ParameterError(f"a field known to {share!r} of itself: need a share in [0, 1)")
    f_lo, f_hi = focal_px(min(fov_deg * (1.0 + share), 179.0), pixels), focal_px(fov_deg * (1.0 - share), pixels)
    return 0.5 * (f_lo + f_hi), (f_hi - f_lo) / (f_hi + f_lo)


def widest_field_deg(narrowest_deg, tolerance):
    """The widest field (deg across, at most 90) that one search about a focal length known to ``tolerance`` of
    itself reaches when its narrowest is ``narrowest_deg``: :func:`focal_range` of the two fields gives
    (f_n - f_w) / (f_n + f_w) <= tolerance, f ~ 1 / tan(F / 2), so tan(F_w / 2) <= (1 + t) / (1 - t) tan(F_n / 2)."""
    t = float(tolerance)
    return min(90.0, 2.0 * math.degrees(math.atan((1.0 + t) / (1.0 - t) * math.tan(math.radians(narrowest_deg) / 2))))


def fields_as_share(narrowest_deg, widest_deg):
    """(field, share): the fields ``narrowest_deg`` .. ``widest_deg`` across as one field known to a share of
    itself, field (1 +- share): what :func:`focal_range` takes to search every one of them."""
    return 0.5 * (narrowest_deg + widest_deg), (widest_deg - narrowest_deg) / (widest_deg + narrowest_deg)


def field_deg(focal, pixels):
    """The field (deg) across ``pixels`` of a pinhole of focal length ``focal`` (pixels)."""
    return 2.0 * math.degrees(math.atan(pixels / 2.0 / focal))


def pinhole_uv(d_cam):
    """(u, v, front): the pinhole coordinates (focal-length units) of camera-frame directions (n, 3), and
    whether each is in front of the camera: the projection's first step, its one place."""
    d_cam = np.asarray(d_cam, float)
    z = d_cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return d_cam[:, 0] / z, d_cam[:, 1] / z, z > 0


def distort(u, v, k1=0.0, k2=0.0):
    """Distorted focal-plane coordinates of pinhole ones (focal-length units)."""
    r2 = u * u + v * v
    s = 1.0 + k1 * r2 + k2 * r2 * r2
    return u * s, v * s


def pixels_of(u, v, focal, cx=0.0, cy=0.0, k1=0.0, k2=0.0):
    """Pixels of pinhole coordinates u, v (focal-length units) through the lens: f u (1 + k1 r^2 + k2 r^4) +
    (cx, cy). The model's one formula, unchecked (a fit may pass through values no camera has)."""
    ud, vd = distort(np.asarray(u, float), np.asarray(v, float), k1, k2)
    return focal * ud + cx, focal * vd + cy


def undistort(ud, vd, k1=0.0, k2=0.0):
    """Pinhole coordinates of distorted ones: Newton's method on the radius, UNDISTORT_STEPS steps (the lens
    is one to one over the detector: :func:`one_to_one_out_to`)."""
    ud, vd = np.asarray(ud, float), np.asarray(vd, float)
    if k1 == 0.0 and k2 == 0.0:
        return ud, vd
    rd = np.hypot(ud, vd)
    r = rd.copy()
    for _ in range(UNDISTORT_STEPS):
        r2 = r * r
        g = r * (1.0 + k1 * r2 + k2 * r2 * r2) - rd
        dg = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2
        r = r - g / dg
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(rd > 0, r / rd, 1.0)
    return ud * s, vd * s


def one_to_one_out_to(k1, k2, rd_max):
    """Whether the lens maps pinhole radii one to one onto distorted radii out to ``rd_max`` (focal-length
    units, e.g. the detector's corner): the distorted radius r (1 + k1 r^2 + k2 r^4) must grow from r = 0
    until it reaches ``rd_max``. Past a turn two directions land on one pixel, and no undistortion holds.
    Its slope 1 + 3 k1 t + 5 k2 t^2 (t = r^2) first vanishes at the least positive root t0, if any; the lens
    is one to one out to the radius it reaches there."""
    roots = np.roots([5.0 * k2, 3.0 * k1, 1.0]) if (k1 or k2) else np.zeros(0)
    turns = sorted(float(t.real) for t in np.atleast_1d(roots) if abs(t.imag) < 1e-12 and t.real > 0.0)
    if not turns:
        return True
    t0 = turns[0]
    return math.sqrt(t0) * (1.0 + k1 * t0 + k2 * t0 * t0) >= rd_max


#: What each number of the model may be: Camera refuses outside it, and the CLI's flags that set one take the same.
RANGES = {"focal_px": (1.0, 1e7), "k1": (-1.0, 1.0), "k2": (-10.0, 10.0), "zero_point": (-100.0, 100.0),
          "color_term": (-5.0, 5.0), "mean_color": (-2.0, 10.0), "detection_limit_mag": (-2.0, 30.0),
          "detection_width_mag": (0.0, 5.0), "centroid_noise_px": (0.0, 50.0), "psf_sigma_px": (0.1, 50.0)}


def _number(obj, name, lo=None, hi=None):
    if lo is None:
        lo, hi = RANGES[name]
    v = getattr(obj, name)
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v) \
            or not lo <= v <= hi:
        raise ParameterError(f"{name} = {v!r} is out of range [{lo:g}, {hi:g}]")


@dataclass(frozen=True)
class Camera:
    """A star camera (see the module doc). ``Camera()`` is the screening paper's sensor: 15 deg across a
    1024 x 1024 detector, a pinhole, seeing V, detecting half the stars of V 6."""

    width_px: int = 1024
    height_px: int = 1024
    focal_px: float = 512.0 / math.tan(math.radians(7.5))
    cx_px: float = 0.0
    cy_px: float = 0.0
    k1: float = 0.0
    k2: float = 0.0
    zero_point: float = 0.0
    color_term: float = 0.0
    system: str = "V, B-V"
    mean_color: float = 0.0
    detection_limit_mag: float = 6.0
    detection_width_mag: float = 0.2
    centroid_noise_px: float = 0.3
    psf_sigma_px: float | None = None
    calibration: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        for name in ("width_px", "height_px"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 16 <= v <= 65536:
                raise ParameterError(f"{name} = {v!r} is out of range [16, 65536] (a whole number of pixels)")
        object.__setattr__(self, "width_px", int(self.width_px))
        object.__setattr__(self, "height_px", int(self.height_px))
        _number(self, "focal_px")
        if not 0.1 <= self.fov_x_deg <= 90.0:
            raise ParameterError(f"focal_px = {self.focal_px!r}: the field across {self.width_px} px is "
                                 f"{self.fov_x_deg:.4g} deg, out of range [0.1, 90]")
        _number(self, "cx_px", -self.width_px / 2.0, self.width_px / 2.0)
        _number(self, "cy_px", -self.height_px / 2.0, self.height_px / 2.0)
        _number(self, "k1")
        _number(self, "k2")
        if (self.k1 or self.k2) and not one_to_one_out_to(self.k1, self.k2, self.corner_radius):
            raise ParameterError(f"k1 = {self.k1:g}, k2 = {self.k2:g}: the lens folds back before the detector's "
                                 "corner (two directions would land on one pixel)")
        _number(self, "zero_point")
        _number(self, "color_term")
        if self.system not in SYSTEMS:
            raise ParameterError(f"system = {self.system!r} is not one of {', '.join(map(repr, SYSTEMS))}")
        _number(self, "mean_color")
        _number(self, "detection_limit_mag")
        _number(self, "detection_width_mag")
        _number(self, "centroid_noise_px")
        if self.psf_sigma_px is not None:
            _number(self, "psf_sigma_px")
            object.__setattr__(self, "psf_sigma_px", float(self.psf_sigma_px))
        for name in ("focal_px", "cx_px", "cy_px", "k1", "k2", "zero_point", "color_term", "mean_color",
                     "detection_limit_mag", "detection_width_mag", "centroid_noise_px"):
            object.__setattr__(self, name, float(getattr(self, name)))

    # --- construction -----------------------------------------------------------------------------------
    @classmethod
    def of_field(cls, fov_x_deg, fov_y_deg=None, width_px=1024, height_px=None, **rest):
        """The pinhole camera of an FX x FY field on ``width_px`` pixels (the height from the fields' aspect,
        square pixels, unless given; FY from the height if not given), and ``rest`` of the model."""
        for name, v in (("fov_x_deg", fov_x_deg), ("fov_y_deg", fov_y_deg)):
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and 0.1 <= v <= 90.0):
                raise ParameterError(f"{name} = {v!r} is out of range [0.1, 90]")
        if height_px is None:
            ratio = 1.0 if fov_y_deg is None else \
                math.tan(math.radians(fov_y_deg) / 2) / math.tan(math.radians(fov_x_deg) / 2)
            height_px = int(round(width_px * ratio))
        return cls(width_px=width_px, height_px=height_px, focal_px=focal_px(fov_x_deg, width_px), **rest)

    def replace(self, **changes):
        """A copy with some fields changed (checked again)."""
        return dataclasses.replace(self, **changes)

    def pinhole(self):
        """The pinhole of this focal length and detector: no principal point offset, no distortion (what the
        lost-in-space search models, once the centroids are through :meth:`to_pinhole`)."""
        if not (self.cx_px or self.cy_px or self.k1 or self.k2):
            return self
        return self.replace(cx_px=0.0, cy_px=0.0, k1=0.0, k2=0.0)

    @property
    def is_pinhole(self):
        return not (self.cx_px or self.cy_px or self.k1 or self.k2)

    # --- the field -------------------------------------------------------------------------------------
    @property
    def fov_x_deg(self):
        """The pinhole field across the width (deg)."""
        return field_deg(self.focal_px, self.width_px)

    @property
    def fov_y_deg(self):
        return field_deg(self.focal_px, self.height_px)

    @property
    def corner_radius(self):
        """The distorted radius (focal-length units) of the detector corner furthest from the principal
        point."""
        return math.hypot(self.width_px / 2.0 + abs(self.cx_px), self.height_px / 2.0 + abs(self.cy_px)) / \
            self.focal_px

    @property
    def radius_deg(self):
        """The largest angle from the principal axis to a pixel of the detector (the circumscribed radius)."""
        w, h = self.width_px / 2.0, self.height_px / 2.0
        d = self.directions(np.array([-w, w, w, -w]), np.array([-h, -h, h, h]))
        return float(np.degrees(np.arccos(np.clip(d[:, 2].min(), -1.0, 1.0))))

    def inscribed_field_deg(self, samples=4001):
        """(FX, FY): the largest gnomonic rectangle centred on the principal axis, of the detector's aspect,
        that lies inside what the detector sees (its edges through the lens): every attitude's true field
        holds at least the stars of this one, so a proof over it holds for the detector."""
        if self.is_pinhole:
            return self.fov_x_deg, self.fov_y_deg
        w, h = self.width_px / 2.0, self.height_px / 2.0
        t = np.linspace(-1.0, 1.0, samples)
        ex = np.concatenate([t * w, np.full(samples, w), t * w, np.full(samples, -w)])
        ey = np.concatenate([np.full(samples, -h), t * h, np.full(samples, h), t * h])
        d = self.directions(ex, ey)
        ux, uy = d[:, 0] / d[:, 2], d[:, 1] / d[:, 2]
        a, b = w / self.focal_px, h / self.focal_px  # the pinhole rectangle's half sides: the aspect
        # each edge sampled every 1/2000 of its length, and the rectangle shrunk by 1e-5 more than the sampling
        # could miss between two samples (a fraction of an arcsecond)
        s = float(np.min(np.maximum(np.abs(ux) / a, np.abs(uy) / b))) * (1.0 - 1e-5)
        return 2.0 * math.degrees(math.atan(s * a)), 2.0 * math.degrees(math.atan(s * b))

    def detector_edges(self, per_side=8, samples=2000):
        """(edges, 3): the inward unit normals (camera frame) of a convex polygon of directions that the
        detector sees whole through its lens, ``per_side`` edges a side: what a proof over the detector itself
        runs on (ss_fewest_over_roll_polygon), not the smaller rectangle centred on the principal axis.

        Its vertices lie on the detector's edges (the corners among them), each edge the chord between two,
        moved in past the lens's curve between them (``samples`` points, and 1e-9 more: a fraction of a
        milliarcsecond). Every direction the polygon holds is on the detector: the lens is radial about the
        principal point, which lies on the detector, so each ray from the principal axis leaves what the
        detector sees once, past the chord of its sector."""
        w, h = self.width_px / 2.0, self.height_px / 2.0
        corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
        t = np.linspace(0.0, 1.0, samples + 1)
        normals = []
        for c in range(4):
            a, b = corners[c], corners[(c + 1) % 4]
            for j in range(per_side):
                s0, s1 = j / per_side, (j + 1) / per_side
                px = a + (b - a) * (s0 + (s1 - s0) * t)[:, None]  # the side's pixels, this edge's stretch
                d = self.directions(px[:, 0], px[:, 1])
                u, v = d[:, 0] / d[:, 2], d[:, 1] / d[:, 2]
                (ua, va), (ub, vb) = (u[0], v[0]), (u[-1], v[-1])
                n2 = np.array([vb - va, ua - ub])
                n2 /= np.hypot(*n2)
                if n2 @ np.array([ua, va]) > 0.0:  # inward: towards the principal axis, (0, 0)
                    n2 = -n2
                edge = n2[0] * ua + n2[1] * va  # the chord: n2 . q = edge; inside: n2 . q >= edge + moved
                moved = max(0.0, float(np.max(n2[0] * u + n2[1] * v - edge))) + 1e-9
                if not edge + moved < 0.0:
                    raise ParameterError(f"principal_point_px = ({self.cx_px:g}, {self.cy_px:g}): at the detector's "
                                         "edge, the principal axis sees no field around it")
                normals.append(np.array([n2[0], n2[1], -(edge + moved)]) / math.sqrt(1.0 + (edge + moved) ** 2))
        return np.array(normals)

    def check_search_range(self, tolerance_px):
        """Refuse a camera the lost-in-space search cannot run on (the C core's bound, ss_identify_lis): a pixel
        coarser than MAX_PIXEL_DEG, a diagonal wider than MAX_FIELD_DEG, or an angle tolerance of more than
        1 deg; past them every pair window holds most pairs, work without a use."""
        pixel = math.degrees(math.atan(1.0 / self.focal_px))
        diagonal = 2.0 * math.degrees(math.atan(math.hypot(self.width_px, self.height_px) / 2.0 / self.focal_px))
        tol = math.degrees(tolerance_px / self.focal_px)
        for what, value, most in (("a pixel", pixel, MAX_PIXEL_DEG), ("the diagonal", diagonal, MAX_FIELD_DEG),
                                  ("the angle tolerance", tol, 1.0)):
            if not value <= most:
                raise ParameterError(f"camera {self.fov_x_deg:.4g} deg across {self.width_px} x {self.height_px} "
                                     f"px: {what} spans {value:.3g} deg, more than the {most:g} a search runs on")

    # --- geometry --------------------------------------------------------------------------------------
    def core(self):
        """This camera's geometry as the C core's ss_camera (bytes, by name): what every core call takes, whose
        functions (ss_camera.c) compute what :meth:`project`, :meth:`directions` and the field conversions here
        do, tested function for function."""
        return _core.camera(width_px=self.width_px, height_px=self.height_px, focal_px=self.focal_px,
                            cx_px=self.cx_px, cy_px=self.cy_px, k1=self.k1, k2=self.k2)

    def project(self, d_cam, margin_px=0.0):
        """Pixels (x, y) of camera-frame directions (n, 3) through the lens, and whether each lands on the
        detector (grown by ``margin_px`` on every side) in front of the camera."""
        u, v, front = pinhole_uv(d_cam)
        x, y = self.from_pinhole(self.focal_px * u, self.focal_px * v)
        on = front & (np.abs(x) <= self.width_px / 2.0 + margin_px) & (np.abs(y) <= self.height_px / 2.0 + margin_px)
        if self.k1 or self.k2:  # past the detector's corner the lens model does not hold
            on &= (u * u + v * v) <= (2.0 * self.corner_radius) ** 2
        return x, y, on

    def pixel_partials(self, d_cam):
        """(dx, dy, front): the partial derivatives (n, 6) of :meth:`project`'s pixels at camera-frame directions
        (n, 3) against a small rotation of each direction about the camera's x, y and z axes (d + e x d,
        radians), then the focal length (px), k1 and k2; ``front`` as :func:`pinhole_uv` (ss_camera_pixel_partials)."""
        d = np.asarray(d_cam, float)
        u, v, front = pinhole_uv(d)
        f, r2 = self.focal_px, u * u + v * v
        s, ds = 1.0 + self.k1 * r2 + self.k2 * r2 * r2, self.k1 + 2.0 * self.k2 * r2
        xu, xv, yv = f * (s + 2.0 * u * u * ds), f * 2.0 * u * v * ds, f * (s + 2.0 * v * v * ds)
        zero = np.zeros(len(d))
        turn = [np.stack(t, axis=1) for t in ((zero, -d[:, 2], d[:, 1]), (d[:, 2], zero, -d[:, 0]),
                                              (-d[:, 1], d[:, 0], zero))]
        dx, dy = np.empty((len(d), 6)), np.empty((len(d), 6))
        with np.errstate(divide="ignore", invalid="ignore"):
            for k, t in enumerate(turn):
                du, dv = (t[:, 0] - u * t[:, 2]) / d[:, 2], (t[:, 1] - v * t[:, 2]) / d[:, 2]
                dx[:, k], dy[:, k] = xu * du + xv * dv, xv * du + yv * dv
        dx[:, 3], dy[:, 3] = u * s, v * s
        dx[:, 4], dy[:, 4] = f * u * r2, f * v * r2
        dx[:, 5], dy[:, 5] = f * u * r2 * r2, f * v * r2 * r2
        return dx, dy, front

    def directions(self, x_px, y_px):
        """Unit camera-frame vectors (n, 3) of pixels (the lens taken out)."""
        xp, yp = self.to_pinhole(x_px, y_px)
        d = np.stack([xp / self.focal_px, yp / self.focal_px, np.ones(np.size(xp))], axis=1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def to_pinhole(self, x_px, y_px):
        """Pixels as this focal length's pinhole, centred on the principal axis, sees them: the principal
        point moved to the centre and the distortion taken out."""
        x, y = np.asarray(x_px, float), np.asarray(y_px, float)
        u, v = undistort((x - self.cx_px) / self.focal_px, (y - self.cy_px) / self.focal_px, self.k1, self.k2)
        return self.focal_px * u, self.focal_px * v

    def from_pinhole(self, xp, yp):
        """Pixels of pinhole coordinates (the inverse of :meth:`to_pinhole`)."""
        f = self.focal_px
        return pixels_of(np.asarray(xp, float) / f, np.asarray(yp, float) / f, f, self.cx_px, self.cy_px, self.k1,
                         self.k2)

    # --- brightness ------------------------------------------------------------------------------------
    def band_mag(self, vmag, color):
        """Band magnitudes V + c (B-V) of stars (G + c (BP-RP) in Gaia's system); a star without a colour
        (NaN) takes ``mean_color``."""
        color = np.asarray(color, float)
        return np.asarray(vmag, float) + self.color_term * np.where(np.isfinite(color), color, self.mean_color)

    def detection_probability(self, band_mag):
        """P(found) = Phi((limit - m) / width) of band magnitudes (a step where the width is 0)."""
        from scipy.special import ndtr  # here, not at import: scipy.special takes 0.2 s to load

        m = np.asarray(band_mag, float)
        if self.detection_width_mag == 0.0:
            return (m <= self.detection_limit_mag).astype(float)
        return ndtr((self.detection_limit_mag - m) / self.detection_width_mag)

    @property
    def sees_v(self):
        """Whether the band is V itself (no colour term, Hipparcos's system)."""
        return self.color_term == 0.0 and self.system == SYSTEMS[0]

    # --- records ---------------------------------------------------------------------------------------
    def record(self):
        """The model as a JSON-ready dict (what a truth file, a solve's JSON and camera.json hold of it)."""
        return {"width_px": self.width_px, "height_px": self.height_px, "focal_px": round(self.focal_px, 6),
                "principal_point_px": [round(self.cx_px, 4), round(self.cy_px, 4)], "k1": round(self.k1, 7),
                "k2": round(self.k2, 7), "fov_x_deg": round(self.fov_x_deg, 6), "fov_y_deg": round(self.fov_y_deg, 6),
                "band": {"system": self.system, "zero_point": round(self.zero_point, 4),
                         "color_term": round(self.color_term, 4), "mean_bv": round(self.mean_color, 4)},
                "detection_limit_mag": round(self.detection_limit_mag, 4),
                "detection_width_mag": round(self.detection_width_mag, 4),
                "centroid_noise_px": round(self.centroid_noise_px, 4),
                **({"psf_sigma_px": round(self.psf_sigma_px, 4)} if self.psf_sigma_px is not None else {})}

    @classmethod
    def from_record(cls, rec, calibration=None):
        """The camera of a :meth:`record` (a KeyError or ParameterError if it is not one)."""
        band = rec.get("band", {})
        cx, cy = rec.get("principal_point_px", (0.0, 0.0))
        return cls(width_px=rec["width_px"], height_px=rec["height_px"], focal_px=rec["focal_px"], cx_px=cx,
                   cy_px=cy, k1=rec.get("k1", 0.0), k2=rec.get("k2", 0.0), zero_point=band.get("zero_point", 0.0),
                   color_term=band.get("color_term", 0.0), system=band.get("system", SYSTEMS[0]),
                   mean_color=band.get("mean_bv", 0.0), detection_limit_mag=rec.get("detection_limit_mag", 6.0),
                   detection_width_mag=rec.get("detection_width_mag", 0.2),
                   centroid_noise_px=rec.get("centroid_noise_px", 0.3), psf_sigma_px=rec.get("psf_sigma_px"),
                   calibration=calibration or {})
