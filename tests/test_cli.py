import json
import os
import subprocess
import sys

import pytest

import starsieve
import starsieve.report.tables

from conftest import BSC5, BUILD_ARGS, cli, need
from test_readers import HIP1, hip_line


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
            assert {"min", "max", "mode", "mean", "sd", "share_below_31", "p_at_least", "histogram"} <= set(f)
            assert f["min"] <= f["mode"] <= f["max"] and sum(f["histogram"]) == f["fields"] == 5000
        assert st["fov"]["inscribed"]["mean"] < st["fov"]["rectangle"]["mean"] < st["fov"]["circumscribed"]["mean"]
    assert rep["parameters"]["seed"] == 0 and rep["versions"]["starsieve"]
    assert rep["input"]["sha256"] and rep["input"]["notes"] == [] and "astrometry" in rep["input"]["source"]
    assert rep["outputs"]["catalog.csv"]["stars"] == len(lines) - 1
    cov = rep["coverage"]
    assert len(cov["fewest_grid"]) == len(cov["dec_deg"]) == 90 and len(cov["fewest_grid"][0]) == 180
    assert cov["fewest"] == min(map(min, cov["fewest_grid"])) == cov["worst"][0][2]
    assert cov["holes"] == sum(v < 4 for row in cov["fewest_grid"] for v in row)
    assert "Table 1" in stdout and "Table 2" in stdout and "[3209]" in stdout


def test_build_is_byte_reproducible(built, tmp_path):
    out, _ = built
    code, _, err = cli("build", *BUILD_ARGS, "--out", tmp_path / "again", "--report")
    assert code == 0, err
    for name in ("catalog.csv", "report.json", "report.html", "manifest.json", "figures/coverage.png"):
        assert (tmp_path / "again" / name).read_bytes() == (out / name).read_bytes(), name


def test_output_reads_back_as_a_catalog(built):
    import starsieve
    out, _ = built
    run = starsieve.open_run(out)
    assert len(run.catalog) == run.report["steps"][-1]["stars"] and run.catalog.vmag.max() <= 5.6
    assert run.catalog.epoch_yr == 2000.0 and run.sensor.stars_per_fov == 15


def test_stats_of_a_build_directory_gives_its_last_step(built, tmp_path):
    out, _ = built
    js = tmp_path / "s.json"
    code, stdout, err = cli("stats", out, "--stats-samples", "5000", "--json", js)
    assert code == 0, err
    rep = json.loads((out / "report.json").read_text())
    got = json.loads(js.read_text())
    # the same catalog, sensor, seed and boresights give the build's last-step figures
    assert got["fov"] == rep["steps"][-1]["fov"]
    assert "pair database" in stdout


def test_stats_flags_all_act(built):
    out, _ = built
    _, all_stars, _ = cli("stats", out, "--stats-samples", "2000")
    _, bright, _ = cli("stats", out, "--stats-samples", "2000", "--mag-limit", "4")
    _, wide, _ = cli("stats", out, "--stats-samples", "2000", "--fov", "20x20")
    _, k6, _ = cli("stats", out, "--stats-samples", "2000", "--min-stars", "6")
    assert len({all_stars, bright, wide}) == 3
    assert "P(>= 6)" in k6 and "P(>= 4)" in all_stars


def test_info_prints_versions_and_provenance():
    code, stdout, _ = cli("info")
    assert code == 0
    assert "numpy" in stdout and "pyerfa" in stdout and "41394" in stdout and "f83f152c" in stdout
    readers = stdout.split("catalog readers")[1].splitlines()[1:]
    assert [line.split()[0] for line in readers] == list(starsieve.READERS)


