"""The C example programs check their input as the library does: what flight engineers copy must refuse a
directory, a FIFO, junk after a number, a line too long or too many centroids with one line and exit 2, and
read a starsieve frames file (frame,x,y,mag) by its header."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import cli

CORE = Path(__file__).resolve().parents[1] / "core"
pytestmark = [pytest.mark.skipif(shutil.which("make") is None or shutil.which("cc") is None, reason="needs make and cc"),
              pytest.mark.slow]  # each run builds the examples: python -m pytest -m slow


@pytest.fixture(scope="module")
def programs(tmp_path_factory):
    d = tmp_path_factory.mktemp("examples")
    build = d / "core-build"
    subprocess.run(["make", "-s", "-C", str(CORE), f"BUILD={build}", "examples"], check=True, capture_output=True)
    assert cli("build", "--samples", "2000", "--stats-samples", "200", "--out", d / "nav")[0] == 0
    assert cli("export", d / "nav", "--format", "binary", "--pairs", "--out", d / "nav2.img")[0] == 0
    assert cli("simulate", d / "nav", "--frames", "3", "--seed", "1", "--out", d / "fr.csv")[0] == 0
    rows = [r.split(",") for r in (d / "fr.csv").read_text().splitlines()[1:]]
    (d / "f0.csv").write_text("x,y\n" + "".join(f"{r[1]},{r[2]}\n" for r in rows if r[0] == "0"))
    return build, d


def run(build, *args):
    return subprocess.run([str(build / "identify"), *map(str, args)], capture_output=True, text=True, timeout=60)


def test_a_frames_file_is_read_by_its_header(programs):
    build, d = programs
    plain, frames = run(build, d / "nav2.img", d / "f0.csv"), run(build, d / "nav2.img", d / "fr.csv")
    assert plain.returncode == 0 and plain.stdout.startswith("solved: ")
    assert frames.stdout == plain.stdout  # its first frame, x and y by name


def test_a_bom_does_not_eat_the_first_centroid(programs, tmp_path):
    build, d = programs
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + (d / "f0.csv").read_bytes())
    assert run(build, d / "nav2.img", bom).stdout == run(build, d / "nav2.img", d / "f0.csv").stdout


def bad_inputs(d, tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    long_line = tmp_path / "long.csv"
    long_line.write_text("x,y\n1," + "1" * 600 + "\n")
    many = tmp_path / "many.csv"
    many.write_text("x,y\n" + "".join(f"{k},{k}\n" for k in range(513)))
    junk = tmp_path / "junk.csv"
    junk.write_text("x,y\n1,2junk\n")
    nan = tmp_path / "nan.csv"
    nan.write_text("x,y\n1,nan\n")
    header = tmp_path / "header.csv"
    header.write_text("a,b\n1,2\n")
    return {
        "a directory as the image": ((tmp_path, d / "f0.csv"), "is a directory"),
        "a FIFO as the image": ((fifo, d / "f0.csv"), "is not a regular file"),
        "a directory as centroids": ((d / "nav2.img", tmp_path), "is a directory"),
        "junk after a number": ((d / "nav2.img", junk), "line 2: field 2 is not a finite number: '2junk'"),
        "NaN": ((d / "nav2.img", nan), "line 2: field 2 is not a finite number"),
        "a line of 600 characters": ((d / "nav2.img", long_line), "line 2: longer than 512 characters"),
        "513 centroids": ((d / "nav2.img", many), "line 514: more than 512 centroids"),
        "an unknown header": ((d / "nav2.img", header), "line 1: the header is not x,y"),
        "a camera of 1 x 1 px": ((d / "nav2.img", d / "f0.csv", 1, 1, 15), "WIDTH and HEIGHT must be 16"),
    }


@pytest.mark.parametrize("case", ["a directory as the image", "a FIFO as the image", "a directory as centroids",
                                  "junk after a number", "NaN", "a line of 600 characters", "513 centroids",
                                  "an unknown header", "a camera of 1 x 1 px"])
def test_bad_input_to_the_example_is_one_line_and_exit_2(programs, tmp_path, case):
    build, d = programs
    args, message = bad_inputs(d, tmp_path)[case]
    r = run(build, *args)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert message in r.stderr


def test_query_image_refuses_a_directory_and_prints_no_negative_zero(programs, tmp_path):
    build, d = programs
    r = subprocess.run([str(build / "query_image"), str(tmp_path), "0", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and "is a directory" in r.stderr
    r = subprocess.run([str(build / "query_image"), str(d / "nav2.img"), "0", "-0.00001"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and "boresight (0.0000, 0.0000)" in r.stdout and " -0.0" not in r.stdout


def test_solve_pixels_solves_from_a_flight_image_and_refuses_a_searchless_focal(programs, tmp_path):
    """solve_pixels on the build's flight image with FOCAL_PX 0 searches the image's own fields (ss_flight_search)
    and gives solve's attitude; FOCAL_PX 0 on an image that records no range is one line and exit 2."""
    import json

    import numpy as np
    import tifffile

    build, d = programs
    assert cli("export", d / "nav", "--format", "flight", "--out", tmp_path / "nav.flight")[0] == 0
    assert cli("simulate", d / "nav", "--frames", "1", "--seed", "2", "--images", tmp_path / "sim")[0] == 0
    tif = tmp_path / "sim" / "frame_000000.tif"
    p = tifffile.imread(tif)
    pgm = tmp_path / "f.pgm"
    pgm.write_bytes(b"P5\n%d %d\n65535\n" % (p.shape[1], p.shape[0]) + p.astype(">u2").tobytes())
    r = subprocess.run([str(build / "solve_pixels"), str(tmp_path / "nav.flight"), str(pgm), "0"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and "no field given: searching 15.0000 to 15.0000 deg across" in r.stdout, r.stderr
    line = next(x for x in r.stdout.splitlines() if x.startswith("solved: "))
    ra, dec = float(line.split()[2]), float(line.split()[4])
    code, _, err = cli("solve", d / "nav", "--images", tif, "--fov", "15", "--json", tmp_path / "s.json")
    assert code == 0, err
    f = json.loads((tmp_path / "s.json").read_text())["frames"][0]
    assert abs(ra - f["ra_deg"]) * np.cos(np.radians(dec)) < 1e-4 and abs(dec - f["dec_deg"]) < 1e-4
    r = subprocess.run([str(build / "solve_pixels"), str(d / "nav2.img"), str(pgm), "0"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.strip().splitlines()) == 1
    assert "needs a flight image" in r.stderr
