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
    assert code == 1 and "none of the 20 frames solved: no frame holds more than" in err, err  # nothing to match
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

    from starsieve.camera import model as camera

    header = (Path(__file__).resolve().parents[1] / "core" / "include" / "starsieve.h").read_text()
    for name, value in (("PIXEL_DEG", camera.MAX_PIXEL_DEG), ("FIELD_DEG", camera.MAX_FIELD_DEG)):
        assert float(re.search(rf"#define SS_LIS_MAX_{name} \(([0-9.]+)\)", header).group(1)) == value


def test_identify_refuses_a_tampered_build_before_any_work(built_copy, tmp_path):
    lines = (built_copy / "catalog.csv").read_text().splitlines(keepends=True)
    (built_copy / "catalog.csv").write_text("".join(lines[:3] + lines[4:]))
    code, _, err = cli("identify", "--build", built_copy, "--frames", "5", "--methods", "mc", "--solvers", "builtin",
                       "--no-sweeps", "--samples", "1000", "--out", tmp_path / "id")
    one_error_line(code, err)
    assert "catalog.csv: " in err and "differs from manifest.json" in err and not (tmp_path / "id").exists()


def test_magnitudes_that_round_alike_still_make_an_image():
    """Records are ordered by the magnitude the image stores (millimagnitudes), so two stars whose V differ
    below a millimagnitude never break the reader's (magnitude, id) order."""
    from starsieve.io.export.image import check_image, image_bytes

    cat = starsieve.Catalog.from_columns(ra_deg=[10.0, 10.01, 10.02, 10.03, 200.0], dec_deg=[5.0, 5.0, 5.01, 5.02, 0.0],
                                         vmag=[3.0004, 3.0001, 3.0002, 4.0, 2.0], id=[5, 900, 7, 8, 9],
                                         epoch_yr=2000.0)
    assert check_image(image_bytes(cat, starsieve.Sensor(), 2))[0] == 0


# ---- round 3: the image and camera commands, each hole as it was found ----

def camera_doc(**changes):
    from starsieve.camera import Camera, camera_json_bytes

    doc = json.loads(camera_json_bytes(Camera(1024, 1024, 3889.0, mean_color=0.6)))
    for key, value in changes.items():
        target = doc
        *parents, last = key.split(".")
        for p in parents:
            target = target[p]
        target[last] = value
    return doc


@pytest.mark.parametrize("changes, key", [
    ({"width_px": 1024.9}, "width_px"), ({"version": True}, "version"), ({"version": 1.5}, "version"),
    ({"band.mean_bv": "x"}, "band.mean_bv"), ({"band.mean_bv": None}, "band.mean_bv"),
    ({"sigma": {"focal_px": "wide"}}, "sigma.focal_px"), ({"band.system": "Johnson"}, "band.system"),
    ({"principal_point_px": [600.0, 0.0]}, "principal_point_px"),
    ({"focal_px": 1000.0, "k1": -1.0, "k2": -10.0}, "k1 = -1"), ({"focal_px": 1000.0, "k1": 0.9, "k2": -10.0},
                                                                "folds back")])
@pytest.mark.parametrize("command", ["build", "simulate", "solve", "certify"])
def test_a_bad_camera_file_names_its_key(base, tmp_path, changes, key, command):
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(camera_doc(**changes)))
    args = {"build": ["build", *FAST, "--camera", cam, "--out", tmp_path / "o"],
            "simulate": ["simulate", base / "base", "--camera", cam, "--frames", "1", "--out", tmp_path / "o.csv"],
            "solve": ["solve", base / "base", "--centroids", base / "fr.csv", "--camera", cam],
            "certify": ["certify", base / "base", "--camera", cam]}[command]
    code, _, err = cli(*args)
    one_error_line(code, err)
    assert str(cam) in err and (key.rsplit(".", 1)[-1] in err), err
    assert not (tmp_path / "o").exists() and not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("content, says", [
    ('{"format": "starsieve camera", "x": ' + "[" * 200_000 + "]" * 200_000 + "}", "nested too deeply"),
    ('{"format": "starsieve camera", "version": 1, "width_px": ' + "9" * 5000 + "}", "not valid JSON"),
    ('{"format": "starsieve camera", "version": 1, "width_px": NaN}', "not valid JSON")])
def test_a_hostile_camera_file_is_one_line(base, tmp_path, content, says):
    cam = tmp_path / "cam.json"
    cam.write_text(content)
    for args in (["build", *FAST, "--camera", cam, "--out", tmp_path / "o"],
                 ["simulate", base / "base", "--camera", cam, "--frames", "1", "--out", tmp_path / "o.csv"]):
        code, _, err = cli(*args)
        one_error_line(code, err)
        assert says in err