def test_the_module_runs_as_a_program():
    p = subprocess.run([sys.executable, "-m", "starsieve", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.startswith("starsieve ")


def test_every_option_has_help_and_no_internal_labels():
    from starsieve.cli import parser

    def walk(p):
        yield p
        for a in p._actions:
            if a.__class__.__name__ == "_SubParsersAction":
                for sub in a.choices.values():
                    yield from walk(sub)

    for p in walk(parser()):
        text = p.format_help()
        assert "seed-00" not in text and "seed 000" not in text and "seed 001" not in text, p.prog
        for a in p._actions:
            if a.option_strings and a.dest != "help":
                assert a.help, f"{p.prog} {a.option_strings} has no help"


HIP_OK = HIP1 + "\n"


def _files(tmp):
    """Bad inputs of every kind, written once."""
    f = {}
    f["hip_var_nan"] = tmp / "var.dat"
    f["hip_var_nan"].write_text(HIP_OK + hip_line(H1="      2", H6="nan") + "\n")
    f["hip_v_inf"] = tmp / "vinf.dat"
    f["hip_v_inf"].write_text(HIP_OK + hip_line(H1="      2", H5="inf") + "\n")
    f["hip_pm_nan"] = tmp / "pm.dat"
    f["hip_pm_nan"].write_text(HIP_OK + hip_line(H1="      2", H12="nan") + "\n")
    f["hip_pm_huge"] = tmp / "pmh.dat"
    f["hip_pm_huge"].write_text(HIP_OK + hip_line(H1="      2", H12="1e30") + "\n")
    f["hip_long_id"] = tmp / "id.dat"
    f["hip_long_id"].write_text(hip_line(H1="12345678901234567890123") + "\n")
    f["hip_empty"] = tmp / "empty.dat"
    f["hip_empty"].write_text("")
    f["bsc_long_hr"] = tmp / "bsc.txt"
    f["bsc_long_hr"].write_text('-16.7 6.75 -1.46 "Sirius" 12345678901234567890123 48915 151881\n')
    f["csv_empty"] = tmp / "e.csv"
    f["csv_empty"].write_text("")
    f["csv_header"] = tmp / "h.csv"
    f["csv_header"].write_text("ra_deg,dec_deg,vmag\n")
    f["csv_no_v"] = tmp / "nov.csv"
    f["csv_no_v"].write_text("RA,DE\n1,2\n")
    f["csv_ok"] = tmp / "ok.csv"
    f["csv_ok"].write_text("ra_deg,dec_deg,vmag\n1,2,3\n")
    f["a_file"] = tmp / "a_file"
    f["a_file"].write_text("x")
    f["a_dir"] = tmp / "a_dir"
    f["a_dir"].mkdir()
    return f


CASES = [  # (argument list with {names} of _files, message fragment)
    (["build", "--seed", "-1"], "argument --seed: -1 is out of range"),
    (["stats", "embedded", "--seed", "-1"], "argument --seed: -1 is out of range"),
    (["compare", "--seed", "-1"], "argument --seed: -1 is out of range"),
    (["mesh", "compare", "--seed", "-1"], "argument --seed: -1 is out of range"),
    (["build", "--epoch", "nan"], "argument --epoch: 'nan' is not a finite number"),
    (["build", "--epoch", "1e30"], "argument --epoch: 1e30 is out of range [1900, 2100]"),
    (["build", "--epoch", "99999"], "argument --epoch: 99999 is out of range [1900, 2100]"),
    (["build", "--epoch", "-99999"], "argument --epoch: -99999 is out of range [1900, 2100]"),
    (["build", "--catalog", "{hip_var_nan}"], "line 2: field H6 (VarFlag) is 'nan': must be blank, 1, 2 or 3"),
    (["build", "--catalog", "{hip_v_inf}"], "line 2: field H5 (Vmag) is 'inf': not a finite number"),
    (["build", "--catalog", "{hip_pm_nan}"], "line 2: field H12 (pmRA) is 'nan': not a finite number"),
    (["build", "--catalog", "{hip_pm_huge}"], "line 2: field pm_ra_mas_per_yr is 1e+30: proper motion must be"),
    (["build", "--catalog", "{hip_long_id}"], "line 1: field H1 (HIP) is '12345678901234567890123': out of range"),
    (["build", "--catalog", "{bsc_long_hr}"], "line 1: field 5 (HR) is '12345678901234567890123': out of range"),
    (["build", "--catalog", "{hip_empty}"], "no stars to screen"),
    (["build", "--catalog", "{csv_empty}", "--source-epoch", "2000"], "line 1 (header): the file is empty"),
    (["build", "--catalog", "{csv_header}", "--source-epoch", "2000"], "no stars to screen"),
    (["build", "--catalog", "{csv_no_v}", "--source-epoch", "2000", "--columns", "ra_deg=RA,dec_deg=DE,vmag=V"],
     "line 1 (header): no column 'V' for vmag; the header has: RA, DE"),
    (["build", "--catalog", "{csv_ok}"], "a CSV file does not give the epoch of its positions; say it with "
                                         "--source-epoch"),
    (["build", "--fov", "0.01", "--samples", "2000"], "even with every star of the catalog (V <= 8.00, 41394 stars) "
                                                      "a sampled 0.01x0.01 deg field holds only 0 stars"),
    (["build", "--mag-step", "-1"], "argument --mag-step: -1 is out of range (0, 5]"),
    (["build", "--mag-limit", "-3"], "argument --mag-limit: -3 is out of range [-2, 30]"),
    (["build", "--catalog", "/dev/zero"], "/dev/zero: is not a regular file"),
    (["build", "--catalog", "{a_dir}"], "is a directory; give a catalog file"),
    (["build", "--fov", "95x15"], "fov = '95x15': 95 deg is out of range (0, 90]"),
    (["build", "--min-stars", "0"], "argument --min-stars: 0 is out of range"),
    (["build", "--min-stars", "20"], "min_stars = 20 is out of range [1, stars_per_fov = 15]"),
    (["build", "--catalog", "/nonexistent/cat.csv"], "no such file"),
    (["build", "--boresight", "400,0"], "--boresight = '400,0' is outside"),
    (["build", "--method", "greedy-cover", "--method-option", "shape=square"],
     "--method-option shape=square: shape of greedy-cover is one of rectangle, inscribed"),
    (["build", "--method", "mc", "--method-option", "min_stars=5"], "mc has no option 'min_stars'"),
    (["build", "--method", "lattice", "--method-option", "spacing_deg=abc"], "spacing_deg of lattice must be a float"),
    (["stats", "embedded", "--stats-samples", "0"], "argument --stats-samples: 0 is out of range"),
    (["stats", "embedded", "--json", "{a_dir}"], "--json = '{a_dir}' is a directory"),
    (["compare", "--convergence", "abc"], "--convergence: 'abc' is not a number of boresights"),
    (["compare", "--methods", "mc,nope"], "--methods: nope not among"),
    (["mesh", "compare", "--json", "{a_dir}"], "--json = '{a_dir}' is a directory"),
    (["mesh", "compare", "--levels", "0-3"], "levels must lie in 1..10"),
    (["mesh", "compare", "--levels", "a-b"], "is not a range like 1-8"),
    (["report", "{a_dir}"], "no manifest.json; not a starsieve build directory"),
    (["export", "{a_dir}", "--format", "csv", "--out", "{a_dir}/x.csv"],
     "no manifest.json; not a starsieve build directory"),
    (["export", "{a_dir}", "--format", "binary", "--level", "0", "--out", "x.img"], "argument --level: 0 is out of "
                                                                                   "range [1, 12]"),
    (["build", "--isolation", "0"], "argument --isolation: 0 is out of range (0, 60]"),
    (["build", "--isolation", "3", "--isolation-mag", "nan"], "argument --isolation-mag: 'nan' is not a finite"),
    (["simulate", "embedded", "--frames", "0"], "argument --frames: 0 is out of range"),
    (["simulate", "embedded", "--frames", "5", "--centroid-noise", "-1"], "argument --centroid-noise: -1 is out of"),
    (["simulate", "embedded", "--frames", "5", "--focal-error", "0.5"], "argument --focal-error: 0.5 is out of"),
    (["simulate", "embedded", "--frames", "5", "--fov", "abc"], "fov = 'abc' is not 'FXxFY'"),
    (["simulate", "{a_dir}", "--frames", "5"], "no manifest.json; not a starsieve build directory"),
    (["simulate", "{csv_ok}", "--frames", "5"], "a CSV file does not give the epoch of its positions"),
    (["solve", "{a_dir}", "--centroids", "{csv_ok}"], "no manifest.json; not a starsieve build directory"),
    (["identify", "--methods", "nope"], "--methods: nope not among"),
    (["identify", "--solver-option", "tetra3rs=1"], "--solver-option 'tetra3rs=1' is not SOLVER.KEY=VALUE"),
    (["identify", "--width", "8"], "argument --width: 8 is out of range [16, 65536]"),
    (["build", "--pool-mag", "nan"], "argument --pool-mag: 'nan' is not a finite number"),
    (["build", "--pool-mag", "5.0"], "--pool-mag = 5 must be fainter than --mag-limit = 5.6"),
    (["build", "--pool-mag", "6", "--method", "lattice"], "--pool-mag: method lattice cannot draw on a deeper pool"),
    (["build", "--method", "greedy-cover", "--method-option", "objective=best"], "objective of greedy-cover is one of"),
    (["build", "--method", "greedy-cover", "--method-option", "certified_min=0"], "certified_min of greedy-cover = 0"),
    (["certify", "{a_dir}"], "no manifest.json; not a starsieve build directory"),
    (["certify", "{a_dir}", "--cell", "0"], "argument --cell: 0 is out of range"),
    (["certify", "{a_dir}", "--cell", "1", "--finest", "2"], "--finest = 2 must not exceed --cell = 1"),
    (["export", "{a_dir}", "--format", "binary", "--pair-range", "1,2,3", "--out", "x.img"],
     "--pair-range = '1,2,3' is not MIN,MAX in degrees"),
    (["export", "{a_dir}", "--format", "binary", "--pair-range", "0,nan", "--out", "x.img"],
     "--pair-range = '0,nan' is not MIN,MAX in degrees"),
    (["export", "{a_dir}", "--format", "gdr3", "--pairs", "--out", "x.img"],
     "--pairs and --caps apply to the binary and c-header formats, not gdr3"),
    (["solve", "{a_dir}", "--centroids", "{csv_ok}", "--engine", "rust"], "argument --engine: invalid choice: 'rust'"),
    (["identify", "--build", "{a_dir}"], "no manifest.json; not a starsieve build directory"),
]
OUT_CASES = [  # --out that cannot take a build: found before any work
    ("{a_file}", "is a file, not a directory"),
    ("{a_file}/sub", "is not a directory"),
    ("{a_dir_full}", "is a directory that starsieve did not write"),
]


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    return _files(tmp_path_factory.mktemp("bad"))


def _fill(args, files):
    return [a.format(**{k: str(v) for k, v in files.items()}) for a in args]


@pytest.mark.parametrize("args, message", CASES, ids=[" ".join(c[0])[:60] for c in CASES])
def test_bad_input_gets_one_line_exit_2_and_no_output(bad_files, tmp_path, args, message):
    args = _fill(args, bad_files)
    needs_out = args[0] in ("build", "compare", "simulate", "identify") and "--out" not in args
    out = tmp_path / "out"
    code, stdout, stderr = cli(*args, *(["--out", out] if needs_out else []))
    assert code == 2, (stdout, stderr)
    assert _fill([message], bad_files)[0] in stderr
    errors = [line for line in stderr.splitlines() if not line.startswith("starsieve: note: ")]
    assert len(errors) == 1 and "Traceback" not in stderr
    assert not out.exists() and not (tmp_path / "x.img").exists()


@pytest.mark.parametrize("out, message", OUT_CASES)
def test_an_out_that_cannot_take_a_build_is_refused_before_any_work(bad_files, tmp_path, out, message, monkeypatch):
    full = tmp_path / "full"
    full.mkdir()
    (full / "mine.txt").write_text("a user's file")
    files = dict(bad_files, a_dir_full=full)
    import starsieve.screening.pipeline as pipeline

    monkeypatch.setattr(pipeline, "screen", lambda *a, **k: pytest.fail("screened before checking --out"))
    code, _, stderr = cli("build", "--out", _fill([out], files)[0])
    assert code == 2 and message in stderr
    assert (full / "mine.txt").read_text() == "a user's file"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_a_read_only_out_is_refused_before_any_work(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    code, _, stderr = cli("build", "--out", ro / "out")
    assert code == 2 and "is not writable" in stderr
    code, _, stderr = cli("export", tmp_path, "--format", "csv", "--out", ro / "x.csv")
    assert code == 2 and "is not writable" in stderr


def test_bad_catalog_line_exit_2_names_file_line_field(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("ra_deg,dec_deg,vmag\n10,20,3\n10,95,3\n")
    out = tmp_path / "out"
    code, _, stderr = cli("build", "--catalog", bad, "--source-epoch", "2000", "--out", out)
    assert code == 2 and "Traceback" not in stderr
    assert f"{bad}, line 3: field dec_deg is 95.0" in stderr
    assert not out.exists()


def test_failed_run_leaves_previous_outputs_intact(built_copy, tmp_path):
    before = {p.name: p.read_bytes() for p in built_copy.iterdir() if p.is_file()}
    assert cli("build", "--catalog", tmp_path / "missing.dat", "--out", built_copy)[0] == 2
    assert {p.name: p.read_bytes() for p in built_copy.iterdir() if p.is_file()} == before
    assert not [p for p in built_copy.parent.iterdir() if p.name.startswith(".")]


def test_certify_proves_the_bound_of_a_build_and_fails_above_it(built, tmp_path):
    out, _ = built
    code, stdout, _ = cli("certify", out, "--min-stars", "1", "--json", tmp_path / "c.json")
    assert code == 0 and "proved: at least 1 star in the true 15x15 field at every attitude (it proves 1)" \
        in stdout
    cert = json.loads((tmp_path / "c.json").read_text())
    assert cert["passes"] and cert["certified_min"] == 1 and cert["stars"] > 2000
    code, stdout, _ = cli("certify", out, "--finest", "0.25")
    assert code == 1 and stdout.startswith("refuted: ") and "fewer than 4 stars" in stdout
    assert "witnesses, the fewest first" in stdout and ": 1 star (id " in stdout


def test_greedy_cover_options_reach_the_cli(tmp_path):
    code, _, err = cli("build", "--catalog", "embedded", "--method", "greedy-cover", "--method-option", "min_stars=5",
                       "--method-option", "shape=inscribed", "--method-option", "tolerance_deg=4",
                       "--samples", "2000", "--stats-samples", "500", "--out", tmp_path / "g")
    assert code == 0, err
    rep = json.loads((tmp_path / "g" / "report.json").read_text())
    rec = rep["steps"][-1]["record"]
    assert rec["min_stars"] == 5 and rec["shape"] == "inscribed" and rec["tolerance_deg"] == 4.0
    assert rep["parameters"]["method_options"] == {"min_stars": 5, "shape": "inscribed", "tolerance_deg": 4.0}


@need(BSC5)
def test_build_on_bsc5_greedy(tmp_path):
    code, stdout, err = cli("build", "--catalog", BSC5, "--pair-policy", "greedy", "--samples", "20000",
                            "--stats-samples", "2000", "--out", tmp_path / "b")
    assert code == 0, err
    rep = json.loads((tmp_path / "b" / "report.json").read_text())
    # greedy on BSC5 reproduces the paper's Table 2 at the first two steps exactly
    assert [s["around"]["circumscribed"] for s in rep["steps"]][:2] == [74, 54]
    assert rep["steps"][1]["stars"] == 2758


def test_mesh_compare_writes_json_and_verdicts(tmp_path):
    out = tmp_path / "cmp.json"
    code, text, _ = cli("mesh", "compare", "--levels", "3-4", "--boresights", "300", "--no-healpix", "--json", out)
    assert code == 0
    assert "| seed L4 | 512 |" in text and "does not hold: an 8x8 field touches at most 6 cells" in text
    rep = json.loads(out.read_text())
    assert rep["parameters"]["levels"] == [3, 4] and rep["parameters"]["boresights"] == 300
    assert {r["partition"] for r in rep["rows"]} >= {"grid 40x20", "seed L3", "HTM d2", "cube 6x5x5"}


def test_progress_bars_never_run_past_their_total():
    from starsieve.commands.common import Progress

    seen = []

    class Bar:
        def __init__(self, total, desc, **kw):
            self.total, self.n, self.desc = total, 0, desc
            seen.append(self)

        def update(self, k):
            self.n += k

        def close(self):
            pass

    import tqdm

    real = tqdm.tqdm
    tqdm.tqdm = Bar
    try:
        with Progress(enabled=True) as p:
            for stage in ("boresights", "round 2: boresights"):
                for _ in range(7):
                    p(3000, 20000, stage)
            p(1, 4, "statistics")
    finally:
        tqdm.tqdm = real
    assert [b.desc for b in seen] == ["boresights", "round 2: boresights", "statistics"]
    assert all(b.n <= b.total for b in seen) and seen[0].n == 20000


def test_build_certify_that_falls_short_exits_1_and_still_writes_the_build(tmp_path):
    """The paper's catalog holds 1 star at its worst attitude: a build asking for a proof of 4 is written, records
    the shortfall, and exits 1 with one line naming the minimum proved, the worst attitude and the sky's count."""
    out = tmp_path / "out"
    code, stdout, err = cli("build", "--samples", "2000", "--stats-samples", "200", "--certify", "--out", out)
    assert code == 1 and len(err.strip().splitlines()) == 1, err
    assert err.startswith("starsieve: proof failed: the certificate proves at least 1 star in the true field, not "
                          "the 4 asked; worst attitude RA ")
    rec = json.loads((out / "report.json").read_text())["certificate"]
    short = rec["shortfall"]
    assert not rec["passes"] and short["proved"] == rec["certified_min"] == 1 and short["asked"] == 4
    assert short["catalog_stars"] >= short["proved"] and short["sky_stars"] >= short["catalog_stars"]
    assert f"the catalog holds {starsieve.report.tables.stars(short['catalog_stars'])} there" in err
    code, _, err = cli("build", "--samples", "2000", "--stats-samples", "200", "--certify", "--min-stars", "1",
                       "--out", tmp_path / "one")
    assert code == 0 and err == "", err
    assert json.loads((tmp_path / "one" / "report.json").read_text())["certificate"]["shortfall"] is None


def test_every_message_of_the_cli_has_one_prefix(tmp_path):
    """Errors, notes and usage all begin "starsieve: ", whichever command speaks."""
    bad = tmp_path / "bad.csv"
    bad.write_text("ra_deg,dec_deg,vmag\n1,2,3\n")
    cases = [("build", "--catalog", bad, "--out", tmp_path / "o"), ("build", "--no-such-flag"),
             ("export", tmp_path, "--format", "csv", "--out", tmp_path / "x.csv"), ("solve", tmp_path),
             ("certify", tmp_path / "missing")]
    for args in cases:
        _, _, err = cli(*args)
        assert err and all(line.startswith("starsieve: ") for line in err.splitlines()), (args, err)


def test_one_number_is_the_same_field_in_every_command(tmp_path):
    """--fov 11.4 is 11.4 across: a build's 11.4 x 11.4 square (as calibrate's and solve's 11.4 is an image's
    width), never a circle, which is said as circle:D."""
    from starsieve.io.rundir import open_run

    for fov, shape, fy in (("11.4", "rectangle", 11.4), ("11.4x8", "rectangle", 8.0), ("circle:11.4", "circle", 11.4)):
        code, out, err = cli("build", "--fov", fov, "--samples", "2000", "--stats-samples", "200", "--out",
                             tmp_path / shape / fov)
        assert code == 0, err
        s = open_run(tmp_path / shape / fov).sensor
        assert (s.shape, s.fov_x_deg, s.fov_y_deg) == (shape, 11.4, fy)
    assert "true circle:11.4 field at random roll" in out


def test_what_a_build_cannot_honour_is_said(tmp_path):
    from starsieve.camera import Camera, camera_json_bytes

    cam = tmp_path / "cam.json"
    cam.write_bytes(camera_json_bytes(Camera(1024, 1024, 3889.0)))
    code, _, err = cli("build", "--camera", cam, "--fov", "15x15", "--out", tmp_path / "a")  # the default, given
    assert code == 2 and "--fov does not apply with --camera" in err and not (tmp_path / "a").exists()
    code, _, err = cli("build", "--mag-limit", "9", "--method", "magnitude", "--stats-samples", "200", "--out",
                       tmp_path / "b")
    assert code == 0
    assert "note: --mag-limit 9 reaches past the catalog's faintest star (V 8.00" in err


def test_progress_off_a_terminal_is_a_line_per_long_stage():
    """Piped or logged, a stage says nothing for 10 s, then a line, then one a minute."""
    import io

    from starsieve.commands.common import Progress

    now = [0.0]
    stream = io.StringIO()
    p = Progress(enabled=False, clock=lambda: now[0], stream=stream)
    for t in (0.0, 5.0, 9.9):
        now[0] = t
        p(10, 1000, "boresights")
    assert stream.getvalue() == ""
    now[0] = 10.5
    p(10, 1000, "boresights")
    now[0] = 30.0
    p(10, 1000, "boresights")
    now[0] = 71.0
    p(10, 1000, "boresights")
    now[0] = 72.0
    p(1, 3, "certificate")  # a new stage starts its own clock
    assert stream.getvalue().splitlines() == ["starsieve: boresights: 40 of 1000 after 10 s",
                                              "starsieve: boresights: 60 of 1000 after 71 s"]
    now[0] = 80.0
    p(1, 3, "certificate")  # 8 s in: a short stage says nothing
    assert len(stream.getvalue().splitlines()) == 2
    for t in (81.0, 95.0):  # a stage that ends starts anew when it comes again (the next round's)
        now[0] = t
        p(1000, 1000, "boresights")
    assert len(stream.getvalue().splitlines()) == 2
