#!/usr/bin/env python3
"""What a user waits for: wall time of whole CLI commands, each in a fresh process (imports,
reading the catalog, the work, writing the build), best and median of several runs, against
the targets of the speed issue; and the exact selection's C engine against its numpy
reference on the same stars, in the same run.

    python benchmarks/bench_waits.py [--repeat 5] [--only build-exact,stats,...]

Commands: ``build --method exact`` and ``build`` on the embedded catalog, the same exact build
from ``hip_main.dat.gz`` when ../shared/data holds it, ``stats embedded`` and ``report DIR``
at the default mesh level, ``certify DIR``; ``stats`` of the Big Sky file (1e6 stars) and
``compare`` only when named in --only (about 20 s a run each). A fresh Python's own start
(``python -c pass``) and the CLI's imports are printed too: every command pays them. Then, in this process, the readers (the embedded
catalog; ``hip_main.dat.gz`` and its gunzip alone), the exact selection's two engines, and the
certificate's minimum over roll in C against the same sweep in numpy (benchmarks/roll_numpy.py)
on the boresights of a certificate's first level.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import best_of

HIP = Path(__file__).resolve().parents[2] / "shared" / "data" / "hip_main.dat.gz"
BIGSKY = HIP.parent / "bigsky.0.4.0.stars.mag11.parquet"


def wall(cmd, repeat, ok=(0,)):
    """(best, median) seconds of ``cmd`` run ``repeat`` times; raises if it exits with a code not in ``ok``."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True)
        times.append(time.perf_counter() - t)
        if p.returncode not in ok:
            raise SystemExit(f"{' '.join(cmd)} failed:\n{p.stdout}{p.stderr}")
    return min(times), statistics.median(times)


def exact_engines():
    """Seconds of exact selection's C engine and numpy reference on Hipparcos V <= 5.6, and whether
    they chose the same stars."""
    import numpy as np

    from starsieve import Sensor, load_catalog
    from starsieve.screening.methods.exact import exact_union
    from starsieve.screening.steps import close_pairs, magnitude_limit

    sensor = Sensor()
    base = close_pairs(magnitude_limit(load_catalog("embedded"), sensor.mag_limit).catalog, sensor.min_sep_deg).catalog
    xyz = base.unit_vectors()
    rank = np.empty(len(base), np.int64)
    rank[np.lexsort((base.id, base.vmag))] = np.arange(len(base))
    out = {}
    for engine in ("c", "python"):
        t = time.perf_counter()
        out[engine] = (exact_union(xyz, rank, sensor.circumscribed_radius_deg, sensor.stars_per_fov, engine=engine),
                       time.perf_counter() - t)
    same = bool(np.array_equal(out["c"][0], out["python"][0]))
    return len(base), int(out["c"][0].sum()), out["c"][1], out["python"][1], same


