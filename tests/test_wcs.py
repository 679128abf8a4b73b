"""A solved image's FITS WCS (TAN-SIP): astropy reads back what the camera model says, pixel by pixel, and
``solve --images --wcs DIR`` writes one header an image, a run of its own."""

import io
import json
import math
import warnings

import numpy as np
import pytest

from conftest import cli
from starsieve.camera import Camera, camera_json_bytes
from starsieve.identify.attitude import attitude_matrix
from starsieve.images.render import ImageModel, image_file_bytes, render_frames
from starsieve.images.wcs import wcs_file_bytes, wcs_header

fits = pytest.importorskip("astropy.io.fits")
from astropy.wcs import WCS, FITSFixedWarning  # noqa: E402


def read_wcs(data):
    """astropy's WCS of a header-only FITS file (bytes or path); it warns that such a file has no image."""
    header = fits.getheader(io.BytesIO(data) if isinstance(data, bytes) else data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FITSFixedWarning)
        return WCS(header), header


def sky_of(camera, R, x, y):
    """(RA, Dec) deg of frame pixels through the camera model: its lens, then the attitude."""
    d = camera.directions(x, y) @ R  # camera to ICRS: R^T d
    return np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 360.0, np.degrees(np.arcsin(d[:, 2]))


def separation_arcsec(ra1, dec1, ra2, dec2):
    a1, d1, a2, d2 = map(np.radians, (ra1, dec1, ra2, dec2))
    c = np.sin(d1) * np.sin(d2) + np.cos(d1) * np.cos(d2) * np.cos(a1 - a2)
    s = np.hypot(np.cos(d2) * np.sin(a1 - a2), np.cos(d1) * np.sin(d2) - np.sin(d1) * np.cos(d2) * np.cos(a1 - a2))
    return np.degrees(np.arctan2(s, c)) * 3600.0


def fits_pixels(camera, x, y):
    """FITS pixels (1-based, the first column's centre 1) of frame pixels (origin at the detector's centre)."""
    return x + (camera.width_px + 1) / 2.0, y + (camera.height_px + 1) / 2.0


@pytest.mark.parametrize("lens", [dict(cx_px=7.1, cy_px=-8.0, k1=0.109, k2=-0.3), dict(k1=-0.2),
                                  dict(cx_px=-20.0, cy_px=5.5)])
def test_astropy_reads_back_the_camera_model_pixel_by_pixel(lens):
    cam = Camera(width_px=1024, height_px=768, focal_px=5114.4, **lens)
    R = attitude_matrix(123.4, -41.9, 33.0)
    w, h = read_wcs(wcs_file_bytes(wcs_header(cam, R)))
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-512, 512, 500), rng.uniform(-384, 384, 500)
    ra, dec = sky_of(cam, R, x, y)
    wra, wdec = w.all_pix2world(*fits_pixels(cam, x, y), 1)
    assert separation_arcsec(wra, wdec, ra, dec).max() < 1e-4  # 0.1 mas: the header is the model
    px, py = w.all_world2pix(ra, dec, 1)  # and back, through the inverse polynomials
    fx, fy = fits_pixels(cam, x, y)
    assert np.hypot(px - fx, py - fy).max() < 1e-4
    assert h["NAXIS"] == 0 and h["CRPIX1"] == pytest.approx(cam.cx_px + 512.5)
    assert (h["CTYPE1"] == "RA---TAN-SIP") == bool(cam.k1 or cam.k2)  # SIP only for a lens
    assert ("A_ORDER" in h) == bool(cam.k1 or cam.k2)
    # the principal point is the principal axis's direction
    assert separation_arcsec(*w.all_pix2world([[h["CRPIX1"], h["CRPIX2"]]], 1)[0], 123.4, -41.9) < 1e-6


