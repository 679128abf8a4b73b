"""Identification: the camera, attitude, frames, the built-in matcher, real solvers, scores and the CLI."""

import importlib.util
import json
import math

import numpy as np
import pytest

import starsieve
from conftest import cli, sky
from starsieve.identify.attitude import boresight_angle_deg, rotation_angle_deg, wahba_svd
from starsieve.camera import Camera
from starsieve.identify.attitude import attitude_matrix, boresight_roll
from starsieve.identify.matcher import PairCatalog, pyramid_order
from starsieve.identify.score import score
from starsieve.identify.simulate import Detection, simulate_frames
from starsieve.identify.solvers import Solver
from starsieve.io.export.formats import gdr3_bytes, hip_main_bytes, read_gdr3
from starsieve.sky.geometry import radec_to_unit

HAS_TETRA3RS = importlib.util.find_spec("tetra3rs") is not None
HAS_CEDAR = importlib.util.find_spec("tetra3") is not None
QUIET = Detection(mag_noise=0.0, false_stars=0.0, blend_px=0.0)
STILL = {"detection_limit_mag": 6.0, "detection_width_mag": 0.0, "centroid_noise_px": 0.0}  # a camera without noise


def test_camera_projects_and_unprojects():
    cam = Camera.of_field(15.0, width_px=1024, height_px=768)
    assert cam.focal_px == pytest.approx(512 / math.tan(math.radians(7.5)))
    assert cam.fov_y_deg == pytest.approx(2 * math.degrees(math.atan(384 / cam.focal_px)))
    x, y = np.array([0.0, 511.9, -300.0]), np.array([0.0, -383.9, 100.0])
    px, py, on = cam.project(cam.directions(x, y))
    assert np.allclose(px, x) and np.allclose(py, y) and on.all()
    assert not cam.project(np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.01]]))[2].any()  # behind, or off the edge


def test_attitude_convention():
    R = attitude_matrix([10.0, 200.0, 33.0], [-30.0, 89.9, 0.0], [0.0, 123.0, 271.0])
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3)) and np.allclose(np.linalg.det(R), 1.0)
    ra, dec, roll = boresight_roll(R)
    assert np.allclose(ra, [10, 200, 33]) and np.allclose(dec, [-30, 89.9, 0]) and np.allclose(roll, [0, 123, 271])
    # roll 0: the camera's +y (down in the image) points north; +x east (right-handed with z out)
    b, north = radec_to_unit(10.0, -30.0), radec_to_unit(10.0, -29.0) - radec_to_unit(10.0, -30.0)
    assert R[0, 2] @ b == pytest.approx(1.0)
    assert R[0, 1] @ (north / np.linalg.norm(north)) == pytest.approx(1.0, abs=1e-4)
    # a star east of the boresight lands at positive x
    east = radec_to_unit(10.5, -30.0)
    assert (R[0] @ east)[0] > 0


def test_wahba_recovers_a_rotation_and_angles_keep_their_precision():
    rng = np.random.default_rng(0)
    R = attitude_matrix(77.0, 12.0, 5.0)
    ref = rng.normal(size=(6, 3))
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    assert np.allclose(wahba_svd(ref @ R.T, ref), R, atol=1e-12)
    R2 = attitude_matrix(77.0, 12.0, 5.0 + 1e-6)  # 3.6 mas of roll
    assert rotation_angle_deg(R, R2) == pytest.approx(1e-6, rel=1e-3)
    assert boresight_angle_deg(R, R2) < 1e-9


