"""No input ends in a traceback: random bytes, random CSV rows and random flag values fed to the CLI.

Every run must exit 0 (it worked), 1 (check-image: a bad image) or 2 (one
line naming what is wrong); an exception escaping ``main`` fails the test, and
so does the internal-error exit (70).
"""

import os
import string

from hypothesis import HealthCheck, example, given, settings, strategies as st

from conftest import cli

FAST = ("--samples", "50", "--stats-samples", "20")
EXAMPLES = int(os.environ.get("STARSIEVE_FUZZ_EXAMPLES", 100))  # more for a longer hunt
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def check(code, stderr):
    tally = os.environ.get("STARSIEVE_FUZZ_TALLY")  # a file that counts the exit codes of a long hunt
    if tally:
        with open(tally, "a") as f:
            f.write(f"{code}\n")
    assert code in (0, 1, 2), (code, stderr)
    assert "Traceback" not in stderr
    if code == 2:
        errors = [line for line in stderr.splitlines() if not line.startswith("starsieve: note: ")]
        assert len(errors) == 1 and errors[0].startswith("starsieve"), stderr


@SETTINGS
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".csv", ".dat", ".dat.gz", ".parquet", ".txt"]))
@example(data=b"\x1f\x8b\x08\x00garbage", suffix=".dat.gz")
@example(data=b"PAR1\x00\x00PAR1", suffix=".parquet")
@example(data=b"ra_deg,dec_deg,vmag\n1,2,3", suffix=".csv")
def test_random_bytes_as_a_catalog(tmp_path, data, suffix):
    p = tmp_path / f"cat{suffix}"
    p.write_bytes(data)
    code, _, err = cli("build", "--catalog", p, "--source-epoch", "2000", *FAST, "--out", tmp_path / "o")
    if suffix in (".dat", ".dat.gz", ".txt"):  # these readers take no epoch: refused in one line
        code, _, err = cli("build", "--catalog", p, *FAST, "--out", tmp_path / "o")
    check(code, err)


_cell = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                  st.text(string.printable, max_size=8), st.just(""))


@SETTINGS
@given(rows=st.lists(st.lists(_cell, min_size=2, max_size=5), max_size=6),
       header=st.sampled_from(["ra_deg,dec_deg,vmag", "id,ra_deg,dec_deg,vmag,pm_ra_mas_per_yr", "RA,DE,V", ""]))
@example(rows=[["1e30", "0", "3"]], header="ra_deg,dec_deg,vmag")
@example(rows=[["10", "95", "3"]], header="ra_deg,dec_deg,vmag")
def test_random_csv_rows(tmp_path, rows, header):
    p = tmp_path / "c.csv"
    p.write_text(header + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    code, _, err = cli("stats", p, "--source-epoch", "2000", "--stats-samples", "20")
    check(code, err)


_value = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers(-10**30, 10**30).map(str),
                   st.text(string.printable, max_size=10), st.sampled_from(["", "15x15", "20", "1,2", "nan,0",
                                                                           "0x0", "1e400", "-0", "min_stars=5"]))
_flags = ["--seed", "--epoch", "--fov", "--mag-limit", "--min-sep", "--stars-per-fov", "--min-stars", "--boresight",
          "--mag-step", "--source-epoch", "--columns", "--ra-unit", "--method-option", "--pair-policy", "--method",
          "--pool-mag"]


@SETTINGS
@given(flags=st.lists(st.tuples(st.sampled_from(_flags), _value), min_size=1, max_size=3))
@example(flags=[("--fov", "1e-300")])
@example(flags=[("--boresight", "inf,0")])
@example(flags=[("--method-option", "=")])
def test_random_flag_values(tmp_path, flags):
    args = [x for f, v in flags for x in (f, v)]
    code, _, err = cli("build", *args, "--catalog", "embedded", "--mag-limit", "3", *FAST, "--out", tmp_path / "o") \
        if "--mag-limit" not in args else cli("build", *args, *FAST, "--out", tmp_path / "o")
    check(code, err)


@SETTINGS
@given(data=st.binary(min_size=0, max_size=300))
def test_random_bytes_as_an_image(tmp_path, data):
    p = tmp_path / "x.img"
    p.write_bytes(b"SSNAVIMG" + data if data[:1] == b"\0" else data)
    code, out, err = cli("check-image", p)
    assert code == 1 and "bad image" in out and not err


@SETTINGS
@given(data=st.binary(max_size=300))
@example(data=b"frame,x,y,mag\n0,1,2,3\n0,1,2,3\n0,1,2,3\n")
@example(data=b"x,y\n1e308,1e308\n")
def test_random_bytes_as_centroids(built, tmp_path, data):
    p = tmp_path / "c.csv"
    p.write_bytes(data)
    code, _, err = cli("solve", built[0], "--centroids", p, "--show", "0")
    check(code, err)


_json_leaf = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=False),
                       st.text(max_size=8), st.just([]), st.just({}), st.just([[[]]]))


def _mutate(doc, choices):
    """``doc`` with one place changed: a value replaced, a key deleted, or a list emptied, chosen by ``choices``."""
    import json

    doc = json.loads(json.dumps(doc))
    node, parent, key = doc, None, None
    for c in choices["path"]:
        items = list(node.items()) if isinstance(node, dict) else list(enumerate(node)) if isinstance(node, list) \
            else []
        if not items:
            break
        parent, (key, node) = node, items[c % len(items)]
    if parent is None:
        return choices["value"]
    if choices["delete"] and isinstance(parent, dict):
        del parent[key]
    else:
        parent[key] = choices["value"]
    return doc


