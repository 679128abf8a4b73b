#!/usr/bin/env python3
"""Write the seed corpus of the image fuzz target (core/fuzz/corpus), byte for byte the same each run.

    python scripts/make_fuzz_corpus.py

And the matcher's (core/fuzz/corpus_identify): frames of those stars and awkward centroids.

Small valid images from the embedded catalog's brightest stars at levels 1,
2 and 3 (format version 1, and version 2 with its pair section), a flight image, and a few
broken ones (truncated, wrong magic, empty), so the fuzzer starts from inputs
that reach every check of ss_image_open.
"""

from __future__ import annotations

import sys
from pathlib import Path

import starsieve
from starsieve.io.export.image import image_bytes

OUT = Path(__file__).resolve().parents[1] / "core" / "fuzz" / "corpus"
OUT_IDENTIFY = OUT.parent / "corpus_identify"


def identify_corpus(bright, sensor):
    """Centroid files for the matcher's fuzz target (16 bytes a centroid: x, y as little-endian doubles):
    frames of the 150 brightest stars at a few attitudes (solvable), and the awkward cases."""
    import numpy as np

    from starsieve.camera import Camera
    from starsieve.identify.attitude import attitude_matrix

    cam = Camera()
    xyz = bright.unit_vectors()
    out = {}
    for k, (ra, dec, roll) in enumerate(((83.8, -1.2, 30.0), (187.0, -60.0, 200.0), (247.0, -26.0, 95.0))):
        d = xyz @ attitude_matrix(ra, dec, roll).T
        x, y, on = cam.project(d)
        order = np.argsort(bright.vmag[on], kind="stable")
        out[f"frame_{k}.bin"] = np.stack([x[on][order], y[on][order]], axis=1).astype("<f8").tobytes()
    rng = np.random.default_rng(0)
    out["nan.bin"] = np.array([[np.nan, 0.0], [1.0, np.inf], [3.0, 4.0], [5.0, 6.0]], "<f8").tobytes()
    out["duplicates.bin"] = np.tile([[10.0, 20.0]], (12, 1)).astype("<f8").tobytes()
    out["collinear.bin"] = np.stack([np.linspace(-500, 500, 20), np.zeros(20)], axis=1).astype("<f8").tobytes()
    out["thousand.bin"] = rng.uniform(-512, 512, (1000, 2)).astype("<f8").tobytes()
    out["empty.bin"] = b""
    return out


def main():
    cat = starsieve.load_catalog("embedded").sorted_by_magnitude()
    sensor = starsieve.Sensor()
    files = {}
    for level, n in ((1, 12), (2, 40), (3, 150)):
        files[f"valid_l{level}_{n}.img"] = image_bytes(cat.take(slice(0, n)), sensor, level, "00" * 32, "embedded")
    # format version 2: the pair section of the 150 brightest, up to the paper field's diagonal
    files["valid_l3_150_pairs.img"] = image_bytes(cat.take(slice(0, 150)), sensor, 3, "00" * 32, "embedded",
                                                  pairs=(0.0, sensor.diagonal_deg))
    files["valid_l2_40_pairs.img"] = image_bytes(cat.take(slice(0, 40)), sensor, 2, "00" * 32, "embedded",
                                                 pairs=(1.0, 40.0))
    # format version 3: with the cell-cap section (levels 3 and 4)
    files["valid_l3_150_caps.img"] = image_bytes(cat.take(slice(0, 150)), sensor, 3, "00" * 32, "embedded",
                                                 pairs=(0.0, sensor.diagonal_deg), caps=4)
    files["valid_l2_40_caps.img"] = image_bytes(cat.take(slice(0, 40)), sensor, 2, "00" * 32, "embedded",
                                                pairs=(1.0, 40.0), caps=3)
    # the flight image: the 150 brightest with pairs, the next 100 as its tier, patterns for 10 to 21 deg
    from starsieve.identify.flight import flight_bytes, flight_search_camera

    camera, tol = flight_search_camera(10.0, 10.0, 21.0, 1024)
    files["valid_flight_150.img"] = flight_bytes(cat.take(slice(0, 150)), camera, tol, cat.take(slice(150, 250)),
                                                 6.0)
    good = files["valid_l2_40.img"]
    files["truncated.img"] = good[:200]
    files["bad_magic.img"] = b"XXNAVIMG" + good[8:]
    files["empty.img"] = b""
    OUT.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (OUT / name).write_bytes(data)
        print(f"{OUT / name}: {len(data)} bytes")
    OUT_IDENTIFY.mkdir(parents=True, exist_ok=True)
    for name, data in identify_corpus(cat.take(slice(0, 150)), sensor).items():
        (OUT_IDENTIFY / name).write_bytes(data)
        print(f"{OUT_IDENTIFY / name}: {len(data)} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
