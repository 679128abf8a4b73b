"""The flight image: what a star tracker loads to go from pixels to attitude with no field given, in one file.

One buffer holds the navigation image with its pair section (version 2), its verification tier (a version-1
image of the stars the camera detects that the catalog lacks), and, for a build made for a range of cameras
(``build --fov-max``), the pattern table of the scale-free search over that range; its 64-byte header records
the range of fields and the tier's depth. The C core opens it in place with ``ss_flight_open``, which checks
every part with its own reader and attaches the tier and the table to the navigation image; the layout is in
docs/image_format.md. The parts are the very ones ``solve`` builds for the C engine (:func:`matcher_image`,
:func:`tier_image`, :func:`pattern_table` on the same search camera), so the core on a flight image answers
as ``solve --engine c`` does.
"""

from __future__ import annotations

import math
import struct

from .. import _core
from ..camera import Camera, field_deg, widest_field_deg
from ..errors import ParameterError, StarsieveError
from ..onboard import FLIGHT_FILE, MIN_STARS  # noqa: F401 (FLIGHT_FILE: the build's name for it)
from .options import MAX_FOCAL_TOLERANCE
from .search import Search, search_for_fields
from .solvers import matcher_image, pattern_table, tier_image

__all__ = ["FLIGHT_MAGIC", "FLIGHT_FILE", "flight_bytes", "flight_of_build", "flight_search_camera", "check_field_range",
           "check_flight"]

FLIGHT_MAGIC = b"SSFLIGHT"
FLIGHT_VERSION = 1
_HEADER = struct.Struct("<8sHHII IIII IIII fff")  # 64 bytes (ss_flight.c)
assert _HEADER.size == 64


def _align8(n):
    return (n + 7) & ~7


def check_field_range(fov_x_deg, fov_y_deg, fov_max_deg, width_px=1024):
    """Refuse (ParameterError) a range of cameras from the build's ``fov_x_deg`` x ``fov_y_deg`` to
    ``fov_max_deg`` across that no search can serve: one search spans focal lengths f (1 +- MAX_FOCAL_TOLERANCE),
    so the widest field is :func:`~starsieve.camera.widest_field_deg` of the narrowest; and the widest camera, of
    the build's aspect, must be one the search runs on. What ``solve`` with no field, the flight image and
    ``calibrate`` then search."""
    widest = widest_field_deg(fov_x_deg, MAX_FOCAL_TOLERANCE)
    if fov_max_deg > widest * (1.0 - 1e-9):
        raise ParameterError(f"fov_max_deg = {fov_max_deg:g}: a build for a {fov_x_deg:g} deg field serves cameras "
                             f"to {math.floor(widest * 100) / 100:.2f} deg across at most (one search spans focal "
                             f"lengths within {MAX_FOCAL_TOLERANCE:g} of one)")
    camera, tol = flight_search_camera(fov_x_deg, fov_y_deg, fov_max_deg, width_px)
    try:
        camera.replace(focal_px=camera.focal_px * (1.0 - tol)).check_search_range(1.0)
    except ParameterError as exc:
        raise ParameterError(f"fov_max_deg = {fov_max_deg:g}: the widest camera of the build's aspect is one the "
                             f"search cannot run on ({exc})") from None
    return camera, tol


def flight_search_camera(fov_x_deg, fov_y_deg, fov_max_deg, width_px):
    """(camera, focal tolerance): the pinhole a flight image is searched with, ``width_px`` across and the
    build's aspect, at the mean focal length of the fields ``fov_x_deg`` .. ``fov_max_deg`` (None: the build's
    field alone, tolerance 0) with the tolerance that spans exactly them (``solve``'s search with no field:
    :func:`~starsieve.identify.search.search_for_fields`)."""
    build = Camera.of_field(fov_x_deg, fov_y_deg, width_px=width_px)  # the build's aspect
    if fov_max_deg is None or fov_max_deg <= fov_x_deg:
        return build, 0.0
    plan = search_for_fields(build, fov_x_deg, fov_max_deg)
    return plan.camera, plan.tolerance


def flight_bytes(catalog, camera, tolerance, verify=None, tier_mag=None):
    """The flight image of navigation ``catalog`` searched with pinhole ``camera`` at focal ``tolerance``
    (:func:`flight_search_camera`): its pattern table when the tolerance is past the band search's 2% (the
    search by shape, as solve's), its verification tier when ``verify`` holds MIN_STARS or more (``tier_mag``: its depth)."""
    plan = Search(camera, tolerance)
    options, ranged = {"focal_tolerance": plan.options["focal_tolerance"]}, plan.patterns
    nav = matcher_image(catalog, camera, options, ranged)
    tier = tier_image(verify, camera) if verify is not None and len(verify) >= MIN_STARS else None
    table = pattern_table(nav, camera, options) if ranged else None
    # the fields served, narrowest to widest: the search's own (with a table, the table's), tied by the reader
    # to the navigation image's field (their mean focal length is its)
    fov_lo, fov_hi = (table.fov_min_deg, table.fov_max_deg) if table is not None else \
        (field_deg(camera.focal_px * (1.0 + tolerance), camera.width_px),
         field_deg(camera.focal_px * (1.0 - tolerance), camera.width_px))
    at = _HEADER.size + len(nav)
    tier_off = _align8(at) if tier else 0
    if tier:
        at = tier_off + len(tier)
    pat_off = _align8(at) if table is not None else 0
    body = bytearray(nav)
    if tier:
        body += bytes(tier_off - _HEADER.size - len(body)) + tier
    if table is not None:
        body += bytes(pat_off - _HEADER.size - len(body)) + table.table_bytes("<")
    size = _HEADER.size + len(body) + 4
    if size >= 1 << 32:
        raise StarsieveError(f"a flight image of {size} bytes: more than its u32 size can say")
    head = _HEADER.pack(FLIGHT_MAGIC, FLIGHT_VERSION, 0xFEFF, _HEADER.size, size, _HEADER.size, len(nav),
                        tier_off, len(tier) if tier else 0, pat_off, table.bits if table is not None else 0,
                        table.longest_run if table is not None else 0, table.patterns if table is not None else 0,
                        fov_lo, fov_hi, float(tier_mag) if tier else 0.0)
    data = head + bytes(body)
    data += struct.pack("<I", _core.crc32(data))
    status, message, _ = check_flight(data)
    if status != 0:
        raise StarsieveError(f"this catalog makes a flight image the C reader refuses: {message}")
    return data


def flight_of_build(catalog, verify, sensor, parameters, tier_mag):
    """The flight image of a build: its navigation ``catalog`` and tier ``verify`` (as read back from its files),
    searched as solve searches it with no field given (its range, from the build's field to its ``fov_max_deg``)
    on its detector's width (its camera's, its ``width_px``, else 1024). What ``export --format flight`` writes,
    and what ``build --fov-max`` writes as flight.img for ``solve`` to open in place."""
    cam = parameters.get("camera") or {}
    width = int(cam.get("width_px") or parameters.get("width_px") or 1024)
    camera, tol = flight_search_camera(sensor.fov_x_deg, sensor.fov_y_deg, parameters.get("fov_max_deg"), width)
    return flight_bytes(catalog, camera, tol, verify, tier_mag)


def check_flight(data):
    """Run the C reader (ss_flight_open) on ``data``: (status, message, dict or None)."""
    return _core.flight_open(bytes(data))
