"""Every solution's uncertainty: the attitude's covariance from its matched stars (identify/uncertainty.py and
ss_uncertainty.c), calibrated against the truth of frames simulated from the whole source catalog, the same in
both engines, in the JSON, the text and the WCS header; and the two directions a solve reports, named."""

import json
import math

import numpy as np
import pytest

import starsieve
from conftest import cli

ARGS = ("--samples", "5000", "--stats-samples", "500")
CHI2_3_997 = 14.156  # the 99.73% point of chi-square with 3 degrees of freedom: a 3-sigma region in 3-D


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    """The paper's build (15 x 15 deg, V 5.6) of the embedded catalog."""
    out = tmp_path_factory.mktemp("unc") / "nav"
    code, stdout, err = cli("build", *ARGS, "--out", out)
    assert code == 0, err
    return out


def _camera(noise_px):
    from starsieve.camera import Camera

    return Camera.of_field(15.0, width_px=1024, height_px=1024, detection_limit_mag=6.0, centroid_noise_px=noise_px)


def _frames(noise_px, n, seed):
    from starsieve.identify.simulate import Detection, simulate_frames

    cam = _camera(noise_px)
    source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    return cam, simulate_frames(source, cam, Detection(), n, seed=seed)


def _errors(results, frames):
    """(Mahalanobis d^2, error arcsec (k, 3), 1-sigma arcsec (k, 3), inferred noise) over the solved frames."""
    from starsieve.identify.uncertainty import ARCSEC_PER_RAD, error_rotation

    truth = frames.attitudes()
    d2, err, sig, noise = [], [], [], []
    for k, r in enumerate(results):
        if not r["solved"]:
            continue
        e, C = error_rotation(r["R"], truth[k]), r["covariance"]
        d2.append(float(e @ np.linalg.solve(C, e)))
        err.append(e * ARCSEC_PER_RAD)
        sig.append(np.sqrt(np.diag(C)) * ARCSEC_PER_RAD)
        noise.append(r["noise_px"])
    return np.array(d2), np.array(err), np.array(sig), np.array(noise)


def test_pixel_partials_are_the_projections_derivatives():
    """Camera.pixel_partials against central differences of Camera.project: turning the directions about
    each camera axis, and changing the focal length, k1 and k2."""
    from starsieve.camera import Camera

    cam = Camera(width_px=1024, height_px=768, focal_px=2400.0, cx_px=7.0, cy_px=-5.0, k1=0.08, k2=-0.02)
    rng = np.random.default_rng(3)
    d = np.column_stack([rng.uniform(-0.2, 0.2, 200), rng.uniform(-0.15, 0.15, 200), np.ones(200)])
    dx, dy, front = cam.pixel_partials(d)
    assert front.all()
    h = 1e-6
    for k in range(3):
        axis = np.eye(3)[k] * h
        xp, yp, _ = cam.project(d + np.cross(axis, d))
        xm, ym, _ = cam.project(d - np.cross(axis, d))
        assert np.allclose(dx[:, k], (xp - xm) / (2 * h), rtol=1e-5, atol=1e-4)
        assert np.allclose(dy[:, k], (yp - ym) / (2 * h), rtol=1e-5, atol=1e-4)
    for k, name, step in ((3, "focal_px", 1e-3), (4, "k1", 1e-6), (5, "k2", 1e-6)):
        up, down = cam.replace(**{name: getattr(cam, name) + step}), cam.replace(**{name: getattr(cam, name) - step})
        (xp, yp, _), (xm, ym, _) = up.project(d), down.project(d)
        assert np.allclose(dx[:, k], (xp - xm) / (2 * step), rtol=1e-6, atol=1e-6)
        assert np.allclose(dy[:, k], (yp - ym) / (2 * step), rtol=1e-6, atol=1e-6)


def test_the_covariance_is_calibrated_against_the_truth_and_the_engines_agree(build):
    """300 frames at 0.3 px, the noise not told: the truth's Mahalanobis distance is chi-square with 3
    degrees of freedom (mean 3, 97%+ inside the 3-sigma region), the RMS error per axis is the RMS sigma
    (neither inflated nor too small), the inferred noise the simulated one; C and Python agree."""
    from starsieve.identify.solvers import Solver
    from starsieve.io.rundir import open_run

    b = open_run(build)
    cam, fr = _frames(0.3, 300, seed=7)
    runs = {e: Solver(b.catalog, cam, engine=e, verify=b.verify).solve_frames(fr) for e in ("c", "python")}
    d2, err, sig, noise = _errors(runs["c"], fr)
    assert len(d2) >= 295
    assert 2.6 <= d2.mean() <= 3.6
    assert (d2 <= CHI2_3_997).mean() >= 0.97
    ratio = np.sqrt((err ** 2).mean(axis=0)) / np.sqrt((sig ** 2).mean(axis=0))
    assert np.all((ratio > 0.8) & (ratio < 1.2)), ratio
    assert np.median(noise) == pytest.approx(0.3, rel=0.1)
    assert 3.0 < np.sqrt((sig[:, 0] ** 2).mean()) < 8.0 and sig[:, 2].mean() > 5 * sig[:, 0].mean()  # roll: weakest
    both = 0
    for c, p in zip(runs["c"], runs["python"]):
        if c["solved"] and p["solved"] and np.array_equal(c["ids"], p["ids"]):
            assert np.allclose(c["covariance"], p["covariance"], rtol=1e-3, atol=0)
            assert c["noise_px"] == pytest.approx(p["noise_px"], rel=1e-3)
            both += 1
    assert both >= 290


