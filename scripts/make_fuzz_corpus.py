#!/usr/bin/env python3
"""Write the seed corpus of the image fuzz target (core/fuzz/corpus), byte for byte the same each run.

    python scripts/make_fuzz_corpus.py

Small valid images from the embedded catalog's brightest stars at levels 1,
2 and 3 (format version 1, and version 2 with its pair section), and a few
broken ones (truncated, wrong magic, empty), so the fuzzer starts from inputs
that reach every check of ss_image_open.
"""

from __future__ import annotations

import sys
from pathlib import Path

import starsieve
from starsieve.io.export.image import image_bytes

OUT = Path(__file__).resolve().parents[1] / "core" / "fuzz" / "corpus"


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
    good = files["valid_l2_40.img"]
    files["truncated.img"] = good[:200]
    files["bad_magic.img"] = b"XXNAVIMG" + good[8:]
    files["empty.img"] = b""
    OUT.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (OUT / name).write_bytes(data)
        print(f"{OUT / name}: {len(data)} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