def test_k_vector_windows_equal_brute_force():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(400, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    pc = PairCatalog(v, 20.0)
    # the database holds the stored (2^30-scaled) vectors' exact integer dot products, as the image does
    q = np.rint(v * 2.0 ** 30).astype(np.int64)
    cos = (q @ q.T).astype(np.float64) / 2.0 ** 60
    iu = np.triu_indices(400, 1)
    in_db = cos[iu] >= math.cos(math.radians(20))
    nonempty = 0
    for lo in rng.uniform(0, math.radians(20), 200):
        hi = lo + rng.uniform(0, 0.01)
        s, e = pc.window(lo, hi)
        got = sorted(zip(pc.a[s:e].tolist(), pc.b[s:e].tolist()))
        c = cos[iu]
        want = sorted((int(i), int(j)) for i, j, ci, ok in zip(*iu, c, in_db) if ok and math.cos(hi) <= ci <= math.cos(lo))
        assert got == want
        nonempty += bool(got)
    assert nonempty > 100  # the windows hold pairs: the comparison means something


def test_pyramid_order_holds_every_triad_once():
    for n in (4, 7, 10):
        order = pyramid_order(n)
        assert len(order) == len(set(order)) == math.comb(n, 3)
        assert all(i < j < k < n for i, j, k in order) and order[0] == (0, 1, 2)


def hand_sky(n=2500, seed=3):
    rng = np.random.default_rng(seed)
    ra, dec = rng.uniform(0, 360, n), np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    return sky(ra, dec, rng.uniform(1.0, 5.5, n), ids=np.arange(1, n + 1) * 7)


def test_a_frame_of_a_hand_made_sky_is_solved_exactly():
    cat = hand_sky()
    cam = Camera.of_field(20.0, width_px=1024, height_px=1024, **STILL)
    frames = simulate_frames(cat, cam, QUIET, 40, seed=5)
    solver = Solver(cat, cam, "builtin")
    res = solver.solve_frames(frames)
    sc = score(frames, res, cat.id)
    assert sc["false"] == 0 and sc["available"] >= 38  # a noiseless field of >= 4 stars is always solved
    for k, r in enumerate(res):
        lo, hi = frames.offsets[k], frames.offsets[k + 1]
        if r["solved"]:
            assert np.array_equal(r["ids"], frames.truth_id[lo:hi])  # every centroid, exactly
            assert rotation_angle_deg(r["R"], frames.attitudes()[k]) < 1e-6
        else:
            assert hi - lo < 5, r["reason"]


@pytest.mark.parametrize("name,engine,frames", [("builtin", "c", 25), ("builtin", "python", 6)] +
                         ([("tetra3rs", "python", 25)] if HAS_TETRA3RS else []))
def test_frames_of_false_stars_are_never_solved(embedded_j2000, name, engine, frames):
    """Random centroids, no star among them: never solved (the Python reference searches each to its bound
    for seconds, so it gets fewer)."""
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20000).catalog
    cam = Camera()
    solver = Solver(nav, cam, name, engine=engine)
    rng = np.random.default_rng(11)
    for _ in range(frames):
        n = int(rng.integers(4, 40))
        r = solver.solve(rng.uniform(-512, 512, n), rng.uniform(-512, 512, n), np.sort(rng.uniform(2, 6, n)))
        assert not r["solved"] and not r["ids"].any()


def test_simulation_is_seeded_and_its_truth_is_where_the_stars_are(embedded_j2000):
    cam, det = Camera(), Detection()
    a = simulate_frames(embedded_j2000, cam, det, 300, seed=9)
    b = simulate_frames(embedded_j2000, cam, det, 300, seed=9)
    c = simulate_frames(embedded_j2000, cam, det, 300, seed=10)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.truth_id, b.truth_id) and a.blends == b.blends
    assert not np.array_equal(a.ra_deg, c.ra_deg)
    pos = {int(i): v for i, v in zip(embedded_j2000.id, embedded_j2000.unit_vectors())}
    R = a.attitudes()
    for k in range(len(a)):
        lo, hi = a.offsets[k], a.offsets[k + 1]
        mags = a.mag[lo:hi]
        assert np.all(np.diff(mags) >= 0)  # brightest first
        for row in range(lo, hi):
            tid = int(a.truth_id[row])
            if tid and row not in a.blends:
                px, py, _ = cam.project((R[k] @ pos[tid])[None, :])
                assert math.hypot(px[0] - a.x[row], py[0] - a.y[row]) < 3.0  # 0.3 px noise, 10 sigma
    n = np.diff(a.offsets)
    assert 15 < n.mean() < 50 and (a.truth_id == 0).mean() < 0.15


