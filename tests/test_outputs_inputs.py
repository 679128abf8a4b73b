"""An output never destroys an input: a path that is an input of the same command, or a file inside a build
directory, is refused with exit 2 and one line, before any work, and nothing is written or changed."""

import gzip
import hashlib
import os

import numpy as np
import pytest

from conftest import cli
from test_readers import hip_line

FAST = ("--samples", "2000", "--stats-samples", "200")


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A scratch place: a build B, a catalog x.csv and a build S of it, frames fr.csv of B with their truth
    file, a folder d of images (and e, a symlink to it; hard.tif, a hard link to one), a camera cam.json (and
    camdir/cam.json), and data/hip_main.dat.gz, the catalog 'hipparcos' names when STARSIEVE_DATA is data."""
    tifffile = pytest.importorskip("tifffile")
    d = tmp_path_factory.mktemp("inout")
    assert cli("build", *FAST, "--out", d / "B")[0] == 0
    (d / "x.csv").write_bytes((d / "B" / "catalog.csv").read_bytes())
    assert cli("build", *FAST, "--catalog", d / "x.csv", "--source-epoch", "2000", "--out", d / "S")[0] == 0
    assert cli("simulate", d / "B", "--frames", "3", "--out", d / "fr.csv")[0] == 0
    (d / "d").mkdir()
    rng = np.random.default_rng(0)
    for name in ("a.tif", "b.tif"):
        tifffile.imwrite(d / "d" / name, rng.normal(100, 5, (64, 96)).astype(np.uint16))
    (d / "e").symlink_to(d / "d")
    os.link(d / "d" / "a.tif", d / "hard.tif")
    from starsieve.camera import Camera, camera_json_bytes

    (d / "cam.json").write_bytes(camera_json_bytes(Camera(1024, 1024, 3889.0)))
    (d / "camdir").mkdir()
    (d / "camdir" / "cam.json").write_bytes((d / "cam.json").read_bytes())
    (d / "data").mkdir()
    lines = [hip_line(H1=f"{k:12d}", H8=f"{k * 7.0:012.8f}", H9=f"{k - 40.0:+012.8f}", H5=" 4.00")
             for k in range(1, 60)]
    (d / "data" / "hip_main.dat.gz").write_bytes(gzip.compress(("\n".join(lines) + "\n").encode("latin-1")))
    return d


def snapshot(d):
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.rglob("*"))
            if p.is_file()}


CASES = {
    "solve json over its centroids": ["solve", "B", "--centroids", "fr.csv", "--json", "fr.csv"],
    "solve json over the truth file": ["solve", "B", "--centroids", "fr.csv", "--json", "fr.truth.json"],
    "stats json over its catalog": ["stats", "x.csv", "--source-epoch", "2000", "--json", "x.csv"],
    "simulate over its catalog": ["simulate", "x.csv", "--source-epoch", "2000", "--frames", "2", "--out", "x.csv"],
    "export into the build": ["export", "B", "--format", "binary", "--out", "B/report.json"],
    "export c-header into the build": ["export", "B", "--format", "c-header", "--out", "B/nav"],
    "simulate into the build": ["simulate", "B", "--frames", "2", "--out", "B/manifest.json"],
    "certify json into the build": ["certify", "B", "--json", "B/catalog.csv"],
    "stats json into the build": ["stats", "B", "--json", "B/stats.json"],
    "build over its own catalog's directory": ["build", *FAST, "--catalog", "B/catalog.csv", "--source-epoch",
                                               "2000", "--out", "B"],
    # every file a command reads is an input: each image a folder holds, by any name of it
    "centroids over an image found in its folder": ["centroids", "d", "--out", "d/a.tif"],
    "centroids through a symlinked folder": ["centroids", "e", "--out", "d/b.tif"],
    "centroids over an image through a symlinked folder": ["centroids", "d", "--out", "e/a.tif"],
    "centroids over a hard link of an image": ["centroids", "d", "--out", "hard.tif"],
    "calibrate over an image in its folder": ["calibrate", "d", "--fov", "11.4", "--out", "d/a.tif"],
    "calibrate over its catalog": ["calibrate", "d", "--catalog", "x.csv", "--source-epoch", "2000", "--fov", "11.4",
                                   "--out", "x.csv"],
    "calibrate over its catalog by name": ["calibrate", "d", "--catalog", "hipparcos", "--fov", "11.4", "--out",
                                           "data/hip_main.dat.gz"],
    "solve json over an image in its folder": ["solve", "B", "--images", "d", "--fov", "15", "--json", "d/a.tif"],
    "solve json over an image through a symlink": ["solve", "B", "--images", "e", "--fov", "15", "--json", "hard.tif"],
    "solve wcs into its images' folder": ["solve", "B", "--images", "d", "--fov", "15", "--wcs", "d"],
    "solve wcs into its images' folder by a symlink": ["solve", "B", "--images", "e", "--fov", "15", "--wcs", "d"],
    "solve wcs into the build": ["solve", "B", "--images", "d", "--fov", "15", "--wcs", "B"],
    "solve wcs into its camera's folder": ["solve", "B", "--images", "d", "--camera", "camdir/cam.json", "--wcs",
                                           "camdir"],
    "solve json over its camera": ["solve", "B", "--centroids", "fr.csv", "--camera", "cam.json", "--json", "cam.json"],
    "simulate over its camera": ["simulate", "B", "--camera", "cam.json", "--frames", "2", "--out", "cam.json"],
    "simulate over the build's source catalog": ["simulate", "S", "--frames", "2", "--out", "x.csv"],
    "simulate images into its camera's folder": ["simulate", "B", "--camera", "camdir/cam.json", "--frames", "1",
                                                 "--images", "camdir"],
    "certify json over its camera": ["certify", "B", "--camera", "cam.json", "--json", "cam.json"],
    "stats json over its catalog by name": ["stats", "hipparcos", "--json", "data/hip_main.dat.gz"],
    "build into the folder of its catalog by name": ["build", *FAST, "--catalog", "hipparcos", "--out", "data"],
    "build into its camera's folder": ["build", *FAST, "--camera", "camdir/cam.json", "--out", "camdir"],
    "identify into its camera's folder": ["identify", "--camera", "camdir/cam.json", "--frames", "2", "--out",
                                          "camdir"],
    "compare into the folder of its catalog by name": ["compare", "--catalog", "hipparcos", "--out", "data"],
}


@pytest.mark.parametrize("args", CASES.values(), ids=CASES.keys())
def test_an_output_over_an_input_is_refused_before_any_work(place, monkeypatch, args):
    monkeypatch.chdir(place)
    monkeypatch.setenv("STARSIEVE_DATA", str(place / "data"))
    before = snapshot(place)
    code, out, err = cli(*args)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
    assert "is an input of this command" in err or "lies inside the starsieve run" in err or \
        "an input of this command" in err, err
    assert snapshot(place) == before


def test_the_same_file_by_another_name_is_refused(place, monkeypatch, tmp_path):
    """Compared by inode too: a hard link or a symlink to the input is the input."""
    monkeypatch.chdir(place)
    (tmp_path / "hard.csv").unlink(missing_ok=True)
    (tmp_path / "hard.csv").hardlink_to(place / "x.csv")
    (tmp_path / "soft.csv").symlink_to(place / "x.csv")
    before = (place / "x.csv").read_bytes()
    for name in ("hard.csv", "soft.csv"):
        code, _, err = cli("stats", "x.csv", "--source-epoch", "2000", "--json", tmp_path / name)
        assert code == 2 and "is an input of this command" in err
    assert (place / "x.csv").read_bytes() == before


@pytest.mark.parametrize("flags", [["--methods", ""], ["--solvers", ""], ["--methods", " , "]])
def test_identify_refuses_an_empty_list(tmp_path, flags):
    code, _, err = cli("identify", "--out", tmp_path / "i", "--frames", "10", *flags)
    assert code == 2 and "names none of" in err
    assert not (tmp_path / "i").exists()
