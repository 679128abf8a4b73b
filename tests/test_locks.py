"""``DIR.lock`` is starsieve's own: a file there that starsieve did not write (a user's notes, a FIFO, a file
too large to be a lock) is refused, naming it, and kept; no output is ever written at a run's lock name."""

import json
import os
import subprocess
import sys
import threading

import pytest

from conftest import cli
from starsieve.io.rundir import MAX_LOCK_BYTES, claim

FAST = ("--samples", "2000", "--stats-samples", "200")


def one_error_line(code, err):
    assert code == 2 and err.startswith("starsieve: error: ") and len(err.strip().splitlines()) == 1, err


@pytest.fixture(scope="module")
def nav(tmp_path_factory):
    d = tmp_path_factory.mktemp("locks")
    assert cli("build", *FAST, "--out", d / "NAV")[0] == 0
    return d / "NAV"


def ended_pid():
    return int(subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout)


# ---- a user's file at DIR.lock is refused and kept, in every command that writes a directory ----

@pytest.mark.parametrize("content", [b"notes\n", b"", b"12345\n", b'{"pid": 1}', b"\xff\xfe"])
def test_a_file_that_is_not_a_lock_is_refused_and_kept(tmp_path, content):
    (tmp_path / "B.lock").write_bytes(content)
    code, _, err = cli("build", *FAST, "--out", tmp_path / "B")
    one_error_line(code, err)
    assert "B.lock is not a starsieve lock" in err and "move it away" in err
    assert (tmp_path / "B.lock").read_bytes() == content and not (tmp_path / "B").exists()


def test_every_run_directory_command_keeps_a_users_lock_file(nav, tmp_path):
    import shutil

    pytest.importorskip("matplotlib")
    frames = tmp_path / "fr.csv"
    assert cli("simulate", nav, "--frames", "2", "--seed", "1", "--out", frames)[0] == 0
    own = tmp_path / "NAV"
    shutil.copytree(nav, own)
    runs = {
        "report": ("report", own),
        "simulate": ("simulate", nav, "--frames", "1", "--images", tmp_path / "S"),
        "compare": ("compare", "--methods", "magnitude", "--samples", "500", "--stats-samples", "100",
                    "--convergence", "", "--out", tmp_path / "C"),
        "identify": ("identify", "--methods", "magnitude", "--solvers", "builtin", "--frames", "5", "--no-sweeps",
                     "--samples", "500", "--stats-samples", "100", "--out", tmp_path / "I"),
    }
    for name, args in runs.items():
        target = args[-1]
        lock = target.with_name(target.name + ".lock")
        lock.write_text(f"my notes on {name}\n")
        code, _, err = cli(*args)
        one_error_line(code, err)
        assert "is not a starsieve lock" in err, (name, err)
        assert lock.read_text() == f"my notes on {name}\n", name
    before = sorted(p.name for p in own.iterdir())
    assert sorted(p.name for p in own.iterdir()) == before and not (tmp_path / "S").exists()


def test_solve_wcs_keeps_a_users_lock_file(tmp_path):
    pytest.importorskip("astropy")
    assert cli("build", *FAST, "--out", tmp_path / "nav")[0] == 0
    assert cli("simulate", tmp_path / "nav", "--frames", "1", "--seed", "2", "--images", tmp_path / "sky")[0] == 0
    (tmp_path / "W.lock").write_text("mine\n")
    code, _, err = cli("solve", tmp_path / "nav", "--images", tmp_path / "sky", "--fov", "15", "--wcs", tmp_path / "W")
    one_error_line(code, err)
    assert "--wcs = " in err and "W.lock is not a starsieve lock" in err
    assert (tmp_path / "W.lock").read_text() == "mine\n"