def test_a_pinhole_header_is_plain_tan_and_its_scale_is_the_focal_length():
    cam = Camera.of_field(10.0, width_px=1000, height_px=1000)
    w, h = read_wcs(wcs_file_bytes(wcs_header(cam, attitude_matrix(0.0, 0.0, 0.0))))
    assert h["CTYPE1"] == "RA---TAN" and "A_ORDER" not in h
    # at the centre one pixel spans atan(1 / f); roll 0 turns the detector's y axis (down the image) north
    assert abs(math.hypot(h["CD1_1"], h["CD2_1"]) - math.degrees(1.0 / cam.focal_px)) < 1e-12
    ra, dec = w.all_pix2world([[500.5, 500.5 + 100.0]], 1)[0]  # 100 px down the image
    assert abs(ra) < 1e-9 and dec == pytest.approx(math.degrees(math.atan(100.0 / cam.focal_px)), abs=1e-9)


@pytest.fixture(scope="module")
def lens_images(tmp_path_factory, embedded_j2000):
    """Six images of a camera with a principal point and k1, its camera file, and their truth."""
    d = tmp_path_factory.mktemp("wcs")
    cam = Camera.of_field(11.4, width_px=1024, height_px=768).replace(cx_px=12.0, cy_px=-8.0, k1=0.1,
                                                                      detection_limit_mag=7.0,
                                                                      centroid_noise_px=0.1)
    (d / "camera.json").write_bytes(camera_json_bytes(cam))
    (d / "img").mkdir()
    truth = []
    for k, fr in enumerate(render_frames(embedded_j2000, cam, ImageModel(zero_point_e=1e6), 6, seed=5)):
        (d / "img" / f"f{k}.tif").write_bytes(image_file_bytes(fr.pixels))
        truth.append(fr)
    code, _, err = cli("build", "--camera", d / "camera.json", "--samples", "20000", "--stats-samples", "2000",
                       "--out", d / "nav")
    assert code == 0, err
    return d, cam, truth


def test_solve_writes_a_header_of_each_solved_image_that_puts_its_stars_where_they_are(lens_images, tmp_path):
    from starsieve.io.rundir import open_run

    d, cam, truth = lens_images
    out_dir = d / "nav"
    code, out, err = cli("solve", out_dir, "--images", d / "img", "--camera", d / "camera.json",
                         "--wcs", tmp_path / "wcs", "--json", tmp_path / "s.json")
    assert code == 0, err
    assert "wrote " in out and "6 FITS WCS headers (TAN-SIP)" in out
    run = open_run(tmp_path / "wcs", "wcs")  # a run: its manifest lists the six and nothing else
    assert sorted(run.files) == [f"f{k}.wcs" for k in range(6)]
    doc = json.loads((tmp_path / "s.json").read_text())
    build = open_run(out_dir, "build")
    where = {int(i): (a, b) for cat in (build.catalog, build.verify) for i, a, b in zip(cat.id, cat.ra_deg,
                                                                                      cat.dec_deg)}  # and its tier
    for k, fr in enumerate(truth):
        w, h = read_wcs(run.files[f"f{k}.wcs"])
        assert h["A_ORDER"] >= 3 and "MATCHED" in h
        # the true stars' true pixels land on their true places, to the solve's own attitude error
        bright = np.flatnonzero(fr.vmag < 6.5)
        x, y = fr.x[bright], fr.y[bright]
        ra, dec = w.all_pix2world(*fits_pixels(cam, x, y), 1)
        R = attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg)
        err = separation_arcsec(ra, dec, *sky_of(cam, R, x, y))
        assert np.sqrt(np.mean(err ** 2)) < 2.0, k  # 0.2-0.8" here
        # and the stars the solve matched: the positions it reports, through the header, onto the catalog
        f = doc["frames"][k]
        assert f["solved"] and len(f["x"]) == len(f["ids"])
        ids = np.array(f["ids"])
        hit = np.flatnonzero(ids > 0)
        assert hit.size >= 6
        ra, dec = w.all_pix2world(*fits_pixels(cam, np.array(f["x"])[hit], np.array(f["y"])[hit]), 1)
        err = separation_arcsec(ra, dec, *np.array([where[i] for i in ids[hit]]).T)
        assert np.sqrt(np.mean(err ** 2)) < 3.0, k  # 0.5-1.5" here: the centroids' noise, 0.03 px of 40"


