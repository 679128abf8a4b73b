#!/usr/bin/env python3
"""Regenerate the embedded default catalog from hip_main.dat.

    python scripts/make_embedded_catalog.py [../shared/data/hip_main.dat.gz]

Writes src/starsieve/data/hipparcos_v8.csv.gz (Hipparcos entries with V <= 8.0
and an astrometric solution, epoch J1991.25, all Catalog columns) and
hipparcos_v8.json (source checksums, selection, counts, and the sha256 of the
written file). The gzip stream carries no timestamp, so the same input gives
byte-identical output.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import json
import sys
from pathlib import Path

import numpy as np

from starsieve.io.readers.hipparcos import read_hipparcos

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "src" / "starsieve" / "data"
V_LIMIT = 8.0


def main(argv):
    src = Path(argv[1]) if len(argv) > 1 else ROOT.parent / "shared" / "data" / "hip_main.dat.gz"
    cat = read_hipparcos(src)
    keep = cat.take(np.flatnonzero(cat.vmag <= V_LIMIT))
    buf = io.StringIO()
    buf.write("id,ra_deg,dec_deg,vmag,bv,pm_ra_mas_per_yr,pm_dec_mas_per_yr,parallax_mas,var_flag,mult_flag\n")
    def f(x, fmt):
        return "" if not np.isfinite(x) else format(x, fmt)
    for i in range(len(keep)):
        buf.write(f"{keep.id[i]},{keep.ra_deg[i]:.8f},{keep.dec_deg[i]:.8f},{keep.vmag[i]:.2f},"
                  f"{f(keep.bv[i], '.3f')},{f(keep.pm_ra_mas_per_yr[i], '.2f')},"
                  f"{f(keep.pm_dec_mas_per_yr[i], '.2f')},{f(keep.parallax_mas[i], '.2f')},"
                  f"{keep.var_flag[i]},{keep.mult_flag[i]}\n")
    raw = buf.getvalue().encode("ascii")
    packed = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=packed, mtime=0, compresslevel=9) as gz:
        gz.write(raw)
    data = packed.getvalue()
    (OUT / "hipparcos_v8.csv.gz").write_bytes(data)
    with gzip.open(src, "rb") as g:
        md5 = hashlib.md5(g.read()).hexdigest()
    notes = [{k: v for k, v in n.items() if k != "ids"} for n in cat.notes]
    prov = {
        "description": "Hipparcos main catalogue (ESA 1997, CDS I/239), entries with V <= 8.0 and astrometry",
        "source_file": src.name,
        "source_sha256": cat.source_sha256,
        "source_uncompressed_md5": md5,
        "selection": f"Vmag (H5) <= {V_LIMIT}, RAdeg/DEdeg (H8/H9) present",
        "epoch_yr": 1991.25,
        "frame": "ICRS",
        "stars": len(keep),
        "source_entries_read": len(cat),
        "notes": notes,
        "columns": "id=HIP (H1), ra_deg (H8), dec_deg (H9), vmag (H5), bv (H37), pm_ra_mas_per_yr (H12, RA*), "
                   "pm_dec_mas_per_yr (H13), parallax_mas (H11), var_flag (H6), mult_flag (1 if H59 set)",
        "generator": "scripts/make_embedded_catalog.py",
        "licence": "ESA data, free for use with acknowledgement: ESA 1997, The Hipparcos and Tycho Catalogues, "
                   "ESA SP-1200",
        "sha256": hashlib.sha256(data).hexdigest(),
    }
    (OUT / "hipparcos_v8.json").write_text(json.dumps(prov, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {len(keep)} stars, {len(data)} bytes, sha256 {prov['sha256']}")


if __name__ == "__main__":
    main(sys.argv)