def test_close_stars_make_one_image_with_both_names():
    cat = sky([100.0, 100.0 + 0.5 / 3600, 101.0, 102.0, 99.0], [10.0, 10.0, 10.5, 9.5, 9.0], [3.0, 3.5, 4.0, 4.0, 4.0],
              ids=[11, 12, 13, 14, 15])
    det = Detection(mag_noise=0.0, false_stars=0.0, blend_px=2.0)
    cam = Camera(detection_limit_mag=9.0, detection_width_mag=0.0, centroid_noise_px=0.0)
    frames = simulate_frames(cat, cam, det, 2000, seed=1)
    rows = [r for r, m in frames.blends.items() if sorted(m) == [11, 12]]
    assert rows and all(frames.truth_id[r] == 11 for r in rows)  # named by the brighter
    flux = 10 ** (-0.4 * 3.0) + 10 ** (-0.4 * 3.5)
    assert frames.mag[rows[0]] == pytest.approx(-2.5 * math.log10(flux))
    assert not np.isin(frames.truth_id, [12]).any()


def test_scores_count_right_false_and_unsolved():
    cat = hand_sky()
    cam = Camera.of_field(20.0, **STILL)
    frames = simulate_frames(cat, cam, QUIET, 3, seed=2)
    R = frames.attitudes()
    truth = [frames.truth_id[frames.offsets[k]:frames.offsets[k + 1]] for k in range(3)]
    wrong = truth[1].copy()
    wrong[0] = 999999
    results = [{"solved": True, "R": R[0], "ids": truth[0], "seconds": 0.001},
               {"solved": True, "R": R[1], "ids": wrong, "seconds": 0.002},
               {"solved": False, "R": None, "ids": np.zeros_like(truth[2]), "seconds": 0.003, "reason": "x"}]
    sc = score(frames, results, cat.id)
    assert (sc["available"], sc["false"], sc["unsolved"]) == (1, 1, 1)
    off = [dict(results[0], R=attitude_matrix(*[float(v) + 0.1 for v in boresight_roll(R[0])]))]
    assert score(frames, off + results[1:], cat.id)["false"] == 2  # 0.1 deg off: false even with right ids


def test_gdr3_and_hip_main_exports_read_back_equal(embedded_j2000, tmp_path):
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20000).catalog
    back = read_gdr3(gdr3_bytes(nav))
    assert np.array_equal(back.id, nav.id) and np.array_equal(back.ra_deg, nav.ra_deg)
    assert np.allclose(back.vmag, nav.vmag, atol=1e-6) and np.array_equal(back.dec_deg, nav.dec_deg)
    p = tmp_path / "hip_main.dat"
    p.write_bytes(hip_main_bytes(nav))
    hip = starsieve.read_hipparcos(p)
    assert np.array_equal(hip.id, nav.id) and np.allclose(hip.ra_deg, nav.ra_deg, atol=5e-9)
    assert np.allclose(hip.vmag, nav.vmag, atol=0.005) and np.allclose(hip.pm_ra_mas_per_yr, nav.pm_ra_mas_per_yr,
                                                                      atol=0.005, equal_nan=True)
    big = nav.replace(id=nav.id + 10**10)
    with pytest.raises(starsieve.StarsieveError, match="does not fit hip_main's 6-digit HIP field"):
        hip_main_bytes(big)


@pytest.mark.skipif(not HAS_TETRA3RS, reason="tetra3rs not installed")
def test_tetra3rs_loads_the_gdr3_export_and_solves_with_it(embedded_j2000):
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20000).catalog
    frames = simulate_frames(embedded_j2000, Camera(), Detection(), 200, seed=4)
    for name in ("tetra3rs", "builtin"):
        sc = score(frames, Solver(nav, Camera(), name).solve_frames(frames), nav.id)
        assert sc["availability"] > 0.97 and sc["false"] == 0, name


@pytest.mark.skipif(not HAS_CEDAR, reason="cedar-solve not installed (pip install --no-deps cedar-solve)")
def test_cedar_loads_the_hip_main_export_and_solves_with_it(embedded_j2000):
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20000).catalog
    frames = simulate_frames(embedded_j2000, Camera(), Detection(), 30, seed=4)
    sc = score(frames, Solver(nav, Camera(), "cedar").solve_frames(frames), nav.id)
    assert sc["available"] >= 25


