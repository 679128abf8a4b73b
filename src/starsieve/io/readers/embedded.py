"""The catalog shipped inside the package: Hipparcos to V <= 8.0.

Generated from CDS I/239 ``hip_main.dat`` by ``scripts/make_embedded_catalog.py``;
``hipparcos_v8.json`` beside the data records its provenance and checksums.
"""

from __future__ import annotations

import json
from importlib import resources

from ...errors import StarsieveError
from .csvfile import read_csv
from .hipparcos import HIPPARCOS_EPOCH_YR

__all__ = ["read_embedded", "embedded_provenance", "EMBEDDED_NAME"]

EMBEDDED_NAME = "hipparcos_v8"


def embedded_provenance():
    """The provenance record of the embedded catalog (a dict)."""
    text = resources.files("starsieve.data").joinpath(f"{EMBEDDED_NAME}.json").read_text(encoding="utf-8")
    return json.loads(text)


def read_embedded():
    """The embedded Hipparcos V <= 8.0 catalog at epoch J1991.25, checksum verified."""
    prov = embedded_provenance()
    ref = resources.files("starsieve.data").joinpath(f"{EMBEDDED_NAME}.csv.gz")
    with resources.as_file(ref) as path:
        cat = read_csv(path, epoch_yr=HIPPARCOS_EPOCH_YR,
                       source=f"embedded: {prov['description']}")
    if cat.source_sha256 != prov["sha256"]:
        raise StarsieveError(f"embedded catalog checksum {cat.source_sha256} does not match its provenance "
                             f"{prov['sha256']}: the installation is damaged; reinstall starsieve")
    return cat  # the generator's notes (entries of the source it skipped) describe its selection, not this read