def test_a_fifo_at_the_lock_is_refused_at_once(tmp_path):
    os.mkfifo(tmp_path / "B.lock")
    result = {}

    def run():
        result["out"] = cli("build", *FAST, "--out", tmp_path / "B")

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(60)
    assert not t.is_alive(), "a FIFO at the lock hung the build"
    code, _, err = result["out"]
    one_error_line(code, err)
    assert "not a regular file" in err and (tmp_path / "B.lock").exists()


def test_a_huge_file_at_the_lock_is_refused_unread(tmp_path):
    big = tmp_path / "B.lock"
    with open(big, "wb") as f:
        f.truncate(2 << 30)  # sparse: 2 GiB that a read would allocate
    code, _, err = cli("build", *FAST, "--out", tmp_path / "B")
    one_error_line(code, err)
    assert "bytes, not a starsieve lock" in err and big.stat().st_size == 2 << 30
    assert MAX_LOCK_BYTES < 1 << 20


def test_a_directory_or_link_at_the_lock_is_refused(tmp_path):
    (tmp_path / "B.lock").mkdir()
    code, _, err = cli("build", *FAST, "--out", tmp_path / "B")
    one_error_line(code, err)
    assert "is a directory, not a starsieve lock" in err
    (tmp_path / "target").write_text("x")
    (tmp_path / "C.lock").symlink_to(tmp_path / "target")
    code, _, err = cli("build", *FAST, "--out", tmp_path / "C")
    one_error_line(code, err)
    assert "is a symlink, not a starsieve lock" in err and (tmp_path / "target").read_text() == "x"


def test_a_stale_starsieve_lock_is_still_broken(tmp_path):
    import socket

    lock = {"pid": ended_pid(), "host": socket.gethostname(), "start": None, "token": "ab"}
    (tmp_path / "B.lock").write_text(json.dumps(lock))
    code, _, err = cli("build", *FAST, "--out", tmp_path / "B")
    assert code == 0 and "broke the lock" in err and "which has ended" in err
    assert not (tmp_path / "B.lock").exists()


# ---- no output is written at a lock ----

def test_an_export_at_a_builds_lock_name_is_refused(nav, tmp_path):
    lock = nav.with_name("NAV.lock")
    for fmt in ("flight", "csv"):
        code, _, err = cli("export", nav, "--format", fmt, "--out", lock)
        one_error_line(code, err)
        assert "is the lock name of" in err and not lock.exists()


def test_an_output_over_a_live_lock_is_refused_and_a_second_build_waits(nav, tmp_path):
    out = tmp_path / "L"
    with claim(out, "build"):
        lock = tmp_path / "L.lock"
        held = lock.read_bytes()
        for args in (("export", nav, "--format", "csv", "--out", lock),
                     ("stats", nav, "--stats-samples", "100", "--json", lock),
                     ("simulate", nav, "--frames", "1", "--out", lock)):
            code, _, err = cli(*args)
            one_error_line(code, err)
            assert "is the lock of a starsieve run" in err, (args, err)
            assert lock.read_bytes() == held
        code, _, err = cli("build", *FAST, "--out", out)
        one_error_line(code, err)
        assert "is being written by another starsieve run" in err
    assert not (tmp_path / "L.lock").exists()


def test_a_run_directory_at_a_lock_name_is_refused(nav, tmp_path):
    code, _, err = cli("build", *FAST, "--out", nav.with_name("NAV.lock"))
    one_error_line(code, err)
    assert "is the lock name of" in err and not nav.with_name("NAV.lock").exists()


def test_the_lock_is_written_whole_and_read_by_the_next_run(tmp_path):
    """A run's own lock parses as a lock (the next writer is refused while it lives)."""
    with claim(tmp_path / "X", "build"):
        lock = json.loads((tmp_path / "X.lock").read_text())
        assert set(lock) == {"pid", "host", "start", "token"} and lock["pid"] == os.getpid()
        code, _, err = cli("build", *FAST, "--out", tmp_path / "X")
        assert code == 2 and f"pid {os.getpid()}" in err