def roll_sweeps(repeat):
    """(boresights, C seconds, numpy seconds, same answers) of the minimum over roll at the centres
    of the certificate's 1-degree cells, with their margins, on the paper's catalog."""
    import numpy as np

    import roll_numpy
    from starsieve import Sensor, load_catalog
    from starsieve.screening.steps import magnitude_limit
    from starsieve.sky.certificate import cell_radius_deg, certificate_grid, fewest_over_roll
    from starsieve.sky.fields import FieldIndex

    sensor = Sensor()
    cat = magnitude_limit(load_catalog("embedded"), sensor.mag_limit).catalog
    ra, dec, rho = cell_radius_deg(*certificate_grid(1.0))
    margin = 2.0 * np.sin(np.radians(rho) / 2.0)
    index = FieldIndex(cat.ra_deg, cat.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    t_c, (f_c, r_c) = best_of(lambda: fewest_over_roll(cat, sensor, ra, dec, margin, index), repeat)
    t_np, (f_np, r_np) = best_of(lambda: roll_numpy.fewest_over_roll(cat, sensor, ra, dec, margin, index), repeat)
    same = bool(np.array_equal(f_c, f_np) and np.allclose(r_c, r_np, rtol=0, atol=1e-9))
    return ra.size, t_c, t_np, same


def readers(repeat):
    """Rows (what, best seconds) of reading the catalogs a build starts from."""
    import gzip

    from starsieve import load_catalog, read_hipparcos

    rows = [("read embedded", best_of(lambda: load_catalog("embedded"), repeat)[0])]
    if HIP.is_file():
        raw = HIP.read_bytes()
        rows += [("read hip_main.dat.gz", best_of(lambda: read_hipparcos(HIP), repeat)[0]),
                 ("  of which gunzip", best_of(lambda: gzip.decompress(raw), repeat)[0])]
    return rows


ROWS = ("python", "imports", "build-exact", "build-exact-hip", "build", "stats", "report", "certify", "compare",
        "stats-bigsky", "readers", "exact-engines", "roll-sweeps")
NAMED_ONLY = {"stats-bigsky", "compare"}  # rows run only when --only names them
EXIT_OK = {"certify": (0, 1)}  # exit codes of a finished run: certify exits 1 when the proof falls short


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", default="", help="comma-separated names of the rows to run")
    args = ap.parse_args(argv)
    cli = [sys.executable, "-m", "starsieve"]
    with tempfile.TemporaryDirectory(prefix="starsieve-waits-") as tmp:
        build_dir = str(Path(tmp) / "build")
        rows = [
            ("python", [sys.executable, "-c", "pass"], None),
            ("imports", [sys.executable, "-c", "import starsieve.cli"], None),
            ("build-exact", cli + ["build", "--method", "exact", "--out", str(Path(tmp) / "exact")], 1.0),
            ("build", cli + ["build", "--out", build_dir], None),
            ("stats", cli + ["stats", "embedded"], 3.0),
            ("report", cli + ["report", build_dir], 5.0),
            ("certify", cli + ["certify", build_dir], None),  # the paper's catalog proves 1 star, not 4
            ("compare", cli + ["compare", "--out", str(Path(tmp) / "compare")], None),
        ]
        if HIP.is_file():
            hip = ("build-exact-hip", cli + ["build", "--method", "exact", "--catalog", str(HIP),
                                             "--out", str(Path(tmp) / "hip")], None)
            rows.insert([r[0] for r in rows].index("build-exact") + 1, hip)
        if BIGSKY.is_file():
            rows.append(("stats-bigsky", cli + ["stats", str(BIGSKY)], None))
        only = set(filter(None, args.only.split(",")))
        unknown = only - set(ROWS)
        if unknown:
            ap.error(f"--only: {', '.join(sorted(unknown))} not among {', '.join(ROWS)}")
        if only & {"report", "certify"}:
            only.add("build")  # they read a build
        for name in sorted(only & {"build-exact-hip", "stats-bigsky"} - {r[0] for r in rows}):
            print(f"{name}: its catalog is not in {HIP.parent}; left out")
        print(f"{'command':<18}{'best s':>8}{'median s':>10}{'target s':>10}  ")
        for name, cmd, target in rows:
            if (only and name not in only) or (not only and name in NAMED_ONLY):
                continue
            best, med = wall(cmd, args.repeat, EXIT_OK.get(name, (0,)))
            verdict = "" if target is None else ("met" if med < target else "NOT met")
            print(f"{name:<18}{best:>8.2f}{med:>10.2f}{'' if target is None else f'{target:.1f}':>10}  {verdict}")
    if not only or "readers" in only:
        for what, seconds in readers(args.repeat):
            print(f"{what:<22}{seconds:>8.2f}")
    if not only or "exact-engines" in only:
        n, chosen, t_c, t_py, same = exact_engines()
        print(f"exact selection of {n} stars: C {t_c:.3f} s, numpy reference {t_py:.3f} s ({t_py / t_c:.1f}x), "
              f"{chosen} stars, {'identical' if same else 'DIFFERENT'} sets")
    if not only or "roll-sweeps" in only:
        m, t_c, t_np, same = roll_sweeps(args.repeat)
        print(f"minimum over roll at {m} boresights: C {t_c:.3f} s, numpy {t_np:.3f} s ({t_np / t_c:.1f}x), "
              f"{'identical' if same else 'DIFFERENT'} answers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