def test_a_camera_file_is_measured_before_it_is_read(base, tmp_path, monkeypatch):
    """A file past the 4 MiB bound is refused from its size (a sparse 1 GiB file here), never read whole."""
    cam = tmp_path / "cam.json"
    with open(cam, "wb") as f:
        f.truncate(1 << 30)
    import pathlib

    monkeypatch.setattr(pathlib.Path, "read_bytes", lambda self: pytest.fail(f"{self} read whole"))
    code, _, err = cli("simulate", base / "base", "--camera", cam, "--frames", "1", "--out", tmp_path / "o.csv")
    one_error_line(code, err)
    assert "1073741824 bytes, more than the 4194304 a camera file may have" in err


def test_a_file_name_that_is_not_text_is_written_escaped(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    from test_images import gaussian_sky

    name = "bad\udcff.tif"  # the bytes b"bad\xff.tif": no encoding's text
    tifffile.imwrite(tmp_path / name, gaussian_sky(stars=[(80 + 30 * k, 40 + 20 * k, 2e4) for k in range(5)]))
    code, out, err = cli("centroids", tmp_path / name, "--out", tmp_path / "c.csv")
    assert code == 0, err
    rows = (tmp_path / "c.csv").read_text("utf-8").splitlines()
    assert len(rows) == 6 and all(r.endswith(",bad\\xff.tif") for r in rows[1:]), rows


@pytest.mark.parametrize("value, says", [("abc", "'abc': not an id"), (str(2 ** 63), f"'{2 ** 63}': not an id"),
                                         (str(2 ** 64), f"'{2 ** 64}': not an id"), ("12.5", "'12.5': not an id")])
def test_a_gaia_export_id_that_is_not_an_int64_is_an_error(tmp_path, value, says):
    p = tmp_path / "gaia.csv"
    p.write_text(f"source_id,ra,dec,phot_g_mean_mag,ref_epoch\n7,10,20,5,2016.0\n{value},11,21,5,2016.0\n")
    code, _, err = cli("stats", p)
    one_error_line(code, err)  # no astropy "WARNING:" line before it either
    assert "row 2: field source_id is " + says in err


@pytest.mark.parametrize("ra", ["1e300", "-1e10", "inf"])
def test_an_ra_past_all_precision_is_refused_as_nan_is(tmp_path, ra):
    p = tmp_path / "gaia.csv"
    p.write_text(f"source_id,ra,dec,phot_g_mean_mag,ref_epoch\n7,10,20,5,2016.0\n8,{ra},21,5,2016.0\n")
    code, _, err = cli("stats", p)
    one_error_line(code, err)
    assert "row 2: field ra is" in err and "not a Gaia RA" in err


def test_the_mesh_refuses_an_ra_past_all_precision():
    from starsieve import Mesh, MeshIndex
    from starsieve.errors import ParameterError

    cat = starsieve.read_embedded()
    idx = MeshIndex(cat.ra_deg, cat.dec_deg, level=4)
    assert len(idx.cone(0.0, 0.0, 5.0)) > 0 and len(idx.cone(360.0 * 2 ** 20, 0.0, 5.0)) == len(idx.cone(0.0, 0.0, 5.0))
    for call in (lambda: idx.cone(1e300, 0.0, 5.0), lambda: idx.count_batch([1e10], [0.0], 5.0),
                 lambda: Mesh(4).locate(-1e300, 0.0), lambda: idx.cone(float("nan"), 0.0, 5.0)):
        with pytest.raises(ParameterError, match="is not an RA within"):
            call()


def test_parquet_ids_stay_int64_end_to_end(tmp_path):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    ids = [2 ** 53, 2 ** 53 + 1, 2 ** 62 - 1, 2 ** 63 - 1]
    t = pa.table({"ra_degrees": [1.0, 2.0, 3.0, 4.0], "dec_degrees": [0.0, 1.0, 2.0, 3.0],
                  "magnitude": [5.0] * 4, "epoch_year": [2000.0] * 4, "X": pa.array(ids, pa.int64())})
    pq.write_table(t, tmp_path / "c.parquet")
    cat = starsieve.load_catalog(str(tmp_path / "c.parquet"), columns={"id": "X"})
    assert cat.id.tolist() == ids  # neighbours, never duplicates
    pq.write_table(t.set_column(4, "X", pa.array([1.0, 2.0, 2.0 ** 60, 4.0])), tmp_path / "f.parquet")
    code, _, err = cli("stats", tmp_path / "f.parquet", "--columns", "id=X")
    one_error_line(code, err)
    assert "row 3: field X is" in err and "exactly only to 2^53" in err


def test_images_that_are_not_one_exposure_are_refused(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    sky = np.random.default_rng(0).normal(100, 5, (64, 64))
    tifffile.imwrite(tmp_path / "complex.tif", (np.stack([sky] * 3, -1) + 1j).astype(np.complex64), photometric="rgb")
    with tifffile.TiffWriter(tmp_path / "pages.tif") as w:
        w.write(sky.astype(np.uint16))
        w.write(sky[:32, :32].astype(np.uint16))
    for name, says in (("complex.tif", "complex64 are not intensities"), ("pages.tif", "holds 2 images (32x32, 64x64)")):
        code, _, err = cli("centroids", tmp_path / name, "--out", tmp_path / "c.csv")
        one_error_line(code, err)
        assert says in err
    with tifffile.TiffWriter(tmp_path / "thumb.tif") as w:  # a reduced-resolution copy is no second image
        w.write(sky.astype(np.uint16))
        w.write(sky[::2, ::2].astype(np.uint16), subfiletype=1)
    from starsieve.images.read import read_image

    assert read_image(tmp_path / "thumb.tif").pixels.shape == (64, 64)


@pytest.mark.parametrize("value", ["5e-324", "0.0009", "0.05%"])
def test_a_field_error_too_small_to_mean_anything_is_refused_as_zero_is(base, tmp_path, value):
    tifffile = pytest.importorskip("tifffile")
    tifffile.imwrite(tmp_path / "i.tif", np.random.default_rng(0).normal(100, 5, (64, 64)).astype(np.uint16))
    for args in (["solve", base / "base", "--images", tmp_path / "i.tif", "--fov", "15"],
                 ["calibrate", tmp_path / "i.tif", "--fov", "15", "--out", tmp_path / "c.json"]):
        code, _, err = cli(*args, "--fov-error", value)
        one_error_line(code, err)
        assert "out of range [0.1%, 50%]" in err


def test_solve_checks_every_argument_before_the_first_image(base, tmp_path, monkeypatch):
    """Bad --fov values and a camera of another size are refused before any image is read whole (5,000 images
    once took 55 s to the refusal)."""
    tifffile = pytest.importorskip("tifffile")
    d = tmp_path / "d"
    d.mkdir()
    for k in range(3):
        tifffile.imwrite(d / f"{k}.tif", np.random.default_rng(k).normal(100, 5, (64, 80)).astype(np.uint16))
    import starsieve.images.stars as stars_module

    monkeypatch.setattr(stars_module, "read_image", lambda p: pytest.fail(f"{p} read before the arguments were checked"))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(camera_doc()))
    for args, says in ((["--fov", "abc"], "fov = 'abc'"), (["--fov", "100"], "out of range (0, 90]"),
                       (["--fov", "circle:10"], "a camera's field is a rectangle"), ([], "needs --fov"),
                       (["--fov", "15", "--width", "512"], "do not apply to --images"),
                       (["--camera", cam], "64 pixels, but the camera"),
                       (["--fov", "15", "--solver", "tetra3rs", "--fov-error", "5%"], "built-in matcher's")):
        code, _, err = cli("solve", base / "base", "--images", d, *args)
        one_error_line(code, err)
        assert says in err, (args, err)


def test_a_library_warning_is_one_note_on_a_good_run(tmp_path):
    """A TIFF tag whose value lies past the file's end: tifffile logs it, the run goes on and says so once,
    in one line (tifffile's own lines, up to thousands on a folder, used to print)."""
    import struct

    tifffile = pytest.importorskip("tifffile")
    from test_images import gaussian_sky

    path = tmp_path / "w.tif"
    tifffile.imwrite(path, gaussian_sky(stars=[(80 + 30 * k, 40 + 20 * k, 2e4) for k in range(5)]).astype(np.uint16),
                     software="x" * 100)
    with tifffile.TiffFile(path) as t:
        entry = t.pages[0].tags["Software"].offset
    raw = bytearray(path.read_bytes())
    raw[entry + 8:entry + 12] = struct.pack("<I", 10 ** 8)
    for k in range(3):
        (tmp_path / f"w{k}.tif").write_bytes(bytes(raw))
    path.unlink()
    code, out, err = cli("centroids", tmp_path, "--out", tmp_path / "c.csv")
    assert code == 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("starsieve: note: a library warned: tifffile") and \
        "(2 more)" in lines[0], err
