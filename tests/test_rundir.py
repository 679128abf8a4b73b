"""The build directory as one checked artifact (starsieve.io.rundir)."""

import json
import os
import socket
import subprocess
import sys

import pytest

import starsieve
from conftest import cli
from starsieve.io.rundir import MANIFEST, claim, open_run


def test_the_manifest_lists_every_file_with_its_checksum(built):
    d = built[0]
    man = json.loads((d / MANIFEST).read_text())
    on_disk = {str(p.relative_to(d)) for p in d.rglob("*") if p.is_file()} - {MANIFEST}
    assert set(man["files"]) == on_disk and man["kind"] == "build"
    import hashlib

    for name, meta in man["files"].items():
        data = (d / name).read_bytes()
        assert meta == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}


@pytest.mark.parametrize("edit", ["delete a star", "change a magnitude", "change the sensor", "remove a figure"])
def test_every_reader_refuses_a_changed_build_naming_the_file(built_copy, tmp_path, edit):
    if edit in ("delete a star", "change a magnitude"):
        path = built_copy / "catalog.csv"
        lines = path.read_text().splitlines(keepends=True)
        if edit == "delete a star":
            lines.pop(3)
        else:
            cells = lines[3].split(",")
            cells[3] = "1.000"
            lines[3] = ",".join(cells)
        path.write_text("".join(lines))
    elif edit == "change the sensor":
        path = built_copy / "report.json"
        rep = json.loads(path.read_text())
        rep["sensor"]["fov_x_deg"] = 20.0
        path.write_text(json.dumps(rep))
    else:
        path = built_copy / "figures" / "coverage.png"
        path.unlink()
    for args in (["export", built_copy, "--format", "binary", "--out", tmp_path / "x.img"],
                 ["report", built_copy], ["stats", built_copy, "--stats-samples", "100"]):
        code, out, err = cli(*args)
        assert code == 2, (args, out)
        assert str(path) in err and ("differs from manifest.json" in err or "missing" in err), err
    assert not (tmp_path / "x.img").exists()
    with pytest.raises(starsieve.StarsieveError, match="differs from manifest.json|missing"):
        open_run(built_copy)


def test_a_second_writer_is_refused_while_one_runs(tmp_path):
    out = tmp_path / "out"
    with claim(out, "build"):
        code, _, err = cli("build", "--samples", "100", "--stats-samples", "100", "--out", out)
        assert code == 2 and "is being written by another starsieve run" in err and str(os.getpid()) in err
    assert not out.with_name("out.lock").exists()
    assert cli("build", "--samples", "2000", "--stats-samples", "100", "--out", out)[0] == 0


def test_a_lock_left_by_a_killed_run_is_taken_over(tmp_path):
    p = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    lock = {"pid": int(p.stdout), "host": socket.gethostname(), "start": None, "token": "0"}
    (tmp_path / "out.lock").write_text(json.dumps(lock))  # that process has exited
    assert cli("build", "--samples", "2000", "--stats-samples", "100", "--out", tmp_path / "out")[0] == 0


def test_concurrent_builds_never_mix_files(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "starsieve", "build", "--samples", "5000", "--stats-samples", "500", "--out", str(out)]
    procs = [subprocess.Popen(cmd + ["--seed", str(k)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for k in range(3)]
    results = [(p.wait(), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    assert any(code == 0 for code, _ in results)
    assert all(code == 0 or "is being written by another starsieve run" in err for code, err in results), results
    run = open_run(out)  # whoever won, the directory is one whole build
    assert run.report["parameters"]["seed"] in (0, 1, 2)


def test_a_run_of_another_kind_is_refused(built, tmp_path):
    cmp = tmp_path / "cmp"
    assert cli("compare", "--out", cmp, "--methods", "magnitude", "--samples", "100", "--stats-samples", "100",
               "--convergence", "", "--search-grid", "5")[0] == 0
    code, _, err = cli("build", "--samples", "100", "--out", cmp)
    assert code == 2 and "holds a starsieve compare run" in err
    code, _, err = cli("export", cmp, "--format", "csv", "--out", tmp_path / "x.csv")
    assert code == 2 and "a starsieve compare run, not a build run" in err
    assert (cmp / "compare.json").exists()


def test_a_file_is_checked_when_it_is_read_however_it_is_read(built_copy):
    """open_run checks that every listed file is there at its size; each is read and checked against its
    sha256 when first asked for: plainly, prefetched in a thread, or opened beside its hash. A file changed
    in place after the run was opened (its size kept) is refused by each way with the manifest's message,
    and the opener's result is never returned."""
    name = "catalog.csv"
    good = (built_copy / name).read_bytes()
    for way in ("plain", "prefetch", "opened", "prefetch then opened"):
        (built_copy / name).write_bytes(good)
        run = open_run(built_copy)
        bad = bytearray(good)
        bad[-2] ^= 1  # the same size: only the hash tells
        (built_copy / name).write_bytes(bytes(bad))
        seen = []
        with pytest.raises(starsieve.StarsieveError, match=f"{name}: sha256 .* differs from manifest.json"):
            if way.startswith("prefetch"):
                run.files.prefetch(name)
            if way.endswith("opened"):
                run.files.opened(name, lambda data: seen.append(len(data)) or "opened")
            else:
                run.files[name]
        # opened alone runs the opener beside the hash (and does not answer it); prefetched, the hash is known first
        assert (way == "opened") == bool(seen), way
    (built_copy / name).write_bytes(good)
    run = open_run(built_copy)
    run.files.prefetch(name)
    assert run.files.opened(name, len) == len(good) and run.files[name] == good  # read once, then kept
    (built_copy / name).write_bytes(good + b"x")
    with pytest.raises(starsieve.StarsieveError, match="differs from manifest.json"):
        open_run(built_copy)  # a size that differs is refused at the open
    (built_copy / name).write_bytes(good)
    run = open_run(built_copy)
    (built_copy / name).unlink()
    run.files.prefetch(name)  # the thread's error is raised where the file is asked for
    with pytest.raises(starsieve.StarsieveError, match="missing"):
        run.files[name]
