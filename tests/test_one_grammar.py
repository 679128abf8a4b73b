"""What a user writes is read one way or refused: a number is ASCII digits (no '٥', no '5 %'), --fov's two
numbers are both used or refused in every command, and a camera file says each thing once and consistently."""

import json

import pytest

from conftest import cli
from starsieve.camera import Camera, camera_json_bytes
from starsieve.numbers import NotANumber, parse_float, parse_int

FAST = ("--samples", "2000", "--stats-samples", "200")


def one_error_line(code, err):
    assert code == 2 and err.startswith("starsieve: error: ") and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("text", ["٥", "５", "5 ", " 5", "5 %", "1_0", "0x10", "inf", "-nan", "1e999", "", "+", ".",
                                  "1e", "e5", "1,5"])
def test_what_python_reads_as_a_number_and_a_user_never_means_is_refused(text):
    with pytest.raises(NotANumber):
        parse_float(text)


@pytest.mark.parametrize("text, value", [("5", 5.0), ("-0.5", -0.5), ("+.25", 0.25), ("1e-3", 1e-3), ("2.", 2.0),
                                         ("1E+2", 100.0)])
def test_numbers_as_written(text, value):
    assert parse_float(text) == value


def test_integers_are_digits():
    assert parse_int("-12") == -12
    for bad in ("١٢", "1.0", "1e3", " 1", "1_000"):
        with pytest.raises(NotANumber):
            parse_int(bad)


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("grammar")
    assert cli("build", *FAST, "--out", d / "nav")[0] == 0
    assert cli("simulate", d / "nav", "--frames", "1", "--seed", "2", "--fov", "11.4", "--height", "768",
               "--images", d / "sky")[0] == 0
    return d


@pytest.mark.parametrize("share", ["٥%", "5 %", "5%%", "%", "5 5%"])
def test_fov_error_takes_the_one_grammar(base, share):
    code, out, err = cli("solve", base / "nav", "--images", base / "sky", "--fov", "11.4", "--fov-error", share,
                         "--any-field")
    one_error_line(code, err)
    assert "--fov-error" in err and "is not a share" in err and out == ""


@pytest.mark.parametrize("args", [("--mag-limit", "٥.٦"), ("--samples", "١٠٠٠"), ("--fov", "١٥")])
def test_a_build_option_in_other_digits_is_refused(tmp_path, args):
    code, _, err = cli("build", *FAST, *args, "--out", tmp_path / "o")
    one_error_line(code, err)
    assert not (tmp_path / "o").exists()


def test_solve_images_uses_both_numbers_of_fov_or_refuses(base):
    code, out, err = cli("solve", base / "nav", "--images", base / "sky", "--fov", "11.4x9.5", "--any-field")
    one_error_line(code, err)
    assert "11.4 deg across is 8.562 deg high" in err and "not 9.5" in err and out == ""
    code, out, err = cli("solve", base / "nav", "--images", base / "sky", "--fov", "11.4x8.57", "--any-field")
    assert code == 0 and "1 of 1 frames solved" in out, err


def test_simulate_refuses_a_fov_height_its_height_contradicts(base, tmp_path):
    code, _, err = cli("simulate", base / "nav", "--frames", "1", "--fov", "11.4x5", "--height", "768",
                       "--images", tmp_path / "s")
    one_error_line(code, err)
    assert "1024 x 768 px" in err and "not 5" in err and not (tmp_path / "s").exists()
    code, _, err = cli("simulate", base / "nav", "--frames", "1", "--fov", "11.4x5", "--out", tmp_path / "f.csv")
    assert code == 0, err  # no height given: 11.4 x 5 deg, the height from it
    cam = json.loads((tmp_path / "f.truth.json").read_text())["camera"]
    assert cam["height_px"] == 448 and cam["fov_y_deg"] == pytest.approx(5.0, abs=0.01)  # 1024 tan(2.5) / tan(5.7)


def test_calibrate_refuses_a_fov_height_the_images_contradict(base, tmp_path):
    code, _, err = cli("calibrate", base / "sky", "--fov", "11.4x9.5", "--out", tmp_path / "c.json")
    one_error_line(code, err)
    assert "not 9.5" in err and not (tmp_path / "c.json").exists()


def camera_file(tmp_path, edit):
    text = camera_json_bytes(Camera.of_field(11.4, width_px=1024, height_px=768)).decode()
    p = tmp_path / "camera.json"
    p.write_text(edit(text))
    return p


@pytest.mark.parametrize("edit, says", [
    (lambda t: t.replace('"version": 1,', '"version": 1.0,'), "at version: 1.0"),
    (lambda t: t.replace('"k1": 0.0,', '"k1": 0.0, "k1": 0.3,'), "the key 'k1' appears twice"),
    (lambda t: json.dumps({**json.loads(t), "fov_x_deg": 20.0}), "fov_x_deg = 20.0 contradicts focal_px"),
    (lambda t: json.dumps({**json.loads(t), "fov_y_deg": 8.0}), "fov_y_deg = 8.0 contradicts focal_px"),
])
def test_a_camera_file_says_each_thing_once_and_consistently(base, tmp_path, edit, says):
    cam = camera_file(tmp_path, edit)
    for args in (("solve", base / "nav", "--images", base / "sky", "--camera", cam, "--any-field"),
                 ("simulate", base / "nav", "--frames", "1", "--camera", cam, "--out", tmp_path / "f.csv"),
                 ("build", *FAST, "--camera", cam, "--out", tmp_path / "b")):
        code, _, err = cli(*args)
        one_error_line(code, err)
        assert says in err and str(cam) in err, (args, err)
    assert not (tmp_path / "f.csv").exists() and not (tmp_path / "b").exists()


def test_a_camera_file_as_written_reads_back(base, tmp_path):
    cam = camera_file(tmp_path, lambda t: t)
    code, _, err = cli("solve", base / "nav", "--images", base / "sky", "--camera", cam, "--any-field")
    assert code == 0, err


def test_the_clis_camera_flags_take_the_models_ranges():
    """A flag that sets a number of the camera model takes the range the model takes: none of them drifts."""
    import argparse

    from starsieve.camera.model import RANGES
    from starsieve.cli import parser

    flags = {"--k1": "k1", "--k2": "k2", "--color-term": "color_term", "--detect-mag": "detection_limit_mag",
             "--detect-sigma": "detection_width_mag", "--centroid-noise": "centroid_noise_px"}
    seen = set()

    def walk(p):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    walk(sub)
            for opt in a.option_strings:
                if opt in flags:
                    lo, hi = RANGES[flags[opt]]
                    a.type(repr(lo)), a.type(repr(hi))  # both ends taken
                    for out in (lo - 1e-6 * max(1, abs(lo)), hi + 1e-6 * max(1, abs(hi))):
                        with pytest.raises(argparse.ArgumentTypeError):
                            a.type(repr(out))
                    seen.add(opt)

    walk(parser())
    assert seen == set(flags)