_mutation = st.fixed_dictionaries({"path": st.lists(st.integers(0, 1000), max_size=5), "value": _json_leaf,
                                   "delete": st.booleans()})
FEWER = settings(SETTINGS, max_examples=max(10, EXAMPLES // 4))  # each example runs a reader of a whole build


@FEWER
@given(choices=_mutation)
def test_mutated_manifests_are_refused_in_one_line(built_copy, choices):
    """A manifest with one place changed (any depth, any value): every reader exits 0 or 2, one line."""
    import json

    path = built_copy / "manifest.json"
    original = json.loads(path.read_text())
    path.write_text(json.dumps(_mutate(original, choices)))
    code, _, err = cli("export", built_copy, "--format", "csv", "--out", built_copy.parent / "x.csv")
    check(code, err)
    path.write_text(json.dumps(original))


@FEWER
@given(choices=_mutation)
def test_mutated_truth_files_are_refused_in_one_line(built, tmp_path, choices):
    """A truth file with one place changed, its CSV's sha256 still matching: solve exits 0 or 2, one line."""
    import json
    import shutil

    out, _ = built
    frames = tmp_path / "fr.csv"
    if not frames.exists():
        assert cli("simulate", out, "--frames", "3", "--out", frames)[0] == 0
        shutil.copy(tmp_path / "fr.truth.json", tmp_path / "orig.truth.json")
    original = json.loads((tmp_path / "orig.truth.json").read_text())
    doc = _mutate(original, choices)
    if isinstance(doc, dict) and isinstance(original.get("centroids_sha256"), str):
        doc.setdefault("centroids_sha256", original["centroids_sha256"])
    (tmp_path / "fr.truth.json").write_text(json.dumps(doc))
    code, _, err = cli("solve", out, "--centroids", frames, "--show", "0")
    check(code, err)


def _image_seeds():
    """A small valid image of each format, for the mutator below."""
    import io

    import numpy as np

    out = {}
    rng = np.random.default_rng(0)
    pix = rng.poisson(100.0, (24, 32)).astype(np.uint16)
    pix[10:13, 10:13] += 3000
    try:
        import tifffile

        b = io.BytesIO()
        tifffile.imwrite(b, pix)
        out[".tif"] = b.getvalue()
    except ImportError:
        pass
    from PIL import Image as PILImage

    for suffix, fmt in ((".png", "PNG"), (".jpg", "JPEG")):
        b = io.BytesIO()
        PILImage.fromarray((pix // 16).astype(np.uint8)).save(b, fmt)
        out[suffix] = b.getvalue()
    from astropy.io import fits

    b = io.BytesIO()
    fits.PrimaryHDU(pix.astype(np.int16)).writeto(b)
    out[".fits"] = b.getvalue()
    return out


IMAGE_SEEDS = _image_seeds()


@SETTINGS
@given(suffix=st.sampled_from(sorted(IMAGE_SEEDS)), cuts=st.lists(st.tuples(st.integers(0, 4000), st.binary(max_size=8)),
                                                                 max_size=4), keep=st.integers(0, 5000))
def test_mutated_images_to_centroids(tmp_path, suffix, cuts, keep):
    """A valid image of each format, bytes overwritten and the file cut short: centroids exits 0 or 2, in one
    line, and writes nothing when it fails."""
    import pytest

    pytest.importorskip("sep")
    data = bytearray(IMAGE_SEEDS[suffix])
    for at, chunk in cuts:
        at %= max(len(data), 1)
        data[at:at + len(chunk)] = chunk
    p = tmp_path / f"x{suffix}"
    p.write_bytes(bytes(data[:keep] if keep < len(data) else data))
    out = tmp_path / "c.csv"
    if out.exists():
        out.unlink()
    code, _, err = cli("centroids", p, "--out", out)
    check(code, err)
    assert (code == 0) == out.exists()


@settings(SETTINGS, max_examples=max(8, EXAMPLES // 8))  # each example runs a whole command
@given(choices=_mutation, command=st.sampled_from(["build", "simulate", "solve", "certify"]))
@example(choices={"path": [2], "value": [[[]]], "delete": False}, command="build")
@example(choices={"path": [7, 1], "value": None, "delete": False}, command="simulate")
def test_mutated_camera_files_are_refused_in_one_line(built, tmp_path, choices, command):
    """A calibrated camera's file with one place changed (any depth, any value): every command that takes
    --camera exits 0, 1 or 2, in one line when it is 2."""
    import json

    from starsieve.camera import Camera, camera_json_bytes

    doc = json.loads(camera_json_bytes(Camera(1024, 768, 5000.0, k1=0.1, mean_color=0.6, system="V, B-V")))
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps(_mutate(doc, choices)))
    out, _ = built
    fast = ("--samples", "200", "--stats-samples", "20")
    args = {"build": ["build", *fast, "--camera", cam, "--out", tmp_path / "o"],
            "simulate": ["simulate", out, "--camera", cam, "--frames", "2", "--out", tmp_path / "f.csv"],
            "solve": ["solve", out, "--centroids", tmp_path / "f0.csv", "--camera", cam, "--any-field"],
            "certify": ["certify", out, "--camera", cam, "--cell", "5", "--finest", "5"]}[command]
    if command == "solve":
        (tmp_path / "f0.csv").write_text("frame,x,y,mag\n0,1,2,3\n0,100,2,4\n0,1,200,5\n0,-50,-60,6\n")
    code, _, err = cli(*args)
    check(code, err)
