#!/usr/bin/env python3
"""The hostile suite: starsieve's CLI attacked as an attacker and a careless user would, each case in a fresh
process, and the histogram of exit codes it ends with.

    python scripts/hostile_suite.py [--keep DIR]

Each case says the exit codes it may end with; a case that ends otherwise, prints a traceback, exits 70 (an
internal error) or deletes a file it did not write is a failure, and the script exits 1. Cases: a user's file
at DIR.lock (in every command that writes a directory), a FIFO and a sparse 2 GiB file there, outputs at a
lock's name; the star finder over a real image (or a simulated one without ../shared/data) as 64-bit FITS
scaled by 1e35, 1e300, 1e-300 and offset by 1e15; catalogs of one star copied 20,000 and 1,000,000 times and a
header that names nothing; flight images whose header says what its writer never writes; certify of a
0.5 x 60 deg slit under a 2.5 GB address-space cap; and the messages of issue 38's section 5.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MEMORY_CAP = int(2.5 * 2 ** 30)


HUNG = "hung"  # the exit code of a case still running after its time


def run(args, cap=None, timeout=600):
    """(exit code, stdout, stderr) of ``python -m starsieve ARGS`` in a fresh process (``cap``: its address
    space in bytes); HUNG when it runs past ``timeout`` seconds (a FIFO read for ever)."""
    def limit():
        if cap:
            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    try:
        p = subprocess.run([sys.executable, "-m", "starsieve", *map(str, args)], capture_output=True, text=True,
                           timeout=timeout, preexec_fn=limit if cap else None)
    except subprocess.TimeoutExpired:
        return HUNG, "", ""
    return p.returncode, p.stdout, p.stderr


def _holds(check):
    try:
        return bool(check())
    except OSError:  # the file is gone
        return False


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keep", default=None, help="work in this directory and keep it")
    opts = ap.parse_args(argv)
    work = Path(opts.keep or tempfile.mkdtemp(prefix="hostile-"))
    work.mkdir(parents=True, exist_ok=True)
    cases = []  # (name, args, allowed codes, setup or None, cap, what its stdout must say)

    def case(name, args, allowed, setup=None, cap=None, says=None, err_says=None):
        """A case: ``setup()`` runs before it and returns a check of what it must leave alone; ``says`` and
        ``err_says``: what its stdout and its error line must hold."""
        cases.append((name, args, set(allowed), setup, cap, says, err_says))

    fast = ["--samples", "2000", "--stats-samples", "200"]
    assert run(["build", *fast, "--out", work / "NAV"])[0] == 0
    assert run(["simulate", work / "NAV", "--frames", "2", "--seed", "1", "--fov", "11.4", "--height", "768",
                "--images", work / "sky"])[0] == 0

    # ---- 1. the lock ----
    for name, args, target in (
            ("build", ["build", *fast, "--out", work / "L1"], work / "L1"),
            ("report", ["report", work / "NAV"], work / "NAV"),
            ("simulate --images", ["simulate", work / "NAV", "--frames", "1", "--images", work / "L2"], work / "L2"),
            ("compare", ["compare", "--methods", "magnitude", "--samples", "500", "--stats-samples", "100",
                         "--convergence", "", "--out", work / "L3"], work / "L3"),
            ("identify", ["identify", "--methods", "magnitude", "--solvers", "builtin", "--frames", "5", "--no-sweeps",
                          "--samples", "500", "--stats-samples", "100", "--out", work / "L4"], work / "L4"),
            ("solve --wcs", ["solve", work / "NAV", "--images", work / "sky", "--fov", "11.4", "--any-field",
                             "--wcs", work / "L5"], work / "L5")):
        lock = target.with_name(target.name + ".lock")

        def notes(lock=lock):
            lock.write_text("my notes\n")
            return lambda: lock.read_text() == "my notes\n"
        case(f"lock: a user's file at {lock.name} ({name})", args, {2}, notes)

    def fifo():
        os.mkfifo(work / "F.lock")
        return lambda: (work / "F.lock").exists()
    case("lock: a FIFO", ["build", *fast, "--out", work / "F"], {2}, fifo)

    def sparse():
        with open(work / "G.lock", "wb") as f:
            f.truncate(2 << 30)
        return lambda: (work / "G.lock").stat().st_size == 2 << 30
    case("lock: a sparse 2 GiB file", ["build", *fast, "--out", work / "G"], {2}, sparse, cap=MEMORY_CAP)
    def no_lock():
        (work / "NAV.lock").unlink(missing_ok=True)  # the notes the report case left there
        return lambda: not (work / "NAV.lock").exists()
    case("lock: export --format flight at NAV.lock", ["export", work / "NAV", "--format", "flight", "--out",
                                                       work / "NAV.lock"], {2}, no_lock)

    # ---- 2. the finder's dynamic range ----
    try:
        import numpy as np
        from astropy.io import fits

        from starsieve.images.read import read_image
        real = sorted((DATA / "real_images").glob("*.tiff"))
        src = real[0] if real else work / "sky" / "frame_000000.tif"
        px = read_image(src).pixels.astype(np.float64)
        base = run(["centroids", src, "--out", work / "base.csv"])
        want = base[1].splitlines()[-1].split("(")[-1]
        for label, scale, offset in (("x1e35", 1e35, 0.0), ("x1e300", 1e300, 0.0), ("x1e-300", 1e-300, 0.0),
                                     ("+1e15", 1.0, 1e15)):
            path = work / f"real_{label}.fits"
            fits.PrimaryHDU(px * scale + offset).writeto(path, overwrite=True)
            case(f"finder: {src.name} as 64-bit FITS {label}", ["centroids", path, "--out", work / f"{label}.csv"],
                 {0}, says=want)
    except ImportError:
        print("astropy not installed: the finder's FITS cases left out")

    # ---- 4. duplicate catalogs, a header that names nothing ----
    (work / "copies.csv").write_text("ra_deg,dec_deg,vmag\n" + "10.0,20.0,3.0\n" * 20_000)
    case("catalog: 20,000 copies of one line", ["build", *fast, "--source-epoch", "2000", "--catalog",
                                                 work / "copies.csv", "--out", work / "D1"], {2}, cap=MEMORY_CAP)
    (work / "million.csv").write_text("ra_deg,dec_deg,vmag\n" + "33.5,-12.25,5.0\n" * 1_000_000)
    case("catalog: 1,000,000 copies, stats", ["stats", work / "million.csv", "--source-epoch", "2000"], {2},
         cap=MEMORY_CAP)
    (work / "header.csv").write_text("alpha,delta,brightness\n1,2\n" + "4,5,6\n" * 200_000)
    case("catalog: a header that names nothing", ["stats", work / "header.csv", "--source-epoch", "2000"], {2})

    # ---- certify under a memory cap: a 0.5 x 60 deg slit over the 1746-star certified catalog ----
    assert run(["build", "--method", "greedy-cover", "--method-option", "certified_min=4", "--pool-mag", "6",
                "--out", work / "small"])[0] == 0
    assert run(["build", "--catalog", work / "small" / "catalog.csv", "--source-epoch", "2000", "--fov", "0.5x60",
                "--mag-limit", "6", "--method", "magnitude", "--min-stars", "1", "--stars-per-fov", "10000",
                "--min-sep", "0", "--samples", "2000", "--stats-samples", "200", "--out", work / "slit"])[0] == 0
    case("certify: a 0.5x60 slit under a 2.5 GB cap", ["certify", work / "slit", "--min-stars", "1"], {0, 1, 3},
         cap=MEMORY_CAP)

    # ---- 3. flight images of headers no writer writes ----
    assert run(["export", work / "NAV", "--format", "flight", "--out", work / "nav.flight"])[0] == 0
    good = (work / "nav.flight").read_bytes()
    for label, at, value in (("a narrowest field of 1e-45", 52, 1e-45), ("a widest field of 90", 56, 90.0),
                             ("a tier depth of -5", 60, -5.0), ("a tier depth of 1e30", 60, 1e30)):
        data = bytearray(good)
        data[at:at + 4] = struct.pack("<f", value)
        data[-4:] = struct.pack("<I", zlib.crc32(bytes(data[:-4])))
        path = work / f"bad_{at}_{value:g}.flight"
        path.write_bytes(bytes(data))
        case(f"flight: {label}", ["check-image", path], {1})

    # ---- 5. messages ----
    for label, args, says in (
            ("--width 16", ["build", *fast, "--width", "16", "--out", work / "M1"], "--width 16"),
            ("--fov-error -5%", ["solve", work / "NAV", "--images", work / "sky", "--fov", "11.4", "--fov-error",
                                 "-5%"], "--fov-error '-5%' is out of range"),
            ("--fov-error 5 %", ["solve", work / "NAV", "--images", work / "sky", "--fov", "11.4", "--fov-error",
                                 "5 %"], "is not a share"),
            ("--boresight -1e300,10", ["build", "--boresight", "-1e300,10", "--out", work / "M2"], "is outside RA"),
            ("--fov-maxx 21", ["build", "--fov-maxx", "21", "--out", work / "M3"], "did you mean --fov-max?"),
            ("--pool-mag autp", ["build", "--pool-mag", "autp", "--out", work / "M4"], "or auto"),
            ("--fov-max 90 on a 10 deg build", ["build", *fast, "--fov", "10x7.5", "--fov-max", "90", "--out",
                                                work / "M5"], "--fov-max 90"),
            ("--fov 11.4x9.5 on 1024 x 768 images", ["solve", work / "NAV", "--images", work / "sky", "--fov",
                                                     "11.4x9.5", "--any-field"], "not 9.5"),
            ("report of an images run", ["report", work / "sky"], "not a build run")):
        case(f"message: {label}", args, {2}, err_says=says)

    # ---- run ----
    histogram, failures = collections.Counter(), []
    for name, args, allowed, setup, cap, want, err_want in cases:
        check = setup() if setup is not None else None
        code, out, err = run(args, cap=cap, timeout=120)
        histogram[code] += 1
        bad = []
        if code not in allowed:
            bad.append(f"exit {code}, allowed {sorted(allowed)}")
        if "Traceback" in err or code == 70:
            bad.append("internal error or traceback")
        if code == 2 and not (err.startswith("starsieve: error: ") and len(
                [line for line in err.splitlines() if not line.startswith("starsieve: note:")]) == 1):
            bad.append("not one error line")
        if check is not None and not _holds(check):
            bad.append("a file it did not write changed or went")
        if want is not None and want not in out:
            bad.append(f"found other stars than the TIFF's ({want.strip()})")
        if err_want is not None and err_want not in err:
            bad.append(f"its message does not say {err_want!r}")
        print(f"{'FAIL' if bad else 'ok  '} exit {code}: {name}" + (f": {'; '.join(bad)}" if bad else ""))
        if bad:
            failures.append((name, bad, err.strip()[-300:]))
    print("\nexit codes: " + ", ".join(f"{k}: {v}" for k, v in sorted(histogram.items(), key=str)) +
          f" ({len(cases)} cases, {len(failures)} failed)")
    print(json.dumps({"histogram": {str(k): v for k, v in sorted(histogram.items(), key=str)}, "cases": len(cases),
                      "failed": len(failures)}))
    if not opts.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