def test_the_uncertainty_grows_with_the_noise(build):
    """The same sky at 1.0 px: the inferred noise follows (within 10%), and so do the sigmas (about 3x)."""
    from starsieve.identify.solvers import Solver
    from starsieve.io.rundir import open_run

    b = open_run(build)
    s = Solver(b.catalog, _camera(0.3), engine="c", verify=b.verify)  # the noise is not told: one solver
    med = {}
    for noise in (0.3, 1.0):
        _, fr = _frames(noise, 80, seed=11)
        d2, err, sig, inferred = _errors(s.solve_frames(fr), fr)
        assert np.median(inferred) == pytest.approx(noise, rel=0.1)
        med[noise] = np.median(sig[:, 0])
    assert 2.4 < med[1.0] / med[0.3] < 4.0


def test_a_fitted_lens_shares_the_attitudes_uncertainty(build):
    """With k1 fitted per frame (--distortion k1), the lens terms are in the least squares: the attitude's
    sigmas are never smaller than the same frame's without them, and still calibrated."""
    from starsieve.identify.solvers import Solver
    from starsieve.io.rundir import open_run

    b = open_run(build)
    cam, fr = _frames(0.3, 60, seed=5)
    plain = Solver(b.catalog, cam, engine="c", verify=b.verify).solve_frames(fr)
    fitted = Solver(b.catalog, cam, engine="c", verify=b.verify, distortion="k1").solve_frames(fr)
    d2, *_ = _errors(fitted, fr)
    assert len(d2) >= 55 and d2.mean() < 4.5
    # the geometry's part ((J^T J)^-1: the covariance over the noise^2) of each frame fitted with k1
    gain = [(f["covariance"][k, k] / f["noise_px"] ** 2) / (p["covariance"][k, k] / p["noise_px"] ** 2)
            for p, f in zip(plain, fitted) for k in range(3)
            if p["solved"] and f["solved"] and f["fit"]["terms"] == "k1" and f["matches"] == p["matches"]]
    assert len(gain) >= 30 and np.median(gain) > 1.0 and min(gain) > 0.9


def test_solve_reports_the_uncertainty_and_names_both_directions(build, tmp_path):
    """solve --json: each solved frame's uncertainty (arcsec, the noise inferred) and the image centre beside
    the principal axis; a camera whose principal point is off the centre: the two apart by atan(|pp| / f),
    both named in the text."""
    from starsieve.camera import Camera
    from starsieve.camera.file import camera_json_bytes
    from starsieve.identify.frames import frames_csv_bytes
    from starsieve.identify.simulate import Detection, simulate_frames

    cam = Camera.of_field(15.0, width_px=1024, height_px=1024, detection_limit_mag=6.0, centroid_noise_px=0.3,
                          cx_px=30.0, cy_px=-40.0)
    source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    fr = simulate_frames(source, cam, Detection(), 5, seed=2)
    (tmp_path / "f.csv").write_bytes(frames_csv_bytes(fr))
    cam_file = tmp_path / "camera.json"
    cam_file.write_bytes(camera_json_bytes(cam))
    code, out, err = cli("solve", build, "--centroids", tmp_path / "f.csv", "--camera", cam_file, "--json",
                         tmp_path / "s.json")
    assert code == 0, err
    frames = json.loads((tmp_path / "s.json").read_text())["frames"]
    solved = [f for f in frames if f["solved"]]
    assert len(solved) >= 4
    want = math.degrees(math.atan(50.0 / cam.focal_px))
    for f in solved:
        u = f["uncertainty"]
        assert 1.0 < u["cross_x_arcsec"] < 20.0 and u["roll_arcsec"] > u["cross_x_arcsec"]
        assert u["cross_arcsec"] == pytest.approx(math.hypot(u["cross_x_arcsec"], u["cross_y_arcsec"]), abs=1e-3)
        assert u["noise_px"] == pytest.approx(0.3, rel=0.4)
        c = f["image_centre"]
        a = np.radians([f["ra_deg"], f["dec_deg"], c["ra_deg"], c["dec_deg"]])
        sep = math.degrees(math.acos(min(1.0, math.sin(a[1]) * math.sin(a[3]) +
                                         math.cos(a[1]) * math.cos(a[3]) * math.cos(a[0] - a[2]))))
        assert sep == pytest.approx(want, rel=1e-3)
    assert "(principal axis; image centre RA" in out and "1-sigma" in out