def test_solve_wcs_is_refused_before_any_work(built, lens_images, tmp_path):
    d, _, _ = lens_images
    out_dir, _ = built
    frames = tmp_path / "f.csv"
    assert cli("simulate", out_dir, "--frames", "2", "--out", frames)[0] == 0
    code, _, err = cli("solve", out_dir, "--centroids", frames, "--wcs", tmp_path / "w")
    assert code == 2 and "--wcs writes the world coordinates of images: give --images" in err
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for sub in ("a", "b"):
        (tmp_path / sub / "f0.tif").write_bytes((d / "img" / "f0.tif").read_bytes())
    code, _, err = cli("solve", out_dir, "--images", tmp_path / "a", tmp_path / "b", "--camera", d / "camera.json",
                       "--wcs", tmp_path / "w")
    assert code == 2 and "would both write f0.wcs" in err
    code, _, err = cli("solve", out_dir, "--images", d / "img", "--camera", d / "camera.json", "--wcs", d)
    assert code == 2 and "an input of this command" in err  # the images' folder: never written over
    code, _, err = cli("solve", out_dir, "--images", d / "img", "--camera", d / "camera.json", "--wcs",
                       tmp_path / "w", "--json", tmp_path / "w" / "s.json")
    assert code == 2 and "is, or lies in, --wcs" in err
    assert not (tmp_path / "w").exists()
    for json_at in (tmp_path / "w", tmp_path / "w.lock"):  # the directory itself, or its lock: refused unsolved
        code, out, err = cli("solve", out_dir, "--images", d / "img", "--camera", d / "camera.json", "--wcs",
                             tmp_path / "w", "--json", json_at)
        assert code == 2 and "is, or lies in, --wcs" in err and out == ""
        assert not (tmp_path / "w").exists() and not (tmp_path / "w.lock").exists()


@pytest.mark.parametrize("name", ["ünï☃.tif", b"raw\xff\x01name.tif"])
def test_an_image_name_that_is_not_ascii_is_written_escaped(lens_images, tmp_path, name):
    import os

    d, _, _ = lens_images
    name = os.fsdecode(name) if isinstance(name, bytes) else name
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / name).write_bytes((d / "img" / "f0.tif").read_bytes())
    code, _, err = cli("solve", d / "nav", "--images", tmp_path / "in" / name, "--camera", d / "camera.json",
                       "--wcs", tmp_path / "w")
    assert code == 0, err
    (header_file,) = (tmp_path / "w").glob("*.wcs")
    history = " ".join(str(c) for c in read_wcs(header_file)[1]["HISTORY"])
    expect = "".join(chr(c) if 32 <= c <= 126 and c != 92 else f"\\x{c:02x}" for c in os.fsencode(name))
    assert f"solve of {expect}" in history and all(" " <= ch <= "~" for ch in history)


def test_no_image_solved_writes_no_wcs_run(lens_images, tmp_path):
    d, _, _ = lens_images
    (tmp_path / "in").mkdir()
    noise = np.random.default_rng(1).normal(1000, 10, (768, 1024)).clip(0, 65535).astype(np.uint16)
    import tifffile

    tifffile.imwrite(tmp_path / "in" / "dark.tif", noise)
    code, _, err = cli("solve", d / "nav", "--images", tmp_path / "in", "--camera", d / "camera.json",
                       "--wcs", tmp_path / "w")
    assert code == 1 and "nothing written to --wcs" in err
    assert not (tmp_path / "w").exists() and not (tmp_path / "w.lock").exists()


def test_solve_wcs_is_reproducible(lens_images, tmp_path):
    d, _, _ = lens_images
    runs = []
    for name in ("w1", "w2"):
        code, _, err = cli("solve", d / "nav", "--images", d / "img", "--camera", d / "camera.json",
                           "--wcs", tmp_path / name)
        assert code == 0, err
        runs.append({p.name: p.read_bytes() for p in (tmp_path / name).iterdir()})
    assert runs[0] == runs[1]
