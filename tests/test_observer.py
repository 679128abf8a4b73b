"""The observation: solve --time and --velocity move the catalog to the frames' date and take their
observer's aberration out (observer.py, pyerfa's dtf2d, epv00 and ab); frames simulated from a sky seen at
30 km/s are solved at the bound only when the velocity is told."""

import json

import numpy as np
import pytest

import starsieve
from conftest import cli

ARGS = ("--samples", "5000", "--stats-samples", "500")


def test_a_time_is_parsed_to_its_epoch_and_a_bad_one_refused():
    from starsieve.observer import Observation, parse_time

    jd = parse_time("2019-07-29T20:47:26")
    epoch = Observation(jd).epoch_yr
    # J2019.5 is JD 2458667.375, 2019-07-02 21:00 TT: 26 days and 23:47:26 later, and TT - UTC's 69.184 s
    assert epoch == pytest.approx(2019.5 + (26.0 + (23 + 47 / 60 + 26 / 3600 + 69.184 / 3600) / 24) / 365.25,
                                  abs=1e-8)
    assert parse_time("2019-07-29T20:47:26Z") == jd == parse_time("2019-07-29 20:47:26+00:00")
    for bad in ("yesterday", "2019-13-01T00:00:00", "2019-07-32", "1850-01-01", "2019-07-29T25:00:00", "nan"):
        with pytest.raises(starsieve.StarsieveError, match="--time"):
            parse_time(bad)


def test_the_earths_velocity_and_its_aberration():
    """epv00's barycentric velocity is the orbit's (29.3-30.3 km/s, perpendicular to the Sun's direction in
    about a year's cycle); a sky seen at 30 km/s moves by v/c sin(angle to the apex), 20.6" at most."""
    from starsieve.observer import aberrate, earth_velocity_km_s, parse_time

    speeds = [np.linalg.norm(earth_velocity_km_s(parse_time(f"2019-{m:02d}-01"))) for m in range(1, 13)]
    assert 29.2 < min(speeds) < max(speeds) < 30.4 and max(speeds) - min(speeds) > 0.8  # perihelion in January
    cat = starsieve.read_embedded()
    v = np.array([0.0, 30.0, 0.0])
    moved = aberrate(cat, v)
    a, b = cat.unit_vectors(), moved.unit_vectors()
    shift = np.degrees(np.arccos(np.clip((a * b).sum(axis=1), -1, 1))) * 3600
    sin_apex = np.linalg.norm(np.cross(a, v / 30.0), axis=1)
    assert np.allclose(shift, 30.0 / 299792.458 * 206264.806 * sin_apex, atol=0.01)
    assert 20.5 < shift.max() < 20.7
    assert ((b - a) @ v > 0).all()  # towards the apex


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    out = tmp_path_factory.mktemp("obs") / "nav"
    code, _, err = cli("build", *ARGS, "--out", out)
    assert code == 0, err
    return out


def test_a_moving_observers_frames_solve_at_the_bound_only_with_its_velocity(build):
    """Frames of a sky seen at 30 km/s (the Earth's orbital speed), 0.3 px: solved against the catalog as it
    is, the attitude is off by the aberration (about 10-20"); against the catalog as that observer sees it, the
    error is the noise's, several times smaller."""
    from starsieve.camera import Camera
    from starsieve.identify.simulate import Detection, simulate_frames
    from starsieve.identify.solvers import Solver
    from starsieve.identify.uncertainty import ARCSEC_PER_RAD, error_rotation
    from starsieve.io.rundir import open_run
    from starsieve.observer import Observation, observed

    b = open_run(build)
    obs = Observation(None, [21.0, -18.0, 10.0], None, "--velocity")  # 29.4 km/s
    cam = Camera.of_field(15.0, width_px=1024, height_px=1024, detection_limit_mag=6.0, centroid_noise_px=0.3)
    seen = observed(starsieve.propagate(starsieve.read_embedded(), 2000.0), obs)
    fr = simulate_frames(seen, cam, Detection(), 60, seed=3)
    truth = fr.attitudes()
    rms = {}
    for told in (False, True):
        cat, ver = (observed(b.catalog, obs), observed(b.verify, obs)) if told else (b.catalog, b.verify)
        res = Solver(cat, cam, engine="c", verify=ver).solve_frames(fr)
        e = np.array([error_rotation(r["R"], truth[k]) for k, r in enumerate(res) if r["solved"]]) * ARCSEC_PER_RAD
        assert len(e) >= 58
        rms[told] = float(np.sqrt((e[:, :2] ** 2).mean()))
    assert 8.0 < rms[False] < 25.0
    assert rms[True] < 6.0 and rms[False] > 2.5 * rms[True]


def test_solve_takes_the_time_and_the_velocity_and_says_so(build, tmp_path):
    from starsieve.camera import Camera
    from starsieve.identify.frames import frames_csv_bytes
    from starsieve.identify.simulate import Detection, simulate_frames

    cam = Camera.of_field(15.0, width_px=1024, height_px=1024)
    fr = simulate_frames(starsieve.propagate(starsieve.read_embedded(), 2000.0), cam, Detection(), 3, seed=1)
    (tmp_path / "f.csv").write_bytes(frames_csv_bytes(fr))
    code, out, err = cli("solve", build, "--centroids", tmp_path / "f.csv", "--time", "2019-07-29T20:47:26",
                         "--json", tmp_path / "s.json")
    assert code == 0, err
    assert "the catalog moved from epoch 2000 to 2019.57" in err and "(the Earth's (annual aberration))" in err
    rec = json.loads((tmp_path / "s.json").read_text())["observation"]
    assert rec["epoch_yr"] == pytest.approx(2019.5748, abs=1e-3) and 29 < np.linalg.norm(rec["velocity_km_s"]) < 31
    code, out, err = cli("solve", build, "--centroids", tmp_path / "f.csv", "--velocity", "0,0,7.5")
    assert code == 0 and "no --time: the catalog is taken at its epoch, 2000" in err and "7.50 km/s" in err
    for flag, value in (("--velocity", "1,2"), ("--velocity", "nan,0,0"), ("--velocity", "3e5,0,0"),
                        ("--time", "2019-02-30T00:00:00")):
        code, out, err = cli("solve", build, "--centroids", tmp_path / "f.csv", flag, value)
        assert code == 2 and flag in err and value in err and len(err.strip().splitlines()) == 1, err
