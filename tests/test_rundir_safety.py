"""A run directory never loses what it did not write, survives a kill at any step of its commit, and its
readers refuse anything but the regular files its manifest lists (starsieve.io.rundir)."""

import json
import os
import socket
import subprocess
import sys

import pytest

import starsieve
from conftest import cli
from starsieve.io.rundir import MANIFEST, claim, open_run

FAST = ("--samples", "2000", "--stats-samples", "200")


def build(out, *extra):
    code, _, err = cli("build", *FAST, *extra, "--out", out)
    assert code == 0, err


def listing(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def test_nested_builds_and_a_users_file_survive_a_rebuild_and_a_report(tmp_path):
    x = tmp_path / "X"
    build(x)
    build(x / "bsc5", "--mag-limit", "5.0")
    (x / "notes.txt").write_text("hi\n")
    nested = listing(x / "bsc5")
    code, _, err = cli("report", x)
    assert code == 0, err
    assert (x / "notes.txt").read_text() == "hi\n" and listing(x / "bsc5") == nested
    assert open_run(x / "bsc5").catalog is not None and (x / "report.html").exists()
    build(x, "--seed", "3")  # a rebuild drops the report (the new run did not ask for one), keeps the rest
    assert (x / "notes.txt").read_text() == "hi\n" and listing(x / "bsc5") == nested
    assert not (x / "report.html").exists() and not (x / "figures").exists()
    open_run(x / "bsc5")
    assert json.loads((x / MANIFEST).read_text())["files"].keys() == {"catalog.csv", "verify.csv", "report.json"}


def test_a_nested_run_of_another_kind_and_a_symlink_are_kept_as_they_are(tmp_path):
    x = tmp_path / "X"
    build(x)
    code, _, err = cli("compare", "--out", x / "cmp", "--methods", "magnitude", "--samples", "100",
                       "--stats-samples", "100", "--convergence", "", "--search-grid", "5")
    assert code == 0, err
    secret = tmp_path / "secret.txt"
    secret.write_text("mine\n")
    (x / "link").symlink_to(secret)
    (x / "figures").mkdir()
    (x / "figures" / "mine.png").write_bytes(b"not the report's")
    build(x, "--seed", "1")
    assert (x / "link").is_symlink() and os.readlink(x / "link") == str(secret) and secret.read_text() == "mine\n"
    assert (x / "figures" / "mine.png").read_bytes() == b"not the report's"
    open_run(x / "cmp", "compare")


def test_a_run_that_would_write_over_a_users_path_is_refused_naming_it(tmp_path):
    x = tmp_path / "X"
    build(x)
    (x / "report.html").write_text("my own page\n")
    (x / "figures").mkdir()
    (x / "figures" / "mine.png").write_bytes(b"mine")
    before = listing(x)
    # a file of the user's, and a file inside a directory of theirs (named by the directory)
    for name, hit in (("report.html", "report.html"), ("figures/mine.png", "figures")):
        with claim(x, "build") as run:
            with pytest.raises(starsieve.StarsieveError, match=f": {hit} is not a file of the earlier run, and this "
                                                               f"run would write {name}"):
                run.commit({"catalog.csv": b"x", name: b"the run's own"})
    assert listing(x) == before and (x / "report.html").read_text() == "my own page\n"
    open_run(x)  # the build itself untouched
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # nothing left of the refused commits


def commit_states(tmp_path):
    """A build X with two files of a user's."""
    x = tmp_path / "X"
    build(x)
    (x / "notes.txt").write_text("hi\n")
    (x / "todo.txt").write_text("more\n")
    return x


@pytest.mark.parametrize("stop_after", ["journal", pytest.param("one move", marks=pytest.mark.slow),
                                        pytest.param("moves", marks=pytest.mark.slow), "first rename",
                                        pytest.param("settle", marks=pytest.mark.slow)])
def test_a_commit_killed_at_any_step_is_completed_by_the_next_run(tmp_path, monkeypatch, stop_after):
    x = commit_states(tmp_path)
    old_catalog = (x / "catalog.csv").read_bytes()
    steps = {"n": 0}
    real_rename, real_unlink = os.rename, os.unlink
    # the commit's renames: the user's two files into the new run, the old run aside, the new run into place
    plan = {"journal": 0, "one move": 1, "moves": 2, "first rename": 3, "settle": 4}[stop_after]

    class Killed(BaseException):
        pass

    def rename(a, b):
        if steps["n"] == plan and stop_after != "settle":
            raise Killed()
        steps["n"] += 1
        return real_rename(a, b)

    def unlink(p, *a, **k):
        if stop_after == "settle" and steps["n"] >= 4 and str(p).endswith("catalog.csv"):
            raise Killed()
        return real_unlink(p, *a, **k)

    with pytest.raises(Killed):
        with claim(x, "build") as run:
            monkeypatch.setattr(os, "rename", rename)
            monkeypatch.setattr(os, "unlink", unlink)
            try:
                run.commit({"catalog.csv": b"id,ra_deg,dec_deg,vmag\n", "report.json": b"{}"})
            finally:
                monkeypatch.undo()
    # what a killed process leaves: its lock too (a pid that has ended)
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    lock = {"pid": int(ended.stdout), "host": socket.gethostname(), "start": None, "token": "0"}
    (tmp_path / "X.lock").write_text(json.dumps(lock))
    code, _, err = cli("build", *FAST, "--seed", "5", "--out", x)
    assert code == 0, err
    assert "broke the lock" in err
    assert (x / "notes.txt").read_text() == "hi\n" and (x / "todo.txt").read_text() == "more\n"
    run = open_run(x)
    assert run.report["parameters"]["seed"] == 5 and run.files["catalog.csv"] != old_catalog
    assert sorted(p.name for p in tmp_path.iterdir()) == ["X"]  # no .X.old-*, .X.new-*, journal or lock


def test_a_reader_between_the_two_renames_is_told_to_run_again(tmp_path):
    x = commit_states(tmp_path)
    (tmp_path / ".X.commit").write_text("{}")
    os.rename(x, tmp_path / ".X.old-abc")
    code, _, err = cli("export", x, "--format", "csv", "--out", tmp_path / "x.csv")
    assert code == 2 and "interrupted" in err


def test_an_empty_lock_is_not_starsieves_and_is_kept(tmp_path):
    """starsieve's lock is written whole before it is linked into place: an empty file there is someone else's."""
    (tmp_path / "out.lock").write_bytes(b"")
    code, _, err = cli("build", *FAST, "--out", tmp_path / "out")
    assert code == 2 and "is not a starsieve lock" in err and (tmp_path / "out.lock").exists()


def test_a_lock_naming_a_live_pid_of_another_process_is_broken(tmp_path):
    """pid 1 is alive, but its start time is not the one the lock records: the pid was reused."""
    lock = {"pid": 1, "host": socket.gethostname(), "start": -1, "token": "x"}
    (tmp_path / "out.lock").write_text(json.dumps(lock))
    code, _, err = cli("build", *FAST, "--out", tmp_path / "out")
    assert code == 0 and "a pid now used by another process" in err


def test_a_lock_of_a_live_run_is_respected(tmp_path):
    out = tmp_path / "out"
    with claim(out, "build"):
        lock = json.loads((tmp_path / "out.lock").read_text())
        assert lock["pid"] == os.getpid() and lock["host"] == socket.gethostname() and lock["start"] is not None
        code, _, err = cli("build", *FAST, "--out", out)
        assert code == 2 and f"pid {os.getpid()} on {socket.gethostname()}" in err
    lock = {"pid": os.getpid(), "host": "elsewhere.example", "start": 1, "token": "x"}
    (tmp_path / "out.lock").write_text(json.dumps(lock))
    code, _, err = cli("build", *FAST, "--out", out)
    assert code == 2 and "another host" in err


@pytest.mark.parametrize("out", ["", ".", "/"])
def test_an_output_that_is_no_directory_name_is_refused(out):
    code, _, err = cli("build", *FAST, "--out", out)
    assert code == 2 and "not a directory a run can be written to" in err


def remanifest(d, name, target=None, size=None):
    """Point manifest entry ``name`` at what ``d/name`` now is, as a hostile user re-writes the manifest."""
    man = json.loads((d / MANIFEST).read_text())
    man["files"][name] = {"bytes": size if size is not None else 10, "sha256": "0" * 64}
    (d / MANIFEST).write_text(json.dumps(man))


@pytest.mark.parametrize("kind", ["symlink to /dev/zero", "FIFO", "symlink out", "size differs"])
def test_readers_take_only_regular_files_of_the_listed_size(built_copy, tmp_path, kind):
    d = built_copy
    target = d / "catalog.csv"
    if kind == "symlink to /dev/zero":
        target.unlink()
        target.symlink_to("/dev/zero")
        remanifest(d, "catalog.csv", size=10**9)
    elif kind == "FIFO":
        target.unlink()
        os.mkfifo(target)
        remanifest(d, "catalog.csv")
    elif kind == "symlink out":
        secret = tmp_path / "secret"
        secret.write_text("s3cret\n")
        secret.chmod(0o600)
        (d / "report.html").unlink()
        (d / "report.html").symlink_to(secret)
        remanifest(d, "report.html", size=7)
    else:
        man = json.loads((d / MANIFEST).read_text())
        man["files"]["catalog.csv"]["bytes"] += 1
        (d / MANIFEST).write_text(json.dumps(man))
    for args in (["stats", d, "--stats-samples", "100"], ["report", d],
                 ["export", d, "--format", "csv", "--out", tmp_path / "x.csv"]):
        code, out, err = cli(*args)
        assert code == 2 and len(err.strip().splitlines()) == 1, (args, err)
        assert "symlink" in err or "not a regular file" in err or "differs" in err, err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("manifest", [
    "[]", '"a string"', "[" * 100000 + "]" * 100000, "null",
    '{"format": "starsieve run", "version": 1, "kind": "build", "files": {"catalog.csv": "abc"}}',
    '{"format": "starsieve run", "version": 1, "kind": "build", "files": {"cat\\u0000alog.csv": '
    '{"bytes": 1, "sha256": "' + "0" * 64 + '"}}}',
    '{"format": "starsieve run", "version": 1, "kind": "build", "files": {}}',
    '{"format": "starsieve run", "version": 1, "kind": "build", "files": {"report.json": '
    '{"bytes": true, "sha256": "' + "0" * 64 + '"}}}',
    '{"format": "starsieve run", "version": 1, "kind": 7, "files": {}}',
], ids=["list", "string", "deep", "null", "entry a string", "NUL in a name", "no catalog.csv", "bytes a bool",
        "kind a number"])
def test_a_malformed_manifest_is_a_clear_error(built_copy, tmp_path, manifest):
    (built_copy / MANIFEST).write_text(manifest)
    for args in (["stats", built_copy, "--stats-samples", "100"],
                 ["export", built_copy, "--format", "csv", "--out", tmp_path / "x.csv"], ["certify", built_copy]):
        code, _, err = cli(*args)
        assert code == 2 and err.startswith("starsieve: error: ") and "manifest" in err, (args, err)
        assert len(err.strip().splitlines()) == 1


def test_a_journal_that_points_outside_the_directory_is_refused(tmp_path):
    """A hand-written journal cannot make the next run move or remove anything outside DIR's own names."""
    x = tmp_path / "X"
    build(x)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep\n")
    (tmp_path / ".X.commit").write_text(json.dumps({"new": ".X.new-1", "old": "../elsewhere",
                                                    "moved": ["../victim.txt"]}))
    code, _, err = cli("build", *FAST, "--out", x)
    assert code == 2 and "journal that cannot be read" in err
    assert victim.read_text() == "keep\n" and open_run(x)