def test_simulate_and_solve_on_a_build(built, tmp_path):
    d = built[0]
    out = tmp_path / "frames.csv"
    code, text, err = cli("simulate", d, "--frames", "60", "--seed", "3", "--out", out)
    assert code == 0, err and "60 frames" in text
    truth = json.loads((tmp_path / "frames.truth.json").read_text())
    assert truth["camera"]["detection_limit_mag"] == 6.0 and len(truth["frame_truth"]) == 60
    assert truth["source_sha256"] == json.loads((d / "report.json").read_text())["input"]["sha256"]
    again = tmp_path / "again.csv"
    assert cli("simulate", d, "--frames", "60", "--seed", "3", "--out", again)[0] == 0
    assert again.read_bytes() == out.read_bytes()
    js = tmp_path / "solve.json"
    code, text, err = cli("solve", d, "--centroids", out, "--json", js)
    assert code == 0, err
    doc = json.loads(js.read_text())
    assert len(doc["frames"]) == 60 and doc["score"]["false"] == 0 and doc["score"]["availability"] > 0.95
    assert "available" in text
    one = tmp_path / "one.csv"  # a file without a frame column is one frame
    lines = out.read_text().splitlines()
    rows = [ln.split(",", 1)[1] for ln in lines[1:] if ln.startswith("0,")]
    one.write_text("x,y,mag\n" + "\n".join(rows) + "\n")
    code, text, err = cli("solve", d, "--centroids", one)
    assert code == 0 and "1 of 1 frames solved" in text, err


@pytest.mark.parametrize("text, message", [
    ("frame,x,y,mag\n0,1,nan,3\n", "line 2: field y is 'nan': not a finite number"),
    ("frame,y,mag\n0,1,3\n", "(header): no column 'x'"),
    ("", "(header): the file is empty"),
    ("frame,x,y,mag\n-1,1,2,3\n", "line 2: field frame is '-1': out of range"),
    ("frame,x,y,mag\n0,1e9,2,3\n", "line 2: field x is '1e9': beyond"),
    ("frame,x,y,mag\n", "holds no centroids"),
])
def test_bad_centroid_files_get_one_line_and_exit_2(built, tmp_path, text, message):
    p = tmp_path / "c.csv"
    p.write_text(text)
    code, _, err = cli("solve", built[0], "--centroids", p)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_truth_file_of_other_frames_is_refused(built, tmp_path):
    out = tmp_path / "f.csv"
    assert cli("simulate", built[0], "--frames", "5", "--out", out)[0] == 0
    out.write_text(out.read_text().replace(",", ", ", 1))  # same frames, other bytes
    code, _, err = cli("solve", built[0], "--centroids", out)
    assert code == 2 and "belongs to another centroid file" in err


def test_identify_ranks_catalogs(tmp_path):
    out = tmp_path / "id"
    code, text, err = cli("identify", "--frames", "150", "--no-sweeps", "--methods", "mc,lattice", "--solvers",
                          "builtin", "--samples", "5000", "--out", out)
    assert code == 0, err
    res = json.loads((out / "identify.json").read_text())
    cats = [r["catalog"] for r in res["rows"]]
    assert cats[:2] == ["mc", "lattice"] and cats[2].startswith("solver's own")
    for r in res["rows"]:
        assert r["frames"] == 150 and r["available"] + r["false"] + r["unsolved"] == 150
        assert r["database_bytes"] > 0 and r["stars"] > 1000
    assert res["rows"][2]["stars"] > res["rows"][0]["stars"]  # the own catalog holds every detectable star
    assert "| mc |" in text
    code, _, err = cli("identify", "--solvers", "nope", "--out", tmp_path / "x")
    assert code == 2 and "--solvers: nope is not one of" in err


def test_solver_options_are_parsed_and_refused_by_name():
    from starsieve.identify.solvers import parse_solver_options

    assert parse_solver_options(["tetra3rs.match_threshold=1e-7", "builtin.pattern_stars=14"]) == \
        {"tetra3rs": {"match_threshold": 1e-7}, "builtin": {"pattern_stars": 14}}
    for bad, message in (("match_threshold=1", "is not SOLVER.KEY=VALUE"), ("nope.x=1", "'nope' is not one of"),
                         ("builtin.x=abc", "'abc' is not a number"), ("builtin.x=nan", "not a finite number")):
        with pytest.raises(starsieve.StarsieveError, match=message):
            parse_solver_options([bad])
    with pytest.raises(starsieve.StarsieveError, match="solver builtin: no option colour; its options are "
                                                        "centroid_noise_px, .*max_false_probability$"):
        Solver(hand_sky(), Camera(), "builtin", colour=1)
    with pytest.raises(starsieve.StarsieveError, match="this command runs builtin, not tetra3rs"):
        parse_solver_options(["tetra3rs.match_threshold=1e-7"], running=["builtin"])


