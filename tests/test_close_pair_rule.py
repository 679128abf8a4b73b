"""The close-pair distance from the detector (screening/close_pair_rule.py), the PSF it reads from a
calibration (images/psf.py), and steps 1-2 taken from one deeper run (DepthSteps)."""

import math

import numpy as np
import pytest

from conftest import cli
from starsieve.camera import Camera
from starsieve.images.psf import psf_sigma_px
from starsieve.images.render import ImageModel, render_frames
from starsieve.images.stars import StarFinder
from starsieve.io.rundir import open_run
from starsieve.screening.close_pair_rule import camera_detector, close_pair_rule
from starsieve.screening.steps import DepthSteps, close_pairs, magnitude_limit


def test_an_8_deg_field_on_1024_px_keeps_pairs_30_of_its_pixels_apart():
    """By hand: the matcher's noisiest rung at 0.3 px noise is 0.3 * 2.5^2 = 1.875 px, its match radius 8
    sigma = 15 px, so two stars 30 px apart can never claim one centroid; the PSF of sigma 1 px blends to 2
    FWHM = 4.71 px. A pixel at the centre of an 8 deg field on 1024 px spans atan(tan(4 deg) / 512)."""
    rule = close_pair_rule(8.0, 8.0)
    pixel_deg = math.degrees(math.tan(math.radians(4.0)) / 512.0)
    assert rule["rule"] == "detector" and rule["confusion_px"] == 30.0
    assert rule["blend_px"] == pytest.approx(2 * 2.3548 * 1.0, abs=1e-3)
    assert rule["min_sep_deg"] == pytest.approx(30.0 * pixel_deg, rel=1e-5)  # 0.2348 deg, not the paper's 1
    assert rule["min_sep_deg"] == pytest.approx(0.234757, abs=1e-6)


def test_a_wide_psf_and_a_quiet_centroid_make_the_blend_the_limit():
    """Noise 0.05 px: the match radius is its floor of 3 px (6 px apart); a PSF of sigma 2 px blends to 9.42 px."""
    rule = close_pair_rule(8.0, 8.0, width_px=2048, psf_sigma_px=2.0, centroid_noise_px=0.05)
    assert rule["confusion_px"] == 6.0 and rule["min_sep_px"] == pytest.approx(4 * math.sqrt(2 * math.log(2)) * 2.0,
                                                                                abs=1e-3)
    assert rule["psf_from"] == "camera"
    assert rule["min_sep_deg"] == pytest.approx(rule["min_sep_px"] * math.degrees(math.tan(math.radians(4)) / 1024),
                                                rel=1e-4)


def test_the_paper_keeps_its_1_deg_and_a_given_distance_is_kept():
    assert close_pair_rule(15.0, 15.0) == {"rule": "paper", "min_sep_deg": 1.0}
    assert close_pair_rule(15.0, 15.0, width_px=1024) == {"rule": "paper", "min_sep_deg": 1.0}  # its detector
    assert close_pair_rule(15.0, 15.0, width_px=2048)["rule"] == "detector"  # another detector: its own pixels
    assert close_pair_rule(8.0, 8.0, given_deg=0.5) == {"rule": "given", "min_sep_deg": 0.5}


def test_a_camera_gives_its_focal_length_psf_and_noise():
    cam = Camera(1024, 768, 5114.3, centroid_noise_px=0.1, psf_sigma_px=0.64)
    rule = close_pair_rule(11.4, 8.5, **camera_detector(cam))
    # the noisiest rung 0.1 * 6.25 = 0.625 px: match radius 5 px, 10 px apart, 10 / 5114.3 rad
    assert rule["min_sep_px"] == pytest.approx(10.0, abs=1e-9)
    assert rule["min_sep_deg"] == pytest.approx(math.degrees(10.0 / 5114.3), rel=1e-5)
    assert rule["psf_sigma_px"] == 0.64 and rule["psf_from"] == "camera"


