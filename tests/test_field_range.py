"""A field known to a share of itself (``--fov-error``): the fields F (1 +- E) across, their focal range, and
the bands a wide pass is searched in, the same in the Python reference and the C core."""

import math

import numpy as np
import pytest

from starsieve import _core
from starsieve.camera import Camera, field_deg, focal_range
from starsieve.errors import ParameterError
from starsieve.identify.matcher import BAND_TOLERANCE, MAX_FOCAL_TOLERANCE, focal_bands


@pytest.mark.parametrize("fov,share", [(15.0, 0.35), (11.4, 0.05), (10.0, 0.5), (90.0, 0.5), (2.0, 0.001)])
def test_the_range_is_the_fields_given(fov, share):
    """The two ends of the focal range see exactly the fields F (1 - E) and F (1 + E) across the width."""
    f0, tol = focal_range(fov, share, 1024)
    assert math.isclose(field_deg(f0 * (1.0 + tol), 1024), fov * (1.0 - share), rel_tol=1e-12)
    assert math.isclose(field_deg(f0 * (1.0 - tol), 1024), fov * (1.0 + share), rel_tol=1e-12)
    assert tol <= MAX_FOCAL_TOLERANCE


def test_fifteen_degrees_to_35_percent_covers_ten_degree_cameras():
    """The case the option was made for: 15 deg +- 35% is 9.75 .. 20.25 deg, so a 10 deg camera is inside
    (a focal-length share of 35% would have covered 11.1 .. 22.9 deg only)."""
    f0, tol = focal_range(15.0, 0.35, 1024)
    ten = Camera.of_field(10.0, width_px=1024).focal_px
    assert f0 * (1 - tol) < ten < f0 * (1 + tol)
    assert field_deg(Camera.of_field(15.0, width_px=1024).focal_px * 1.35, 1024) > 11.1  # the old reading


def test_a_share_out_of_range_is_refused():
    for bad in (float("nan"), -0.1, 1.0, float("inf")):
        with pytest.raises(ParameterError):
            focal_range(15.0, bad, 1024)


@pytest.mark.parametrize("tol", [0.0, 0.001, BAND_TOLERANCE, BAND_TOLERANCE * 1.0001, 0.05, 0.1, 0.3535, 0.5,
                                 MAX_FOCAL_TOLERANCE])
def test_bands_tile_the_pass_and_python_gives_the_cores_numbers(tol):
    f = 4435.0
    py, c = focal_bands(f, tol), _core.lis_bands(f, tol)
    assert len(py) == len(c)
    for (fp, tp), (fc, tc) in zip(py, c):
        assert math.isclose(fp, fc, rel_tol=1e-14) and math.isclose(tp, tc, rel_tol=1e-14, abs_tol=1e-300)
    if len(py) == 1:
        assert tol <= BAND_TOLERANCE and py == [(f, tol)]
        return
    lo = sorted((fb * (1 - tb), fb * (1 + tb)) for fb, tb in py)
    assert math.isclose(lo[0][0], f * (1 - tol), rel_tol=1e-12) and math.isclose(lo[-1][1], f * (1 + tol), rel_tol=1e-12)
    assert all(math.isclose(a[1], b[0], rel_tol=1e-12) for a, b in zip(lo, lo[1:]))  # no gap, no overlap
    tb = py[0][1]
    assert tb <= BAND_TOLERANCE * (1 + 1e-12)
    one_fewer = math.exp(math.log((1 + tol) / (1 - tol)) / (len(py) - 1))
    assert (one_fewer - 1) / (one_fewer + 1) > BAND_TOLERANCE  # the fewest bands that stay that narrow
    rank = np.argsort(np.argsort([fb for fb, _ in py]))  # the middle band first, then outward
    dist = np.abs(rank - (len(py) - 1) / 2.0)
    assert np.all(np.diff(dist) >= 0) and len(set(rank.tolist())) == len(py)


def test_frames_of_cameras_across_the_range_are_solved_alike_by_both_engines(embedded_j2000):
    """Frames of a 12 and a 20 deg camera, the field given as 15 deg +- 35%: both solved at the true scale by the
    C core and the Python reference, with the same ids, none wrong."""
    import starsieve
    from starsieve.identify.frames import Detection
    from starsieve.identify.score import score
    from starsieve.identify.simulate import simulate_frames
    from starsieve.identify.solvers import Solver

    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(fov_x_deg=12.0, fov_y_deg=12.0), samples=20000).catalog
    f0, tol = focal_range(15.0, 0.35, 1024)
    search = Camera.of_field(15.0, width_px=1024, height_px=1024).replace(focal_px=f0)
    for fov, n in ((12.0, 2), (20.0, 2)):
        cam = Camera.of_field(fov, width_px=1024, height_px=1024)
        frames = simulate_frames(embedded_j2000, cam, Detection(), n, seed=21)
        res = {e: Solver(nav, search, "builtin", engine=e, focal_tolerance=(tol,)).solve_frames(frames)
               for e in ("c", "python")}
        sc = score(frames, res["c"], nav.id)
        assert sc["false"] == 0 and sc["available"] == n, (fov, sc)
        for a, b in zip(res["c"], res["python"]):
            assert a["solved"] == b["solved"] and np.array_equal(a["ids"], b["ids"])
            if a["solved"]:
                assert abs(a["focal_px"] / cam.focal_px - 1) < 1e-3


