"""Pixels to attitude in the C core: its star finder against the truth and against sep, the lens taken out in C
as in Python, the per-frame fit in C as in Python, and the one call (PixelSolver) against the Python path."""

import math

import numpy as np
import pytest

import starsieve
from starsieve.camera import Camera
from starsieve.identify.attitude import attitude_matrix, rotation_angle_deg
from starsieve.images.pixels import PixelSolver
from starsieve.identify.score import score
from starsieve.identify.solvers import Solver
from starsieve.images.render import ImageModel, render_frames
from starsieve.images.stars import StarFinder
from starsieve.images.truth import centroid_errors, frames_with_truth

pytest.importorskip("sep")


@pytest.fixture(scope="module")
def nav(embedded_j2000):
    """The stars to V 7: deep enough that a frame holds the 20 matches a k1 fit takes."""
    from starsieve.screening.steps import magnitude_limit

    return magnitude_limit(embedded_j2000, 7.0).catalog


CAMERA = Camera.of_field(11.4, width_px=1024, height_px=768)
LENS = CAMERA.replace(cx_px=12.0, cy_px=-8.0, k1=0.1)


@pytest.fixture(scope="module")
def rendered(embedded_j2000):
    return list(render_frames(embedded_j2000, LENS, ImageModel(zero_point_e=3e5), 24, seed=7))


def test_the_c_finder_finds_the_stars_sep_finds_as_well(rendered):
    """On the same images: the C finder's centroids as close to the truth as sep's (RMS per axis of the stars
    of V < 6 both find), at least as many stars found, and no more than a few false ones."""
    from starsieve.images.truth import _nearest

    c, s = StarFinder(engine="c"), StarFinder(engine="sep")
    fc, fs = [c.find(f.pixels) for f in rendered], [s.find(f.pixels) for f in rendered]
    dc, ds = [], []
    for a, b, tr in zip(fc, fs, rendered):
        keep = tr.vmag < 6.0
        ka, _ = _nearest(a.x, a.y, tr.x[keep], tr.y[keep], 1.5)
        kb, _ = _nearest(b.x, b.y, tr.x[keep], tr.y[keep], 1.5)
        for t in set(ka[ka >= 0].tolist()) & set(kb[kb >= 0].tolist()):
            i, j = int(np.flatnonzero(ka == t)[0]), int(np.flatnonzero(kb == t)[0])
            dc += [a.x[i] - tr.x[keep][t], a.y[i] - tr.y[keep][t]]
            ds += [b.x[j] - tr.x[keep][t], b.y[j] - tr.y[keep][t]]
    rms_c, rms_s = math.sqrt(np.mean(np.square(dc))), math.sqrt(np.mean(np.square(ds)))
    assert len(dc) > 400 and rms_c < 0.15 and rms_c <= 1.1 * rms_s
    n_c = centroid_errors(fc, rendered, brighter_than=6.0)[0].size
    n_s = centroid_errors(fs, rendered, brighter_than=6.0)[0].size
    assert n_c >= n_s
    false = sum(int((_nearest(a.x, a.y, np.asarray(tr.x), np.asarray(tr.y), 1.5)[0] < 0).sum())
                for a, tr in zip(fc, rendered))
    assert false <= 0.02 * sum(len(a) for a in fc)


def test_the_lens_comes_out_in_c_as_in_python():
    from starsieve import _core

    rng = np.random.default_rng(1)
    x, y = rng.uniform(-512, 512, 500), rng.uniform(-384, 384, 500)
    core = _core.camera(width_px=1024, height_px=768, focal_px=LENS.focal_px, cx_px=12.0, cy_px=-8.0, k1=0.1)
    xp, yp = np.empty(500), np.empty(500)
    _core.camera_undistort(core, x, y, xp, yp)
    px, py = LENS.to_pinhole(x, y)
    assert np.allclose(xp, px, atol=1e-9, rtol=0) and np.allclose(yp, py, atol=1e-9, rtol=0)
    with pytest.raises(_core.CoreError):
        _core.camera(width_px=1024, height_px=768, focal_px=1000.0, k1=-1.0, k2=-10.0)  # folds back: refused


def test_the_fit_in_c_gives_the_ids_and_lens_of_the_fit_in_python(nav, rendered):
    """The same stars (found once), solved and fitted (focal length and k1) by the C engine, its fit in the
    core, and by the Python reference: the same ids, the lens within its own uncertainty."""
    pin = CAMERA
    finder = StarFinder()
    opts = {"focal_tolerance": (0.02,)}
    c = Solver(nav, pin, engine="c", distortion="k1", **opts)
    py = Solver(nav, pin, engine="python", distortion="k1", **opts)
    fitted = 0
    for fr in rendered[:12]:
        st = finder.find(fr.pixels)
        a, b = c.solve(st.x, st.y, st.mag), py.solve(st.x, st.y, st.mag)
        assert a["solved"] == b["solved"]
        if not a["solved"]:
            continue
        assert np.array_equal(a["ids"], b["ids"])
        assert rotation_angle_deg(a["R"], b["R"]) * 3600 < 0.5
        fa, fb = a["fit"], b["fit"]
        assert fa["terms"] == fb["terms"] and abs(fa["focal_px"] - fb["focal_px"]) < 0.05
        if fa["terms"] == "k1":
            fitted += 1
            assert abs(fa["k1"] - fb["k1"]) < 1e-4 and abs(fa["k1"] - 0.1) < 4 * fa["sigma_k1"] + 0.01
    assert fitted >= 3


def test_one_call_from_pixels_to_attitude(nav, rendered):
    """PixelSolver (finder, lens, search in one C call) against the Python path (C finder, the camera's lens in
    Python, the Python matcher): the same ids, the same attitude, every frame's truth."""
    ps = PixelSolver(nav, LENS)
    py = Solver(nav, LENS, engine="python")
    finder = StarFinder()
    found, results = [], []
    for fr in rendered:
        r = ps.solve(fr.pixels)
        st = finder.find(fr.pixels)
        assert np.allclose(r["stars"]["x"], st.x) and np.allclose(r["stars"]["y"], st.y)  # the same finder
        b = py.solve(st.x, st.y, st.mag)
        assert r["solved"] == b["solved"]
        if r["solved"]:
            assert np.array_equal(r["ids"], b["ids"]) and rotation_angle_deg(r["R"], b["R"]) * 3600 < 0.01
        found.append(st)
        results.append(r)
    sc = score(frames_with_truth(found, rendered, LENS), results, nav.id)
    assert sc["false"] == 0 and sc["availability"] >= 22 / 24
    for r, fr in zip(results, rendered):
        if r["solved"]:
            assert rotation_angle_deg(r["R"], attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg)) * 3600 < 30


def test_pixel_solver_refuses_what_it_cannot_take(nav):
    ps = PixelSolver(nav, LENS)
    with pytest.raises(starsieve.StarsieveError, match="camera's is 1024 x 768"):
        ps.solve(np.zeros((100, 100), np.uint16))
    with pytest.raises(starsieve.StarsieveError, match="distortion"):
        PixelSolver(nav, LENS, distortion="k3")
    with pytest.raises(starsieve.StarsieveError, match="no option|unexpected"):
        PixelSolver(nav, LENS, colour=1)