def test_build_records_the_rule_and_screens_with_it(tmp_path):
    code, _, err = cli("build", "--fov", "8x8", "--samples", "2000", "--stats-samples", "200", "--out", tmp_path / "a")
    assert code == 0, err
    rep = open_run(tmp_path / "a", "build").report
    rule = rep["parameters"]["close_pair_rule"]
    assert rule["rule"] == "detector" and rep["sensor"]["min_sep_deg"] == rule["min_sep_deg"]  # one run: exact
    assert rule["min_sep_deg"] == pytest.approx(0.234757, abs=2e-6)
    assert rep["steps"][1]["record"]["min_sep_deg"] == rule["min_sep_deg"]
    code, _, err = cli("build", "--samples", "2000", "--stats-samples", "200", "--out", tmp_path / "b")
    assert code == 0, err
    rep = open_run(tmp_path / "b", "build").report
    assert rep["parameters"]["close_pair_rule"] == {"rule": "paper", "min_sep_deg": 1.0}
    assert rep["sensor"]["min_sep_deg"] == 1.0
    code, _, err = cli("build", "--fov", "8x8", "--width", "4096", "--samples", "2000", "--stats-samples", "200",
                       "--out", tmp_path / "c")
    assert code == 0, err  # four times the pixels: a quarter of the distance
    assert open_run(tmp_path / "c", "build").report["sensor"]["min_sep_deg"] == pytest.approx(0.234757 / 4, rel=1e-4)


@pytest.mark.parametrize("policy", ["fainter-of-pair", "greedy"])
def test_steps_from_one_deeper_run_are_the_steps_run_at_each_depth(embedded_j2000, policy):
    """A star's fate in the close-pair step depends only on the brighter stars: the steps at V 5.0 ... 7.0
    cut from one run at V 7.5 are the steps run at each depth, stars, order and records alike."""
    deep = DepthSteps(embedded_j2000, 7.5, 0.3, policy)
    for mag in (5.0, 5.61, 6.3, 7.0, 7.5):
        want1 = magnitude_limit(embedded_j2000, mag)
        want2 = close_pairs(want1.catalog, 0.3, policy)
        got1, got2 = deep.steps(mag)
        assert got1.record == want1.record and got2.record == want2.record
        assert np.array_equal(got2.catalog.id, want2.catalog.id) and np.array_equal(got1.catalog.id, want1.catalog.id)
        assert got2.record["dropped"] > 0
    with pytest.raises(Exception, match="deeper"):
        deep.steps(7.6)


def test_the_psf_of_rendered_stars_is_the_one_drawn(embedded_j2000):
    """Images drawn with Gaussian PSFs of sigma 0.8 and 1.6 px: the fit, of a Gaussian integrated over each
    pixel as the images are drawn, finds each to 5% (a Gaussian sampled at pixel centres would read sqrt(sigma^2
    + 1/12): 0.85 for 0.8)."""
    cam = Camera.of_field(15.0, width_px=512)
    for sigma in (0.8, 1.6):
        frames = render_frames(embedded_j2000, cam, ImageModel(psf_sigma_px=sigma), 3, seed=4)
        for fr in frames:
            found = StarFinder(max_stars=50).find(fr.pixels)
            got = psf_sigma_px(fr.pixels, found)
            assert got == pytest.approx(sigma, rel=0.05), (sigma, got)


def test_no_star_to_fit_gives_no_psf():
    rng = np.random.default_rng(1)
    sky = rng.normal(100.0, 3.0, (64, 64))
    found = StarFinder(max_stars=10).find(sky)
    assert psf_sigma_px(sky, found) is None


def test_bad_detector_widths_and_bound_options_are_one_line_each(tmp_path):
    """--width out of range or not a number, --width beside --camera (whose file gives the detector), a
    lower_bound that is neither lp nor none, a --min-sep past 10 deg: exit 2, one line, nothing written."""
    from starsieve.camera import camera_json_bytes

    cam = tmp_path / "cam.json"
    cam.write_bytes(camera_json_bytes(Camera(1024, 1024, 3889.0)))
    cases = [(["--fov", "8x8", "--width", bad], "--width") for bad in ("8", "70000", "nan", "1e3", "wide")]
    cases += [(["--camera", cam, "--width", "2048"], "--width does not apply with --camera"),
              (["--method", "greedy-cover", "--method-option", "lower_bound=maybe"], "lower_bound"),
              (["--min-sep", "11"], "--min-sep"), (["--min-sep", "inf"], "--min-sep")]
    for k, (args, what) in enumerate(cases):
        out = tmp_path / f"o{k}"
        code, _, err = cli("build", *args, "--out", out)
        assert code == 2 and what in err, (args, err)
        assert len(err.strip().splitlines()) <= 2 and "Traceback" not in err and not out.exists(), (args, err)
