"""Regenerate tests/golden/default_build.json: the default build of the embedded catalog.

Run only when a change of results is intended, and say why in the commit:
    python scripts/update_golden.py
"""

import hashlib
import json
import sys
import tempfile
from pathlib import Path

from starsieve.cli import main

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden" / "default_build.json"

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
