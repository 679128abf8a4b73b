"""Hostile input, case by case: nothing is read silently wrong. Each case exits 2 with one line and writes
nothing, or, where the input is fine after all (a byte-order mark, a frame without centroids), reads what
was meant."""

import json
import random

import numpy as np
import pytest

import starsieve
from conftest import cli
from starsieve.io.rundir import MANIFEST
from test_readers import HIP1, hip_line

FAST = ("--samples", "2000", "--stats-samples", "200")
BOM = b"\xef\xbb\xbf"


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    assert cli("build", *FAST, "--out", d / "base")[0] == 0
    assert cli("simulate", d / "base", "--frames", "20", "--seed", "3", "--out", d / "fr.csv")[0] == 0
    return d


def one_error_line(code, err):
    assert code == 2 and err.startswith("starsieve: error: ") and len(err.strip().splitlines()) == 1, err


# ---- a byte-order mark is skipped, not read into the first field ----

def test_a_bom_before_a_catalog_csv_keeps_its_ids(base, tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(BOM + (base / "base" / "catalog.csv").read_bytes())
    cat = starsieve.read_csv(bom, epoch_yr=2000.0)
    plain = starsieve.read_csv(base / "base" / "catalog.csv", epoch_yr=2000.0)
    assert np.array_equal(cat.id, plain.id) and cat.id[0] != 1


def test_a_bom_before_a_centroid_file_keeps_its_frames(base, tmp_path):
    bom = tmp_path / "bom.csv"
    bom.write_bytes(BOM + (base / "fr.csv").read_bytes())
    from starsieve.identify.frames import read_centroids

    assert len(read_centroids(bom)) == len(read_centroids(base / "fr.csv")) == 20


# ---- digit separators are not numbers ----

@pytest.mark.parametrize("row, field", [("1_01.28,-16.7,1.0", "ra_deg"), ("101.28,-16.7,1_0", "vmag")])
def test_an_underscore_in_a_catalog_number_is_an_error(tmp_path, row, field):
    p = tmp_path / "u.csv"
    p.write_text(f"ra_deg,dec_deg,vmag\n10,20,3\n{row}\n")
    code, _, err = cli("stats", p, "--source-epoch", "2000")
    one_error_line(code, err)
    assert f"line 3: field {field}" in err and "not a number" in err


def test_an_underscore_in_an_id_or_a_centroid_is_an_error(base, tmp_path):
    p = tmp_path / "ids.csv"
    p.write_text("id,ra_deg,dec_deg,vmag\n10,10,20,3\n1_0,30,40,3\n")
    code, _, err = cli("stats", p, "--source-epoch", "2000")
    one_error_line(code, err)
    assert "line 3: field id is '1_0': not an integer" in err
    c = tmp_path / "c.csv"
    c.write_text("frame,x,y,mag\n0,1_000,5,3\n")
    code, _, err = cli("solve", base / "base", "--centroids", c)
    one_error_line(code, err)
    assert "line 2: field x is '1_000': not a number" in err
    code, _, err = cli("build", "--fov", "1_5", "--out", tmp_path / "o")
    one_error_line(code, err)
    assert not (tmp_path / "o").exists()


# ---- ids name one star each ----

def test_a_repeated_id_in_a_csv_or_hipparcos_file_is_an_error(tmp_path):
    p = tmp_path / "dup.csv"
    p.write_text("id,ra_deg,dec_deg,vmag\n7,10,20,3\n8,30,40,3\n7,50,60,3\n")
    code, _, err = cli("build", *FAST, "--catalog", p, "--source-epoch", "2000", "--out", tmp_path / "o")
    one_error_line(code, err)
    assert "line 4: field id is 7: repeats another entry's id (as at line 2)" in err
    hip = tmp_path / "hip.dat"
    hip.write_text(HIP1 + "\n" + hip_line(H8="010.00000000") + "\n")
    code, _, err = cli("stats", hip)
    one_error_line(code, err)
    assert "line 2: field id is 1: repeats another entry's id" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("ids, why", [([1, 2, 2], "repeats another entry's id"), ([1, -5, 3], "1 or more"),
                                      ([0, 1, 2], "1 or more")])
def test_from_columns_refuses_repeated_and_non_positive_ids(ids, why):
    with pytest.raises(starsieve.CatalogFormatError, match=why):
        starsieve.Catalog.from_columns(ra_deg=[1.0, 2.0, 3.0], dec_deg=[0.0, 0.0, 0.0], vmag=[1.0, 2.0, 3.0], id=ids,
                                       epoch_yr=2000.0)


# ---- centroids and truth in range ----

@pytest.mark.parametrize("mag", ["1e308", "-1e308", "51"])
def test_an_absurd_centroid_magnitude_is_an_error(base, tmp_path, mag):
    c = tmp_path / "c.csv"
    c.write_text(f"frame,x,y,mag\n0,1,5,3\n0,7,8,{mag}\n")
    code, _, err = cli("solve", base / "base", "--centroids", c)
    one_error_line(code, err)
    assert "line 3: field mag" in err and "magnitudes" in err


def truth_variants():
    """Changes to a truth file, each of which it must be refused for (its sha256 still matches the CSV)."""
    return {
        "RA NaN": lambda d: d["frame_truth"][0].update(ra_deg=float("nan")),
        "Dec 999": lambda d: d["frame_truth"][0].update(dec_deg=999.0),
        "RA a string": lambda d: d["frame_truth"][0].update(ra_deg="10"),
        "roll inf": lambda d: d["frame_truth"][0].update(roll_deg=float("inf")),
        "ids a string": lambda d: d["frame_truth"][0].update(ids="1,2"),
        "an id negative": lambda d: d["frame_truth"][0]["ids"].__setitem__(0, -3),
        "no frames": lambda d: d.update(frame_truth=[]),
        "frames a dict": lambda d: d.update(frame_truth={}),
        "frame numbers repeat": lambda d: d["frame_truth"][1].update(frame=d["frame_truth"][0]["frame"]),
        "camera missing": lambda d: d.pop("camera"),
        "camera width 0": lambda d: d["camera"].update(width_px=0),
        "fov a list": lambda d: d["camera"].update(fov_x_deg=[15]),
        "detection unknown key": lambda d: d["detection"].update(colour=1),
        "detection noise huge": lambda d: d["detection"].update(centroid_noise_px=1e9),
        "blend row past the frame": lambda d: d["frame_truth"][0].update(blends={"999": [1, 2]}),
        "blend members strings": lambda d: d["frame_truth"][0].update(blends={"0": ["a"]}),
        "a list": lambda d: (d.clear(), None),
        "deep": None,
        "null": None,
    }


@pytest.mark.parametrize("name", list(truth_variants()))
def test_every_broken_truth_file_is_refused(base, tmp_path, name):
    import shutil

    shutil.copy(base / "fr.csv", tmp_path / "fr.csv")
    doc = json.loads((base / "fr.truth.json").read_text())
    change = truth_variants()[name]
    if name == "deep":
        text = "[" * 50000 + "]" * 50000
    elif name == "null":
        text = "null"
    elif name == "a list":
        text = "[1, 2]"
    else:
        change(doc)
        text = json.dumps(doc)
    (tmp_path / "fr.truth.json").write_text(text)
    code, _, err = cli("solve", base / "base", "--centroids", tmp_path / "fr.csv")
    one_error_line(code, err)
    assert "fr.truth.json" in err


def test_simulates_own_output_with_empty_frames_is_solved_and_scored(base, tmp_path):
    out = tmp_path / "o.csv"
    code, _, err = cli("simulate", base / "base", "--frames", "20", "--detect-mag", "1.0", "--false-stars", "0.3",
                       "--out", out)
    assert code == 0, err
    truth = json.loads((tmp_path / "o.truth.json").read_text())
    empty = [f["frame"] for f in truth["frame_truth"] if not f["ids"]]
    assert empty, "the case needs frames without a centroid"
    code, text, err = cli("solve", base / "base", "--centroids", out, "--json", tmp_path / "s.json")
    assert code == 0, err
    doc = json.loads((tmp_path / "s.json").read_text())
    assert [f["frame"] for f in doc["frames"]] == [f["frame"] for f in truth["frame_truth"]]
    assert doc["score"]["frames"] == 20 and "of 20 frames solved" in text


# ---- a re-manifested report.json: refused by its schema, never an internal error ----

def remanifest(d):
    import hashlib

    man = json.loads((d / MANIFEST).read_text())
    data = (d / "report.json").read_bytes()
    man["files"]["report.json"] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    (d / MANIFEST).write_text(json.dumps(man))


def leaves(doc, path=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from leaves(v, path + (k,))
    elif isinstance(doc, list) and doc:
        yield from leaves(doc[0], path + (0,))
    else:
        yield path


GARBAGE = [None, "x", [], {}, -1, 1e308, True, [[[]]], {"a": {"b": None}}]


@pytest.mark.slow
def test_garbage_anywhere_in_a_remanifested_report_is_exit_2_or_harmless(built_copy, tmp_path):
    """Every leaf of report.json (the first item of each list), set to garbage of each kind in turn: every
    command that reads the build exits 0 or 2, never 70."""
    d = built_copy
    original = json.loads((d / "report.json").read_text())
    rng = random.Random(5)
    paths = rng.sample(sorted(set(leaves(original)), key=str), 30)
    whole = [("parameters",), ("input",), ("steps",), ("coverage",), ("rounds",), ("boresights",), ("sensor",),
             ("outputs",), ("parameters", "catalog")]
    cases = [(p, rng.choice(GARBAGE)) for p in whole + paths]
    commands = [["stats", d, "--stats-samples", "20"], ["export", d, "--format", "csv", "--out", tmp_path / "x.csv"],
                ["simulate", d, "--frames", "1", "--out", tmp_path / "f.csv"]]
    for path, junk in cases:
        doc = json.loads(json.dumps(original))
        node = doc
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = junk
        (d / "report.json").write_text(json.dumps(doc))
        remanifest(d)
        for args in commands:
            code, _, err = cli(*args)
            assert code in (0, 2) and "internal error" not in err, (path, junk, args, err)


@pytest.mark.parametrize("doc", [None, [], "x", [[1]], {"parameters": []}, "deep"], ids=str)
def test_a_remanifested_report_of_the_wrong_shape_is_one_line(built_copy, tmp_path, doc):
    d = built_copy
    (d / "report.json").write_text("[" * 50000 + "]" * 50000 if doc == "deep" else json.dumps(doc))
    remanifest(d)
    for args in (["stats", d], ["export", d, "--format", "csv", "--out", tmp_path / "x.csv"], ["report", d],
                 ["certify", d], ["simulate", d, "--frames", "1", "--out", tmp_path / "f.csv"]):
        code, _, err = cli(*args)
        one_error_line(code, err)
        assert "report.json" in err
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "f.csv").exists()


@pytest.mark.parametrize("solver", ["builtin", "tetra3rs"])
def test_a_catalog_too_small_to_match_is_refused_by_every_solver(solver):
    pytest.importorskip("tetra3rs") if solver == "tetra3rs" else None
    empty = starsieve.Catalog.from_columns(ra_deg=np.zeros(0), dec_deg=np.zeros(0), vmag=np.zeros(0), epoch_yr=2000.0)
    with pytest.raises(starsieve.StarsieveError, match="has 0 stars; solver .* needs at least 4"):
        starsieve.Solver(empty, starsieve.Camera(), solver)


def test_a_path_that_is_not_text_prints_escaped_and_the_run_succeeds(base, tmp_path):
    """A file name of bytes that are not UTF-8, on a terminal that only takes ASCII: exit 0, not 70 after the
    image is written."""
    import os
    import subprocess
    import sys

    name = os.fsencode(tmp_path) + b"/out\xff.img"
    env = {**os.environ, "LC_ALL": "C", "PYTHONIOENCODING": "ascii"}
    r = subprocess.run([sys.executable.encode(), b"-m", b"starsieve", b"export", os.fsencode(base / "base"),
                        b"--format", b"binary", b"--out", name], capture_output=True, env=env)
    assert r.returncode == 0 and b"out\\udcff.img" in r.stdout, r.stderr
    assert os.path.exists(name)


# ---- the exporter refuses what the C reader would refuse, and writes nothing ----

def small(n, ids=None):
    rng = np.random.default_rng(n)
    return starsieve.Catalog.from_columns(ra_deg=rng.uniform(0, 360, n), dec_deg=rng.uniform(-60, 60, n),
                                          vmag=rng.uniform(1, 5, n), id=ids, epoch_yr=2000.0, unique_ids=False)


@pytest.mark.parametrize("catalog, why", [(lambda: small(0), "needs 4 stars"), (lambda: small(1), "needs 4 stars"),
                                          (lambda: small(3), "needs 4 stars"),
                                          (lambda: small(6, [1, 2, 3, 3, 4, 5]), "id 3 is 2 entries")],
                         ids=["0 stars", "1 star", "3 stars", "a repeated id"])
def test_the_image_writer_refuses_what_the_reader_would(catalog, why):
    from starsieve.io.export.image import image_bytes

    with pytest.raises(starsieve.StarsieveError, match=why):
        image_bytes(catalog(), starsieve.Sensor(), 2)


@pytest.mark.parametrize("fmt, made", [("binary", ["prh.img"]), ("c-header", ["prh.c", "prh.h"])])
def test_a_pair_range_single_precision_cannot_hold_writes_nothing(base, tmp_path, fmt, made):
    out = tmp_path / ("prh.img" if fmt == "binary" else "prh")
    code, _, err = cli("export", base / "base", "--format", fmt, "--pair-range", "1e-300,1e-299", "--out", out)
    one_error_line(code, err)
    assert "single precision" in err and not any((tmp_path / m).exists() for m in made)


# ---- bounded work: a camera past the search's range is refused before any work ----

@pytest.mark.parametrize("engine", ["python", "c"])
def test_a_camera_past_the_search_range_is_one_line(base, engine):
    code, _, err = cli("solve", base / "base", "--centroids", base / "fr.csv", "--width", "16", "--fov", "90",
                       "--engine", engine)
    assert code == 2 and err.strip().splitlines()[-1] == ("starsieve: error: camera 90 deg across 16 x 16 px: a pixel "
                                                          "spans 7.13 deg, more than the 0.5 a search runs on")


def test_the_search_range_is_the_c_cores():
    import re
    from pathlib import Path

    from starsieve.identify import camera

    header = (Path(__file__).resolve().parents[1] / "core" / "include" / "starsieve.h").read_text()
    for name, value in (("PIXEL_DEG", camera.MAX_PIXEL_DEG), ("FIELD_DEG", camera.MAX_FIELD_DEG)):
        assert float(re.search(rf"#define SS_LIS_MAX_{name} \(([0-9.]+)\)", header).group(1)) == value


def test_identify_refuses_a_tampered_build_before_any_work(built_copy, tmp_path):
    lines = (built_copy / "catalog.csv").read_text().splitlines(keepends=True)
    (built_copy / "catalog.csv").write_text("".join(lines[:3] + lines[4:]))
    code, _, err = cli("identify", "--build", built_copy, "--frames", "5", "--methods", "mc", "--solvers", "builtin",
                       "--no-sweeps", "--samples", "1000", "--out", tmp_path / "id")
    one_error_line(code, err)
    assert "catalog.csv: sha256" in err and not (tmp_path / "id").exists()


def test_magnitudes_that_round_alike_still_make_an_image():
    """Records are ordered by the magnitude the image stores (millimagnitudes), so two stars whose V differ
    below a millimagnitude never break the reader's (magnitude, id) order."""
    from starsieve.io.export.image import check_image, image_bytes

    cat = starsieve.Catalog.from_columns(ra_deg=[10.0, 10.01, 10.02, 10.03, 200.0], dec_deg=[5.0, 5.0, 5.01, 5.02, 0.0],
                                         vmag=[3.0004, 3.0001, 3.0002, 4.0, 2.0], id=[5, 900, 7, 8, 9],
                                         epoch_yr=2000.0)
    assert check_image(image_bytes(cat, starsieve.Sensor(), 2))[0] == 0