def test_identify_ranks_a_build_directory_beside_the_methods(built, tmp_path):
    out_dir, _ = built
    out = tmp_path / "id"
    code, text, err = cli("identify", "--frames", "60", "--no-sweeps", "--methods", "mc", "--solvers", "builtin",
                          "--samples", "5000", "--build", out_dir, "--out", out)
    assert code == 0, err
    rows = json.loads((out / "identify.json").read_text())["rows"]
    assert [r["catalog"] for r in rows][:2] == ["mc", f"{out_dir.name} (mc)"]
    assert rows[1]["stars"] == len(starsieve.open_run(out_dir, "build").catalog)
    code, _, err = cli("identify", "--frames", "5", "--build", out_dir, "--epoch", "2016", "--out", tmp_path / "y")
    assert code == 2 and "its catalog is at epoch 2000, the frames at 2016" in err


@pytest.fixture(scope="module")
def paper_and_frames(embedded_j2000):
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20_000).catalog
    frames = simulate_frames(embedded_j2000, Camera(), Detection(), 400, seed=3)
    return nav, frames


def test_the_c_engine_identifies_as_the_python_matcher(paper_and_frames):
    from starsieve.identify.attitude import rotation_angle_deg

    nav, frames = paper_and_frames
    py = Solver(nav, Camera(), "builtin").solve_frames(frames)
    c = Solver(nav, Camera(), "builtin", engine="c").solve_frames(frames)
    assert sum(r["solved"] for r in c) > 390
    for a, b in zip(py, c):
        assert a["solved"] == b["solved"]
        assert np.array_equal(a["ids"], b["ids"])  # the same stars for the same centroids
        if a["solved"]:
            assert rotation_angle_deg(a["R"], b["R"]) * 3600.0 < 1.0  # the same attitude, within 1 arcsec


def test_the_c_engine_takes_centroids_in_any_order_and_refuses_bad_ones(paper_and_frames):
    nav, frames = paper_and_frames
    s = Solver(nav, Camera(), "builtin", engine="c")
    lo, hi = int(frames.offsets[0]), int(frames.offsets[1])
    x, y, m = frames.x[lo:hi], frames.y[lo:hi], frames.mag[lo:hi]
    want = s.solve(x, y, m)
    perm = np.random.default_rng(1).permutation(x.size)
    got = s.solve(x[perm], y[perm], m[perm])
    assert got["solved"] == want["solved"] and np.array_equal(got["ids"], want["ids"][perm])
    assert not s.solve(x[:3], y[:3], m[:3])["solved"]
    line = np.linspace(-400, 400, 12)  # collinear and duplicated centroids: an answer, never a crash
    assert not s.solve(line, line * 0.0, np.arange(12.0))["solved"]
    assert not s.solve(np.zeros(8), np.zeros(8), np.arange(8.0))["solved"]
    many = np.random.default_rng(2)
    r = s.solve(many.uniform(-512, 512, 1000), many.uniform(-512, 512, 1000), np.arange(1000.0))
    assert r["ids"].size == 1000
    with pytest.raises(starsieve.StarsieveError, match="finite"):
        s.solve(np.array([np.nan, 0, 1, 2.0]), np.zeros(4), np.arange(4.0))
    with pytest.raises(starsieve.StarsieveError, match="finite"):
        s.solve(np.zeros(4), np.zeros(4), np.array([0, 1, np.inf, 2.0]))
    with pytest.raises(starsieve.StarsieveError, match="one length"):
        s.solve(x, y[:-1], m)
    with pytest.raises(starsieve.StarsieveError, match="1-D"):
        s.solve(np.zeros((4, 2)), np.zeros(4), np.arange(4.0))
    # the angles the binding computes are boresight_roll's of the matrix it returns
    ra, dec, roll = boresight_roll(want["R"])
    assert abs(want["dec_deg"] - dec) < 1e-9 and abs((want["ra_deg"] - ra + 180) % 360 - 180) < 1e-9
    assert abs((want["roll_deg"] - roll + 180) % 360 - 180) < 1e-9
    # ties keep the caller's order: equal magnitudes are the order given, as no magnitudes are
    tied = s.solve(x, y, np.zeros(x.size))
    assert tied["solved"] == s.solve(x, y)["solved"] and np.array_equal(tied["ids"], s.solve(x, y)["ids"])
    # past the core's 512: the brightest 512 of a shuffled frame
    fx, fy = many.uniform(-512, 512, 900), many.uniform(-512, 512, 900)
    fx[:x.size], fy[:x.size] = x, y
    fm = np.concatenate([m, 20.0 + 1e-3 * np.arange(900 - x.size)])  # the frame's stars, then fainter ones
    shuffle = many.permutation(900)
    a, b = s.solve(fx, fy, fm), s.solve(fx[shuffle], fy[shuffle], fm[shuffle])
    assert a["solved"] == want["solved"] and np.array_equal(a["ids"][:x.size], want["ids"])
    assert b["solved"] == a["solved"] and np.array_equal(b["ids"], a["ids"][shuffle])
    with pytest.raises(starsieve.StarsieveError, match="only the built-in matcher has a C engine"):
        Solver(nav, Camera(), "tetra3rs", engine="c")
    with pytest.raises(starsieve.StarsieveError, match="engine = 'rust'"):
        Solver(nav, Camera(), "builtin", engine="rust")


