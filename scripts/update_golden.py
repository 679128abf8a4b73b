"""Regenerate tests/golden/default_build.json (the default build of the embedded catalog) and the
quick partition table of seed 0 that ships with the package (src/starsieve/data/partitions_seed0.json).

Run only when a change of results is intended, and say why in the commit:
    python scripts/update_golden.py
"""

import hashlib
import json
import sys
import tempfile
from pathlib import Path

from starsieve.cli import main
from starsieve.evaluation.record import SHIPPED_PARTITIONS, partition_table

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden" / "default_build.json"
(ROOT / "src" / "starsieve" / "data" / SHIPPED_PARTITIONS).write_text(partition_table(0))

with tempfile.TemporaryDirectory() as tmp:
    out = Path(tmp) / "out"
    if main(["build", "--out", str(out)]) != 0:
        sys.exit("the default build failed")
    csv = (out / "catalog.csv").read_bytes()
    rows = csv.decode().splitlines()[1:]
    record = {"command": "starsieve build --out out", "stars": len(rows),
              "catalog_sha256": hashlib.sha256(csv).hexdigest(),
              "ids": sorted(int(r.split(",")[0]) for r in rows)}
GOLDEN.write_text(json.dumps(record, indent=1) + "\n")
print(f"wrote {GOLDEN}: {record['stars']} stars, sha256 {record['catalog_sha256'][:12]}")
