"""The C core from several threads at once: each thread with a solver of its own, one catalog and one
index shared read-only, the binding releasing the GIL. Every thread's results equal one thread's.

The core's own test (core/tests/t_threads.c, also under ThreadSanitizer: ``make -C core tsan``) runs the
same on the C API; ``make -C core check`` finds no writable static in the core."""

import threading

import numpy as np
import pytest

import starsieve
from starsieve.camera import Camera
from starsieve.identify.simulate import Detection, simulate_frames

THREADS = 8


@pytest.fixture(scope="module")
def setup(embedded_j2000):
    nav = starsieve.screen(embedded_j2000, starsieve.Sensor(), samples=20000, seed=0).catalog
    cam = Camera()
    frames = simulate_frames(embedded_j2000, cam, Detection(), 40, seed=7)
    index = starsieve.MeshIndex(nav.ra_deg, nav.dec_deg, nav.vmag)
    return nav, cam, frames, index


def run(solver, index, frames, first):
    """Every frame, starting at ``first``: (solve ids and attitude, track ids, cone list) by frame."""
    out = {}
    n = len(frames)
    for j in range(n):
        k = (first + j) % n
        sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
        x, y, m = frames.x[sl], frames.y[sl], frames.mag[sl]
        s = solver.solve(x, y, m)
        prior = frames.attitudes()[k]
        t = solver.track(x, y, m, prior, 1.0)
        cone = index.cone(frames.ra_deg[k], frames.dec_deg[k], 10.5468)
        out[k] = (s["solved"], None if s["R"] is None else np.asarray(s["R"]).tobytes(), np.asarray(s["ids"]).tobytes(),
                  t["solved"], np.asarray(t["ids"]).tobytes(), cone.tobytes())
    return out


def test_threads_each_with_a_solver_get_one_threads_results(setup):
    nav, cam, frames, index = setup
    alone = run(starsieve.Solver(nav, cam, engine="c"), index, frames, 0)
    assert sum(v[0] for v in alone.values()) >= 30  # the frames are solvable: the comparison means something
    for _ in range(3):
        solvers = [starsieve.Solver(nav, cam, engine="c") for _ in range(THREADS)]
        results = [None] * THREADS

        def work(i):
            results[i] = run(solvers[i], index, frames, 5 * i)

        threads = [threading.Thread(target=work, args=(i,)) for i in range(THREADS)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for r in results:
            assert r == alone


def test_one_solver_shared_by_threads_takes_one_frame_at_a_time(setup):
    """A solver's work buffer is its own: threads that share one solver are served in turn, not mixed."""
    nav, cam, frames, index = setup
    solver = starsieve.Solver(nav, cam, engine="c")
    alone = run(solver, index, frames, 0)
    results = [None] * 4

    def work(i):
        results[i] = run(solver, index, frames, 7 * i)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(r == alone for r in results)
