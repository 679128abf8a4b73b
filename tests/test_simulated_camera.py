"""A simulation of a camera is that camera: the real camera calibrated from its eight images (its principal
point moved to (+12, -8), k1 0.1), its images simulated from camera.json alone (no exposure option), and
calibrated again, give back its geometry, PSF, band and detection limit."""

import json

import pytest

from conftest import DATA, HIP, cli, need

IMAGES = DATA / "real_images"
pytestmark = [need(IMAGES / "SHA256SUMS"), need(HIP)]


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    d = tmp_path_factory.mktemp("roundtrip")
    code, _, err = cli("calibrate", IMAGES, "--catalog", HIP, "--fov", "11.4", "--out", d / "real.json")
    assert code == 0, err
    cam = json.loads((d / "real.json").read_text())
    cam.update(principal_point_px=[12.0, -8.0], k1=0.1)
    for k in ("fov_x_deg", "fov_y_deg"):
        cam.pop(k, None)
    (d / "cam.json").write_text(json.dumps(cam))
    code, out, err = cli("simulate", HIP, "--camera", d / "cam.json", "--frames", "16", "--seed", "3",
                         "--images", d / "sky")
    assert code == 0 and "note" not in err, err
    code, out, err = cli("calibrate", d / "sky", "--catalog", HIP, "--fov", "11.4", "--out", d / "back.json")
    assert code == 0, err
    return cam, json.loads((d / "back.json").read_text()), d


def test_the_geometry_comes_back(round_trip):
    cam, back, _ = round_trip
    assert abs(back["focal_px"] / cam["focal_px"] - 1.0) < 2e-4
    assert all(abs(a - b) < 1.5 for a, b in zip(back["principal_point_px"], cam["principal_point_px"]))
    assert abs(back["k1"] - cam["k1"]) < 0.01


def test_the_psf_band_and_detection_limit_come_back(round_trip):
    """What simulate used to render with its own defaults (PSF 1 px, 1e5 electrons a V 0 star) gave a PSF of
    1.03 px and a limit of 6.26 where the camera's was 7.73."""
    cam, back, _ = round_trip
    assert abs(back["psf_sigma_px"] / cam["psf_sigma_px"] - 1.0) < 0.10
    assert abs(back["detection_limit_mag"] - cam["detection_limit_mag"]) < 0.25
    assert abs(back["band"]["zero_point"] - cam["band"]["zero_point"]) < 0.05
    assert abs(back["band"]["color_term"] - cam["band"]["color_term"]) < 0.05


def test_an_exposure_option_overrides_the_camera_and_says_so(round_trip, tmp_path):
    _, _, d = round_trip
    code, out, err = cli("simulate", HIP, "--camera", d / "cam.json", "--frames", "1", "--psf-sigma", "1.5",
                         "--images", tmp_path / "s")
    assert code == 0 and "--psf-sigma overrides the exposure of the camera file" in err
    truth = json.loads((tmp_path / "s" / "truth.json").read_text())
    assert truth["model"]["psf_sigma_px"] == 1.5 and truth["model"]["sky_e"] != 100.0


def test_the_exposure_of_a_camera_is_its_zero_point_and_a_sky_of_2000_adu():
    from starsieve.camera import Camera
    from starsieve.images.render import ImageModel, camera_exposure

    cam = Camera.of_field(11.4, width_px=1024, height_px=768).replace(zero_point=-16.6, detection_limit_mag=7.7,
                                                                      psf_sigma_px=0.6)
    m = camera_exposure(cam, ImageModel(read_noise_e=0.0))
    assert m.psf_sigma_px == 0.6 and m.faintest_mag >= 10.2
    assert abs(m.zero_point_e / m.gain_e_per_adu / 10 ** (0.4 * 16.6) - 1.0) < 1e-9  # a band-0 star's ADU
    assert abs(m.sky_e / m.gain_e_per_adu - 2000.0) < 1e-6  # the sky 2000 ADU above the bias
    plain = cam.replace(zero_point=0.0)  # no zero point: not calibrated, the exposure left as given
    assert camera_exposure(plain, ImageModel()).zero_point_e == ImageModel().zero_point_e
