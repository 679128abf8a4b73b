"""One camera model in Python and C: starsieve.camera.Camera against ss_camera.c, function for function, on
seeded random cameras (principal points off the centre, both lens terms, both signs) and directions that
reach past the detector and behind the camera."""

import numpy as np
import pytest

from starsieve import _core
from starsieve.camera import Camera
from starsieve.camera.model import field_deg, fields_as_share, focal_px, focal_range, pinhole_uv

ATOL_PX = 1e-9


def cameras(seed=7, n=24):
    rng = np.random.default_rng(seed)
    out = [Camera(), Camera.of_field(10.0, width_px=1280, height_px=960)]
    while len(out) < n:
        w, h = int(rng.integers(64, 4096)), int(rng.integers(64, 4096))
        fov = float(rng.uniform(2.0, 60.0))
        try:
            out.append(Camera.of_field(fov, width_px=w, height_px=h, cx_px=float(rng.uniform(-0.3, 0.3) * w),
                                       cy_px=float(rng.uniform(-0.3, 0.3) * h), k1=float(rng.uniform(-0.3, 0.3)),
                                       k2=float(rng.uniform(-0.3, 0.3))))
        except Exception:  # a lens that folds back before the corner: no camera, in either language
            continue
    return out


@pytest.mark.parametrize("cam", cameras(), ids=lambda c: f"{c.width_px}x{c.height_px}_k1{c.k1:+.2f}")
def test_project_and_sees_as_python(cam):
    """ss_camera_pixel and ss_camera_sees against Camera.project: the same pixels in front, the same answer
    on or off the detector (with a margin), the same refusal behind the camera and past the lens's reach."""
    rng = np.random.default_rng(cam.width_px)
    ru, rv = 1.5 * cam.width_px / 2 / cam.focal_px, 1.5 * cam.height_px / 2 / cam.focal_px  # past each edge
    u, v = rng.uniform(-ru, ru, 4000), rng.uniform(-rv, rv, 4000)
    u[:100] *= 3.0  # and some past the lens model's reach
    z = np.where(rng.uniform(size=4000) < 0.1, -1.0, 1.0)  # a tenth behind the camera
    d = np.stack([u * np.abs(z), v * np.abs(z), z], axis=1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    for margin in (0.0, 7.5):
        x, y, seen = np.empty(4000), np.empty(4000), np.empty(4000, np.uint8)
        _core.camera_project(cam.core(), np.ascontiguousarray(d), margin, x, y, seen)
        px, py, on = cam.project(d, margin_px=margin)
        front = pinhole_uv(d)[2]
        assert front.sum() > 3000 and on.sum() > 200 and (~on & front).sum() > 200  # every branch is taken
        assert np.isnan(x[~front]).all() and np.isnan(y[~front]).all()
        assert np.allclose(x[front], px[front], atol=ATOL_PX * max(1.0, np.abs(px[front]).max()), rtol=1e-12)
        assert np.allclose(y[front], py[front], atol=ATOL_PX * max(1.0, np.abs(py[front]).max()), rtol=1e-12)
        # on or off: the same answer, but for a pixel within 1e-9 px of the detector's edge
        edge = (np.abs(np.abs(px) - (cam.width_px / 2 + margin)) < 1e-6) | \
               (np.abs(np.abs(py) - (cam.height_px / 2 + margin)) < 1e-6)
        assert np.array_equal(seen.astype(bool)[~edge], on[~edge])


@pytest.mark.parametrize("cam", cameras(), ids=lambda c: f"{c.width_px}x{c.height_px}_k1{c.k1:+.2f}")
def test_directions_as_python_and_back(cam):
    """ss_camera_direction against Camera.directions on the detector's pixels, and each direction projected
    back onto its own pixel (both languages)."""
    rng = np.random.default_rng(cam.height_px)
    x = rng.uniform(-cam.width_px / 2, cam.width_px / 2, 2000)
    y = rng.uniform(-cam.height_px / 2, cam.height_px / 2, 2000)
    d = np.empty((2000, 3))
    _core.camera_directions(cam.core(), x, y, d)
    assert np.allclose(d, cam.directions(x, y), atol=1e-12, rtol=0)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-14)
    bx, by, seen = np.empty(2000), np.empty(2000), np.empty(2000, np.uint8)
    _core.camera_project(cam.core(), d, 0.5, bx, by, seen)
    assert np.allclose(bx, x, atol=1e-6) and np.allclose(by, y, atol=1e-6) and seen.all()


@pytest.mark.parametrize("cam", cameras(n=12), ids=lambda c: f"{c.width_px}x{c.height_px}")
def test_field_conversions_as_python(cam):
    """ss_camera_field_deg, _focal_px, _reach_deg and _focal_range against field_deg, focal_px, the pinhole's
    radius_deg and focal_range(fields_as_share(...))."""
    for f in (cam.focal_px, 0.7 * cam.focal_px, 1.4 * cam.focal_px):
        narrow, wide = 0.8 * field_deg(f, cam.width_px), 1.2 * field_deg(f, cam.width_px)
        c = _core.camera_fields(cam.core(), f, narrow, wide)
        assert c["field_deg"] == pytest.approx(field_deg(f, cam.width_px), rel=1e-14)
        assert c["focal_px"] == pytest.approx(focal_px(c["field_deg"], cam.width_px), rel=1e-13)
        assert c["focal_px"] == pytest.approx(f, rel=1e-12)
        assert c["reach_deg"] == pytest.approx(Camera(width_px=cam.width_px, height_px=cam.height_px,
                                                      focal_px=f).radius_deg, rel=1e-12)
        fr, tol = focal_range(*fields_as_share(narrow, wide), cam.width_px)
        assert c["range_focal_px"] == pytest.approx(fr, rel=1e-12)
        assert c["range_tolerance"] == pytest.approx(tol, rel=1e-10)


def test_the_core_refuses_what_the_model_refuses():
    """A camera the model refuses, the core refuses too (a folding lens, a principal point off the detector),
    and the conversions refuse a field out of (0, 180)."""
    with pytest.raises(_core.CoreError):
        _core.camera(width_px=1024, height_px=1024, focal_px=1000.0, cx_px=600.0)
    with pytest.raises(_core.CoreError):
        _core.camera(width_px=1024, height_px=1024, focal_px=1000.0, k1=-1.0, k2=-10.0)
    with pytest.raises(Exception):
        Camera(width_px=1024, height_px=1024, focal_px=1000.0, k1=-1.0, k2=-10.0)
    with pytest.raises(_core.CoreError):
        _core.camera_fields(Camera().core(), 1000.0, 10.0, 180.0)
    with pytest.raises(_core.CoreError):
        _core.camera_fields(Camera().core(), float("nan"), 10.0, 20.0)
