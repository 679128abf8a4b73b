import json
import subprocess
import sys

import pytest

from starsieve.cli import main

from conftest import BSC5, need


def run(*args):
    p = subprocess.run([sys.executable, "-m", "starsieve", *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("build") / "out"
    code, stdout, stderr = run("build", "--samples", "20000", "--stats-samples", "5000", "--out", str(out))
    assert code == 0, stderr
    return out, stdout


def test_build_on_embedded_catalog_writes_catalog_and_report(built):
    out, stdout = built
    lines = (out / "catalog.csv").read_text().splitlines()
    assert lines[0].split(",")[:4] == ["id", "ra_deg", "dec_deg", "vmag"]
    rep = json.loads((out / "report.json").read_text())
    assert [s["name"] for s in rep["steps"]] == ["magnitude_limit", "close_pairs", "brightest_per_fov"]
    assert rep["steps"][-1]["stars"] == len(lines) - 1
    assert rep["steps"][0]["stars"] == 3229  # Hipparcos V <= 5.6 with astrometry
    for st in rep["steps"]:
        for shape in ("circumscribed", "inscribed", "rectangle"):
            f = st["fov"][shape]
            assert {"min", "max", "mode", "mean", "sd", "share_below_31", "p_at_least"} <= set(f)
            assert f["min"] <= f["mode"] <= f["max"]
        assert st["fov"]["inscribed"]["mean"] < st["fov"]["rectangle"]["mean"] < st["fov"]["circumscribed"]["mean"]
    assert rep["parameters"]["seed"] == 0 and rep["versions"]["starsieve"]
    assert rep["input"]["sha256"] and rep["input"]["notes"][0]["count"] == 263
    assert rep["outputs"]["catalog.csv"]["stars"] == len(lines) - 1
    assert "Table 1" in stdout and "Table 2" in stdout and "[3209]" in stdout


def test_build_is_byte_reproducible(built, tmp_path):
    out, _ = built
    code, _, err = run("build", "--samples", "20000", "--stats-samples", "5000", "--out", str(tmp_path))
    assert code == 0, err
    assert (tmp_path / "catalog.csv").read_bytes() == (out / "catalog.csv").read_bytes()
    assert (tmp_path / "report.json").read_bytes() == (out / "report.json").read_bytes()


def test_output_reads_back_as_a_catalog(built):
    import starsieve
    out, _ = built
    cat = starsieve.load_catalog(str(out / "catalog.csv"))
    rep = json.loads((out / "report.json").read_text())
    assert len(cat) == rep["steps"][-1]["stars"] and cat.vmag.max() <= 5.6


def test_stats_command_on_build_output(built, tmp_path):
    out, _ = built
    js = tmp_path / "s.json"
    code, stdout, err = run("stats", str(out / "catalog.csv"), "--stats-samples", "5000", "--json", str(js))
    assert code == 0, err
    rep = json.loads((out / "report.json").read_text())
    got = json.loads(js.read_text())
    # the same catalog, seed and boresights give the build's last-step figures
    assert got["fov"] == rep["steps"][-1]["fov"]
    assert "pair database" in stdout


def test_info_prints_versions_and_provenance():
    code, stdout, _ = run("info")
    assert code == 0
    assert "numpy" in stdout and "pyerfa" in stdout and "41394" in stdout and "f83f152c" in stdout


@pytest.mark.parametrize("args, message", [
    (["build", "--fov", "95x15"], "fov_x_deg = 95.0 is out of range"),
    (["build", "--min-stars", "0"], "min_stars = 0 is out of range"),
    (["build", "--catalog", "/nonexistent/cat.csv"], "no such file"),
    (["build", "--pair-policy", "fainter-of-pair", "--boresight", "400,0"], "boresight = '400,0'"),
])
def test_bad_arguments_exit_2_without_traceback_or_output(tmp_path, args, message):
    out = tmp_path / "out"
    code, stdout, stderr = run(*args, "--out", str(out))
    assert code == 2
    assert message in stderr and "Traceback" not in stderr
    assert not out.exists()


def test_bad_catalog_line_exit_2_names_file_line_field(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("ra_deg,dec_deg,vmag\n10,20,3\n10,95,3\n")
    out = tmp_path / "out"
    code, _, stderr = run("build", "--catalog", str(bad), "--out", str(out))
    assert code == 2 and "Traceback" not in stderr
    assert f"{bad}, line 3: field dec_deg is 95.0" in stderr
    assert not out.exists()


def test_failed_run_leaves_previous_outputs_intact(built, tmp_path):
    out, _ = built
    before = (out / "catalog.csv").read_bytes()
    assert main(["build", "--catalog", str(tmp_path / "missing.dat"), "--out", str(out)]) == 2
    assert (out / "catalog.csv").read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


@need(BSC5)
def test_build_on_bsc5_greedy(tmp_path):
    code, stdout, err = run("build", "--catalog", str(BSC5), "--pair-policy", "greedy", "--samples", "20000",
                            "--stats-samples", "2000", "--out", str(tmp_path))
    assert code == 0, err
    rep = json.loads((tmp_path / "report.json").read_text())
    # greedy on BSC5 reproduces the paper's Table 2 at the first two steps exactly
    assert [s["around"]["circumscribed"] for s in rep["steps"]][:2] == [74, 54]
    assert rep["steps"][1]["stars"] == 2758


def test_mesh_compare_writes_json_and_verdicts(tmp_path, capsys):
    out = tmp_path / "cmp.json"
    assert main(["mesh", "compare", "--levels", "3-4", "--boresights", "300", "--no-healpix", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| seed L4 | 512 |" in text and "does not hold: an 8x8 field touches at most 6 cells" in text
    rep = json.loads(out.read_text())
    assert rep["parameters"]["levels"] == [3, 4] and rep["parameters"]["boresights"] == 300
    assert {r["partition"] for r in rep["rows"]} >= {"grid 40x20", "seed L3", "HTM d2", "cube 6x5x5"}


@pytest.mark.parametrize("levels", ["0-3", "a-b", "11"])
def test_mesh_compare_bad_levels(levels, capsys):
    assert main(["mesh", "compare", "--levels", levels]) == 2
    assert "levels" in capsys.readouterr().err
