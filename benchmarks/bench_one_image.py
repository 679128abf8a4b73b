#!/usr/bin/env python3
"""One image, one process: what a pipeline that calls the solver once per image waits for. Images ESA/Gustav
Pettersson, CC BY-SA 3.0 IGO (../shared/data/real_images).

    python benchmarks/bench_one_image.py [--repeat 7] [--build DIR] [--tetra3rs-db FILE]

Both solvers search a range of fields, 10 to 21 deg across, with no field told, each from what it saved once:
- starsieve: ``starsieve solve WIDE --images ONE.tiff``, WIDE made by ``build --catalog hipparcos --fov 10x7.5
  --fov-max 21 --pool-mag auto`` (its flight.img: the catalog, its tier and the pattern table, opened in place
  by the C core and checked against the build's manifest);
- tetra3rs: a fresh Python process that loads its saved database (``SolverDatabase.generate_from_gaia`` for
  10-21 deg, its bundled Gaia, saved once with ``save_to_file``), reads the TIFF with tifffile, finds 50
  centroids (``extract_centroids``) and solves them (``solve_from_centroids``, fov 15.5 +- 5.5 deg).

Each of the eight real TIFFs is solved by both in turn, --repeat times, every run a fresh process of the same
interpreter with Python's bytecode cache on (a user's default; one run of each before timing). Printed: the
median and best wall time per image of each, their ratio, and whether both solved and agree on the
boresight.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
BUILD = ["build", "--catalog", "hipparcos", "--fov", "10x7.5", "--fov-max", "21", "--pool-mag", "auto"]
TETRA3RS_SOLVE = """\
import sys
import tetra3rs, tifffile
db = tetra3rs.SolverDatabase.load_from_file(sys.argv[1])
px = tifffile.imread(sys.argv[2])
c = tetra3rs.extract_centroids(px, max_centroids=50).centroids
r = db.solve_from_centroids(c, fov_estimate_deg=15.5, fov_max_error_deg=5.5, image_width=px.shape[1],
                            image_height=px.shape[0])
print("unsolved" if r is None else f"{r.ra_deg} {r.dec_deg}")
"""


def environment():
    """The environment of a user's shell: the data folder told, Python's bytecode cache on."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["STARSIEVE_DATA"] = str(DATA)
    return env


def starsieve_command():
    """The installed ``starsieve`` script beside this interpreter (what a user runs), else ``python -m``."""
    script = Path(sys.executable).with_name("starsieve")
    return [str(script)] if script.exists() else [sys.executable, "-m", "starsieve"]


def timed(cmd, env):
    t = time.perf_counter()
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    return time.perf_counter() - t, out


def starsieve_answer(out):
    """(ra, dec) of ``solve``'s one frame line, or None."""
    line = out.stdout.splitlines()[0] if out.returncode == 0 and out.stdout else ""
    if " RA " not in line:
        return None
    words = line.split()
    return float(words[words.index("RA") + 1]), float(words[words.index("Dec") + 1])


def tetra3rs_answer(out):
    words = out.stdout.split()
    return None if out.returncode or len(words) != 2 else (float(words[0]), float(words[1]))


def separation_arcsec(a, b):
    import math

    ra1, de1, ra2, de2 = map(math.radians, (*a, *b))
    c = math.sin(de1) * math.sin(de2) + math.cos(de1) * math.cos(de2) * math.cos(ra1 - ra2)
    return math.degrees(math.acos(max(-1.0, min(1.0, c)))) * 3600.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--build", help="a WIDE build made as above (made here if not given)")
    ap.add_argument("--tetra3rs-db", help="tetra3rs's saved 10-21 deg database (made here if not given)")
    args = ap.parse_args()
    images = sorted((DATA / "real_images").glob("*.tiff"))
    if not images:
        sys.exit(f"no TIFFs in {DATA / 'real_images'}")
    try:
        import tetra3rs
    except ImportError:
        sys.exit("tetra3rs is the rival here: pip install tetra3rs")
    env = environment()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        build = Path(args.build) if args.build else tmp / "wide"
        if not args.build:
            t = time.perf_counter()
            subprocess.run([*starsieve_command(), *BUILD, "--out", str(build)], env=env, check=True,
                           stdout=subprocess.DEVNULL)
            print(f"built {' '.join(BUILD)}: {time.perf_counter() - t:.1f} s")
        db = Path(args.tetra3rs_db) if args.tetra3rs_db else tmp / "tetra3rs.bin"
        if not args.tetra3rs_db:
            t = time.perf_counter()
            tetra3rs.SolverDatabase.generate_from_gaia(max_fov_deg=21.0, min_fov_deg=10.0).save_to_file(str(db))
            print(f"tetra3rs database 10-21 deg: {time.perf_counter() - t:.1f} s")
        flight = build / "flight.img"
        print(f"saved: starsieve {flight.stat().st_size / 1e6:.1f} MB (flight.img), tetra3rs "
              f"{db.stat().st_size / 1e6:.1f} MB")
        script = tmp / "tetra3rs_solve.py"
        script.write_text(TETRA3RS_SOLVE)
        ours = lambda img: [*starsieve_command(), "solve", str(build), "--images", str(img)]  # noqa: E731
        theirs = lambda img: [sys.executable, str(script), str(db), str(img)]  # noqa: E731
        timed(ours(images[0]), env), timed(theirs(images[0]), env)  # bytecode caches written, pages cached
        ts, tt, solved_s, solved_t, apart = [], [], 0, 0, []
        for _ in range(args.repeat):
            for img in images:  # in turn: the machine's noise falls on both alike
                dt, out = timed(ours(img), env)
                a = starsieve_answer(out)
                ts.append(dt)
                dt, out = timed(theirs(img), env)
                b = tetra3rs_answer(out)
                tt.append(dt)
                solved_s, solved_t = solved_s + (a is not None), solved_t + (b is not None)
                if a and b:
                    apart.append(separation_arcsec(a, b))
        n = len(ts)
        print(f"{len(images)} images x {args.repeat}, each a fresh process, no field told (10-21 deg searched):")
        print(f"  starsieve solve: median {1e3 * statistics.median(ts):.0f} ms, best {1e3 * min(ts):.0f} ms; "
              f"solved {solved_s} of {n}")
        print(f"  tetra3rs:        median {1e3 * statistics.median(tt):.0f} ms, best {1e3 * min(tt):.0f} ms; "
              f"solved {solved_t} of {n}")
        print(f"  ratio starsieve / tetra3rs: median {statistics.median(ts) / statistics.median(tt):.2f}x, best "
              f"{min(ts) / min(tt):.2f}x")
        if apart:
            print(f"  boresights apart (the principal axis against tetra3rs's image centre, both solved): median "
                  f"{statistics.median(apart):.0f}\", largest {max(apart):.0f}\"")


if __name__ == "__main__":
    main()
