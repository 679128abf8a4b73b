"""An output never destroys an input: a path that is an input of the same command, or a file inside a build
directory, is refused with exit 2 and one line, before any work, and nothing is written or changed."""

import hashlib

import pytest

from conftest import cli

FAST = ("--samples", "2000", "--stats-samples", "200")


@pytest.fixture(scope="module")
def place(tmp_path_factory):
    """A scratch place: a build B, a catalog x.csv, and frames fr.csv of B with their truth file."""
    d = tmp_path_factory.mktemp("inout")
    assert cli("build", *FAST, "--out", d / "B")[0] == 0
    (d / "x.csv").write_bytes((d / "B" / "catalog.csv").read_bytes())
    assert cli("simulate", d / "B", "--frames", "3", "--out", d / "fr.csv")[0] == 0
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
}


@pytest.mark.parametrize("args", CASES.values(), ids=CASES.keys())
def test_an_output_over_an_input_is_refused_before_any_work(place, monkeypatch, args):
    monkeypatch.chdir(place)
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
