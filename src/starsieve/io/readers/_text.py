"""Opening catalog files: plain or gzip text, and their checksums."""

from __future__ import annotations

import gzip
import hashlib
import io
from pathlib import Path

from ...errors import StarsieveError


def sha256_of(path):
    """Hex SHA-256 of a file's bytes as stored (compressed if it is)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def open_text(path):
    """Open ``path`` for reading text, decompressing gzip by its magic bytes."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            magic = f.read(2)
    except OSError as exc:
        raise StarsieveError(f"{path}: cannot read: {exc.strerror}") from None
    if magic == b"\x1f\x8b":
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="latin-1", newline="")
    return open(path, encoding="latin-1", newline="")
