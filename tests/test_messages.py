"""A refusal names what the user gave: the option (--width, --fov-max, --wcs), the file and its key
(camera.json's principal_point_px), the nearest option to a misspelt one, and the words an option also takes
(--pool-mag auto); a library's own words never stand for ours."""

import json
import os

import numpy as np
import pytest

from conftest import cli
from starsieve.camera import Camera, camera_json_bytes

FAST = ("--samples", "2000", "--stats-samples", "200")


def one_error_line(code, err):
    assert code == 2 and err.startswith("starsieve: error: ") and len(err.strip().splitlines()) == 1, err


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("messages")
    assert cli("build", *FAST, "--out", d / "nav")[0] == 0
    assert cli("simulate", d / "nav", "--frames", "1", "--seed", "2", "--fov", "11.4", "--height", "768",
               "--images", d / "sky")[0] == 0
    return d


def test_a_detector_too_coarse_for_a_close_pair_rule_names_width(tmp_path):
    code, _, err = cli("build", *FAST, "--width", "16", "--out", tmp_path / "o")
    one_error_line(code, err)
    assert "--width 16 across a 15 deg field" in err and "min_sep_deg" not in err


def test_a_principal_point_on_the_detectors_edge_names_the_file_and_key(base, tmp_path):
    doc = json.loads(camera_json_bytes(Camera.of_field(11.4, width_px=1024, height_px=768)))
    doc["principal_point_px"] = [512.0, 384.0]
    (tmp_path / "corner.json").write_text(json.dumps(doc))
    for args in (("build", *FAST, "--camera", tmp_path / "corner.json", "--out", tmp_path / "o"),
                 ("simulate", base / "nav", "--frames", "1", "--camera", tmp_path / "corner.json",
                  "--out", tmp_path / "f.csv")):
        code, _, err = cli(*args)
        one_error_line(code, err)
        assert "corner.json: principal_point_px = [512.0, 384.0]" in err and "fov_x_deg" not in err
    assert not (tmp_path / "f.csv").exists()


def test_a_field_wider_than_a_hemisphere_across_its_diagonal_builds(tmp_path):
    """90 x 67.6 deg: its diagonal, 100.5 deg, past the cone of a hemisphere (the pair count said radius_deg)."""
    code, _, err = cli("build", *FAST, "--fov", "90x67.6", "--out", tmp_path / "o")
    assert code == 0, err
    (tmp_path / "c90.json").write_bytes(camera_json_bytes(Camera.of_field(90.0, width_px=1024, height_px=768)))
    code, _, err = cli("build", *FAST, "--camera", tmp_path / "c90.json", "--out", tmp_path / "c")
    assert code == 0, err


def test_the_pair_count_past_90_degrees_is_the_brute_forces():
    from conftest import sky
    from starsieve.evaluation.visibility import pair_database
    from starsieve.sensor import Sensor
    from starsieve.sky.geometry import radec_to_unit

    rng = np.random.default_rng(4)
    ra, dec = rng.uniform(0, 360, 700), np.degrees(np.arcsin(rng.uniform(-1, 1, 700)))
    cat = sky(ra, dec, np.full(700, 5.0))
    xyz = radec_to_unit(ra, dec)
    for fov in ((90.0, 67.6), (60.0, 60.0), (89.0, 89.0)):
        s = Sensor(*fov)
        sep = np.degrees(np.arccos(np.clip(xyz @ xyz.T, -1, 1)))
        want = int(np.count_nonzero(np.triu(sep <= s.diagonal_deg, 1)))
        assert pair_database(cat, s)["entries"] == want, fov


@pytest.mark.parametrize("args, says", [
    (("solve", "{nav}", "--images", "{sky}", "--fov", "11.4", "--fov-error", "-5%"), "--fov-error '-5%' is out of range"),
    (("build", "--boresight", "-1e300,10", "--out", "{tmp}/o"), "--boresight = '-1e300,10' is outside"),
    (("build", "--mag-limit", "-7", "--out", "{tmp}/o"), "--mag-limit: -7 is out of range"),
    (("build", "--fov-maxx", "21", "--out", "{tmp}/o"), "unrecognized argument '--fov-maxx' (did you mean --fov-max?)"),
    (("build", "--pool-mag", "autp", "--out", "{tmp}/o"), "give a magnitude or auto"),
    (("build", "--verify-mag", "nun", "--out", "{tmp}/o"), "give a magnitude or auto or none"),
])
def test_argparse_refusals_say_what_was_meant(base, tmp_path, args, says):
    args = [a.format(nav=base / "nav", sky=base / "sky", tmp=tmp_path) for a in args]
    code, out, err = cli(*args)
    one_error_line(code, err)
    assert says in err and "expected one argument" not in err and "starsieve: error: starsieve:" not in err
    assert not (tmp_path / "o").exists()


def test_a_fifo_given_as_an_image_is_told_to_give_an_image(tmp_path):
    os.mkfifo(tmp_path / "f.tif")
    code, _, err = cli("centroids", tmp_path / "f.tif", "--out", tmp_path / "c.csv")
    one_error_line(code, err)
    assert "give an image file" in err and "catalog" not in err


def test_a_gaia_csv_with_a_byte_order_mark_reads_as_gaia(tmp_path):
    pytest.importorskip("astropy")
    from test_gaia import write_export

    write_export(tmp_path / "g.csv")
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + (tmp_path / "g.csv").read_bytes())
    code, out, err = cli("stats", tmp_path / "bom.csv", "--stats-samples", "100")
    assert code == 0 and "--source-epoch" not in err, err


def test_a_lock_that_cannot_be_made_names_the_lock_not_its_temporary_file(base):
    code, _, err = cli("solve", base / "nav", "--images", base / "sky", "--fov", "11.4", "--any-field",
                       "--wcs", "/proc/x")
    one_error_line(code, err)
    assert "--wcs = '/proc/x': cannot create its lock /proc/x.lock" in err and ".x.lock." not in err


def test_a_broken_tiff_speaks_our_words(base, tmp_path):
    (tmp_path / "cut.tif").write_bytes((base / "sky" / "frame_000000.tif").read_bytes()[:300])
    code, _, err = cli("centroids", tmp_path / "cut.tif", "--out", tmp_path / "c.csv")
    one_error_line(code, err)
    assert "not a readable TIFF image (300 bytes" in err and "ValueError" not in err


def test_an_image_of_a_star_or_two_is_written_with_a_note(tmp_path):
    from PIL import Image

    a = np.full((300, 400), 40, np.uint8)
    a[100:104, 200:204] = 255
    Image.fromarray(a).save(tmp_path / "shot.png")
    code, out, err = cli("centroids", tmp_path / "shot.png", "--out", tmp_path / "c.csv")
    assert code == 0 and "1 star (" in out and "(1 frame, 1 star)" in out
    assert "held fewer than the 4 stars a solve needs" in err


def test_report_and_wcs_name_what_they_were_given(base, tmp_path):
    code, _, err = cli("report", base / "sky")
    one_error_line(code, err)
    assert "a starsieve images run, not a build run" in err and "--out" not in err
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "f.tif").write_bytes((base / "sky" / "frame_000000.tif").read_bytes())
    code, _, err = cli("solve", base / "nav", "--images", tmp_path / "in", "--fov", "11.4", "--any-field",
                       "--wcs", base / "sky")
    one_error_line(code, err)
    assert err.startswith(f"starsieve: error: --wcs = '{base / 'sky'}'")
