"""Frame files: centroids as ``frame,x,y,mag`` CSV, and the truth JSON beside a simulated one.

``FRAMES.csv``: a header, then one centroid a line, grouped by frame and
brightest first within a frame; x, y in pixels (origin at the image centre,
x right, y down), mag the measured magnitude. A file without a ``frame``
column is one frame; without ``mag``, its rows are taken brightest first.

``FRAMES.truth.json`` (beside a simulated FRAMES.csv): the camera, the
detection model, the seed, the source catalog's checksum, the sha256 of the
CSV it belongs to, and per frame its true boresight, roll and each
centroid's catalog id (0 for a false star), with the members of blends.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path

import numpy as np

from ..errors import CatalogFormatError, StarsieveError
from ..io.readers._text import check_regular_file, lines, parse_int, parse_number

__all__ = ["frames_csv_bytes", "truth_json_bytes", "read_centroids", "truth_path", "read_truth"]


def truth_path(csv_path):
    p = Path(csv_path)
    return p.with_name(p.name.removesuffix(".csv") + ".truth.json")


def frames_csv_bytes(frames):
    buf = io.StringIO()
    buf.write("frame,x,y,mag\n")
    owner = np.repeat(np.arange(len(frames)), np.diff(frames.offsets))
    for k, x, y, m in zip(owner.tolist(), frames.x.tolist(), frames.y.tolist(), frames.mag.tolist()):
        buf.write(f"{k},{x:.3f},{y:.3f},{m:.3f}\n")
    return buf.getvalue().encode("ascii")


def truth_json_bytes(frames, csv_bytes):
    ids = frames.truth_id.tolist()
    out = []
    for k in range(len(frames)):
        lo, hi = int(frames.offsets[k]), int(frames.offsets[k + 1])
        blends = {str(r - lo): frames.blends[r] for r in range(lo, hi) if r in frames.blends}
        out.append({"frame": k, "ra_deg": round(float(frames.ra_deg[k]), 9),
                    "dec_deg": round(float(frames.dec_deg[k]), 9), "roll_deg": round(float(frames.roll_deg[k]), 9),
                    "ids": ids[lo:hi], **({"blends": blends} if blends else {})})
    doc = {"format": "starsieve frames truth", "version": 1, **frames.record(),
           "centroids_sha256": hashlib.sha256(csv_bytes).hexdigest(), "frame_truth": out}
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode("ascii")


class Centroids:
    """Centroids read from a file: offsets (frames + 1), x, y, mag, and each frame's number in the file."""

    def __init__(self, offsets, x, y, mag, numbers):
        self.offsets, self.x, self.y, self.mag, self.numbers = offsets, x, y, mag, numbers

    def __len__(self):
        return int(self.offsets.size - 1)


def read_centroids(path, max_abs_px=1e6):
    """Read a centroid CSV (see module doc); errors name the line, field and value."""
    path = check_regular_file(path)
    with open(path, encoding="latin-1", newline="") as f:
        reader = csv.reader(line for _, line in lines(f, path))
        try:
            header = [h.strip() for h in next(reader, [])]
            if not header or header == [""]:
                raise CatalogFormatError(path, 1, "header", "", "the file is empty: give a header frame,x,y,mag")
            for need in ("x", "y"):
                if need not in header:
                    raise CatalogFormatError(path, 1, "header", ",".join(header)[:60],
                                             f"no column {need!r}; the columns are frame,x,y,mag")
            col = {name: header.index(name) for name in ("frame", "x", "y", "mag") if name in header}
            frame, xs, ys, mags = [], [], [], []
            for row in reader:
                ln = reader.line_num
                if not row or (len(row) == 1 and not row[0].strip()):
                    continue
                if len(row) != len(header):
                    raise CatalogFormatError(path, ln, "record", ",".join(row)[:40],
                                             f"has {len(row)} fields, the header has {len(header)}")
                frame.append(parse_int(row[col["frame"]], path, ln, "frame", 0, 10**9) if "frame" in col else 0)
                for name, out in (("x", xs), ("y", ys)):
                    v = parse_number(row[col[name]], path, ln, name)
                    if abs(v) > max_abs_px:
                        raise CatalogFormatError(path, ln, name, row[col[name]], f"beyond +-{max_abs_px:g} pixels")
                    out.append(v)
                mags.append(parse_number(row[col["mag"]], path, ln, "mag") if "mag" in col else float(len(mags)))
        except csv.Error as exc:
            raise CatalogFormatError(path, reader.line_num, "record", "", f"not CSV ({exc})") from None
    if not xs:
        raise CatalogFormatError(path, None, "file", "", "holds no centroids")
    frame = np.asarray(frame, np.int64)
    order = np.argsort(frame, kind="stable")
    numbers, starts = np.unique(frame[order], return_index=True)
    offsets = np.append(starts, frame.size).astype(np.int64)
    x, y, mag = (np.asarray(a, np.float64)[order] for a in (xs, ys, mags))
    # brightest first within a frame
    for k in range(numbers.size):
        sl = slice(offsets[k], offsets[k + 1])
        o = np.argsort(mag[sl], kind="stable")
        x[sl], y[sl], mag[sl] = x[sl][o], y[sl][o], mag[sl][o]
    return Centroids(offsets, x, y, mag, numbers)


def read_truth(csv_path, data=None):
    """The truth beside a simulated centroid file, as a :class:`~starsieve.identify.simulate.Frames`, or None
    when there is none. Refuses a truth file that belongs to another CSV."""
    from .camera import Camera
    from .simulate import Detection, Frames

    tp = truth_path(csv_path)
    if not tp.is_file():
        return None
    data = Path(csv_path).read_bytes() if data is None else data
    try:
        doc = json.loads(tp.read_bytes())
        if doc.get("format") != "starsieve frames truth":
            raise ValueError("not a starsieve truth file")
    except (ValueError, UnicodeDecodeError) as exc:
        raise StarsieveError(f"{tp}: {exc}") from None
    if doc.get("centroids_sha256") != hashlib.sha256(data).hexdigest():
        raise StarsieveError(f"{tp}: belongs to another centroid file (its sha256 differs from {csv_path}'s)")
    ft = doc["frame_truth"]
    counts = [len(f["ids"]) for f in ft]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    blends = {}
    for f, lo in zip(ft, offsets[:-1]):
        for r, mem in f.get("blends", {}).items():
            blends[int(lo) + int(r)] = mem
    cam = doc["camera"]
    det = Detection(**doc["detection"])
    cent = read_centroids(csv_path)
    if not np.array_equal(cent.offsets, offsets):
        raise StarsieveError(f"{tp}: its frames do not match {csv_path}'s")
    return Frames(offsets, cent.x, cent.y, cent.mag, np.concatenate([f["ids"] for f in ft]).astype(np.int64),
                  np.array([f["ra_deg"] for f in ft]), np.array([f["dec_deg"] for f in ft]),
                  np.array([f["roll_deg"] for f in ft]), Camera(cam["fov_x_deg"], cam["width_px"], cam["height_px"]),
                  det, {k: doc[k] for k in ("seed", "truth_stars") if k in doc}, blends)