def test_no_field_needs_a_build_for_a_range_and_says_why(built, tmp_path):
    """solve --images with no --fov on a build without --fov-max, --fov-error without --fov, and a --fov-max
    narrower than the build's field: one line each, exit 2, nothing written."""
    from conftest import cli
    from starsieve.images.render import image_file_bytes

    d = tmp_path / "imgs"
    d.mkdir()
    (d / "a.tif").write_bytes(image_file_bytes(np.zeros((64, 64), np.uint16)))
    out, _ = built
    code, _, err = cli("solve", out, "--images", d)
    assert code == 2 and "--images needs --fov" in err and "--fov-max" in err and "Traceback" not in err
    code, _, err = cli("build", "--fov", "15", "--fov-max", "12", "--out", tmp_path / "narrow")
    assert code == 2 and "--fov-max 12 is narrower than the field the catalog is built for, 15 deg" in err
    assert not (tmp_path / "narrow").exists()
    for bad in ("nan", "inf", "0", "91", "wide"):
        code, _, err = cli("build", "--fov-max", bad, "--out", tmp_path / "bad")
        assert code == 2 and "--fov-max" in err and len(err.strip().splitlines()) <= 2 and "Traceback" not in err
        assert not (tmp_path / "bad").exists()
    code, _, err = cli("build", "--fov", "15", "--fov-max", "20", "--samples", "2000", "--stats-samples", "200",
                       "--out", tmp_path / "ranged")
    assert code == 0, err
    js = tmp_path / "s.json"
    code, _, err = cli("solve", tmp_path / "ranged", "--images", d, "--fov-error", "10%", "--json", js)
    assert code == 2 and "--fov-error needs --fov" in err and not js.exists()


def test_the_widest_field_served_is_the_focal_ranges_edge():
    from starsieve.camera import fields_as_share, widest_field_deg

    for lo in (0.5, 5.0, 10.0, 20.0):
        hi = widest_field_deg(lo, MAX_FOCAL_TOLERANCE)
        if hi < 90.0:
            assert focal_range(*fields_as_share(lo, hi), 1024)[1] == pytest.approx(MAX_FOCAL_TOLERANCE, rel=1e-9)
            assert focal_range(*fields_as_share(lo, hi * 0.999), 1024)[1] < MAX_FOCAL_TOLERANCE
    assert widest_field_deg(10.0, MAX_FOCAL_TOLERANCE) == pytest.approx(62.96, abs=0.01)


def test_a_fov_max_no_search_serves_is_refused_at_build_and_the_widest_one_works(tmp_path):
    from conftest import cli

    fast = ("--samples", "2000", "--stats-samples", "200")
    code, _, err = cli("build", "--fov", "10x7.5", "--fov-max", "90", *fast, "--out", tmp_path / "B")
    assert code == 2 and "--fov-max 90" in err and "62.96 deg across at most" in err and not (tmp_path / "B").exists()
    assert cli("build", "--fov", "10x7.5", "--fov-max", "62.9", *fast, "--out", tmp_path / "B")[0] == 0
    code, out, err = cli("export", tmp_path / "B", "--format", "flight", "--out", tmp_path / "B.flight")
    assert code == 0 and "fields served: 10.0000 to 62.9000" in out, err
    assert cli("simulate", tmp_path / "B", "--frames", "1", "--seed", "3", "--images", tmp_path / "sky")[0] == 0
    code, out, err = cli("solve", tmp_path / "B", "--images", tmp_path / "sky")
    assert code == 0 and "1 of 1 frames solved" in out, err
    # centroids with no field: the build's range too, as images (its narrowest field alone solved none of these)
    assert cli("simulate", tmp_path / "B", "--frames", "10", "--seed", "4", "--fov", "14x10.5",
               "--out", tmp_path / "f14.csv")[0] == 0
    code, out, err = cli("solve", tmp_path / "B", "--centroids", tmp_path / "f14.csv")
    assert code == 0 and "available 100.00%" in out and "searching the build's range" in err, err