def test_solve_cli_with_the_c_engine(built, tmp_path):
    out_dir, _ = built
    frames = tmp_path / "f.csv"
    assert cli("simulate", out_dir, "--frames", "40", "--out", frames)[0] == 0
    code, text, err = cli("solve", out_dir, "--centroids", frames, "--engine", "c", "--show", "0")
    assert code == 0, err
    assert "builtin: " in text and "available" in text


def test_tracking_from_a_prior_one_degree_off_finds_the_true_attitude(paper_and_frames):
    from starsieve.identify.attitude import rotation_angle_deg
    from starsieve.identify.score import score

    nav, frames = paper_and_frames
    s = Solver(nav, Camera(), "builtin", engine="c")
    truth = frames.attitudes()
    rng = np.random.default_rng(7)
    out = []
    for k in range(len(frames)):
        sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        a = np.radians(1.0)
        prior = (np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K) @ truth[k]
        assert abs(rotation_angle_deg(prior, truth[k]) - 1.0) < 1e-9
        out.append(s.track(frames.x[sl], frames.y[sl], frames.mag[sl], prior, 1.0))
    sc = score(frames, out, nav.id)
    assert sc["availability"] >= 0.99 and sc["false"] == 0
    assert sum(r["lost_in_space"] for r in out) < 10  # the fallback is rare
    with pytest.raises(starsieve.StarsieveError, match="sigma_deg"):
        s.track(frames.x[:5], frames.y[:5], None, truth[0], 20.0)
    with pytest.raises(starsieve.StarsieveError, match="finite 3 x 3"):
        s.track(frames.x[:5], frames.y[:5], None, np.full((3, 3), np.nan), 1.0)
    with pytest.raises(starsieve.StarsieveError, match="C engine"):
        Solver(nav, Camera(), "builtin").track(frames.x[:5], frames.y[:5], None, truth[0], 1.0)


def test_the_matchers_defaults_are_the_c_cores():
    """One table of defaults (MATCHER_DEFAULTS) for both engines, equal to the core's ss_lis_defaults."""
    from starsieve import _core
    from starsieve.identify.matcher import MATCHER_DEFAULTS as d

    core = _core.lis_defaults()
    assert core == {k: d[k] for k in core} and set(d) - set(core) == {"tolerance_px", "match_radius_px",
                                                                      "rms_limit_px"}  # (derived from the noise)


def test_simulate_tells_its_progress_frame_by_frame(embedded_j2000):
    from starsieve.identify.simulate import Detection, simulate_frames

    done = []
    simulate_frames(embedded_j2000, Camera(), Detection(), 600, seed=2, progress=lambda d, t, s: done.append((d, t, s)))
    assert sum(d for d, _, _ in done) == 600 and {t for _, t, _ in done} == {600} and {s for *_, s in done} == {"frames"}
