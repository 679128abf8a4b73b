"""Frame files: centroids as ``frame,x,y,mag`` CSV, and the truth JSON beside a simulated one.

``FRAMES.csv``: a header, then one centroid a line, grouped by frame and
brightest first within a frame; x, y in pixels (origin at the image centre,
x right, y down), mag the measured magnitude. A file without a ``frame``
column is one frame; without ``mag``, its rows are taken brightest first.

``FRAMES.truth.json`` (beside a simulated FRAMES.csv; format version 2): the
camera that took the frames (its whole model, :meth:`~starsieve.camera.Camera.record`),
what the simulation added (magnitude noise, false stars, blends), the seed, the
source catalog's checksum, the sha256 of the CSV it belongs to, and per frame its
true boresight, roll and each centroid's catalog id (0 for a false star), with the
members of blends.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from pathlib import Path

import numpy as np

from ..errors import CatalogFormatError, StarsieveError
from ..io.readers._text import check_regular_file, csv_table, open_text, parse_int, parse_number, sha256_of
from ..io.schema import TRUTH, load_json
from ..camera import Camera
from .simulate import Detection, Frames

__all__ = ["frames_csv_bytes", "found_csv_bytes", "truth_json_bytes", "read_centroids", "truth_path", "read_truth",
           "Centroids"]


TRUTH_VERSION = 2  # version 1 (before the camera was one model) held a pinhole and its detection apart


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


def found_csv_bytes(found, names):
    """The frames CSV of stars found in images (:class:`~starsieve.images.stars.FoundStars`, one per image,
    frame k the k-th): frame,x,y,mag as :func:`read_centroids` reads them, then flux, saturated (0/1) and
    the image's file name (a name that is not valid text written with backslash escapes, as it prints)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["frame", "x", "y", "mag", "flux", "saturated", "image"])
    for k, (st, name) in enumerate(zip(found, names)):
        text = os.fsencode(name).decode("utf-8", "backslashreplace")  # b"bad\xff.tif" -> 'bad\\xff.tif'
        for x, y, m, fl, sat in zip(st.x.tolist(), st.y.tolist(), st.mag.tolist(), st.flux.tolist(),
                                    st.saturated.tolist()):
            w.writerow([k, f"{x:.3f}", f"{y:.3f}", f"{m:.3f}", f"{fl:.1f}", int(sat), text])
    return buf.getvalue().encode("utf-8")


def truth_json_bytes(frames, csv_bytes):
    ids = frames.truth_id.tolist()
    out = []
    for k in range(len(frames)):
        lo, hi = int(frames.offsets[k]), int(frames.offsets[k + 1])
        blends = {str(r - lo): frames.blends[r] for r in range(lo, hi) if r in frames.blends}
        out.append({"frame": k, "ra_deg": round(float(frames.ra_deg[k]), 9),
                    "dec_deg": round(float(frames.dec_deg[k]), 9), "roll_deg": round(float(frames.roll_deg[k]), 9),
                    "ids": ids[lo:hi], **({"blends": blends} if blends else {})})
    doc = {"format": "starsieve frames truth", "version": TRUTH_VERSION, **frames.record(),
           "centroids_sha256": hashlib.sha256(csv_bytes).hexdigest(), "frame_truth": out}
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode("ascii")


class Centroids:
    """Centroids read from a file: offsets (frames + 1), x, y, mag, each frame's number in the file, and the
    file's sha256."""

    def __init__(self, offsets, x, y, mag, numbers, sha256=""):
        self.offsets, self.x, self.y, self.mag, self.numbers, self.sha256 = offsets, x, y, mag, numbers, sha256

    def __len__(self):
        return int(self.offsets.size - 1)

    def with_frames(self, numbers, source):
        """The same centroids over the frames ``numbers`` in that order, a frame the file has no row of empty;
        a frame of the file that ``numbers`` lacks is an error naming ``source``."""
        extra = np.setdiff1d(self.numbers, numbers)
        if extra.size:
            raise StarsieveError(f"{source}: has no frame {int(extra[0])}, which the centroids hold")
        at = {int(k): i for i, k in enumerate(self.numbers.tolist())}
        counts = np.array([self.offsets[at[k] + 1] - self.offsets[at[k]] if k in at else 0 for k in numbers.tolist()],
                          np.int64)
        rows = np.concatenate([np.arange(self.offsets[at[k]], self.offsets[at[k] + 1]) for k in numbers.tolist()
                               if k in at] or [np.zeros(0, np.int64)]).astype(np.int64)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return Centroids(offsets, self.x[rows], self.y[rows], self.mag[rows], np.asarray(numbers, np.int64),
                         self.sha256)


def read_centroids(path, max_abs_px=1e6, max_abs_mag=50.0):
    """Read a centroid CSV (see module doc); errors name the line, field and value."""
    path = check_regular_file(path, "a frames file (CSV)")
    with open_text(path) as f:
        header, records, rows = csv_table(f, path, "give a header frame,x,y,mag")
    for need in ("x", "y"):
        if need not in header:
            raise CatalogFormatError(path, 1, "header", ",".join(header)[:60],
                                     f"no column {need!r}; the columns are frame,x,y,mag")
    col = {name: header.index(name) for name in ("frame", "x", "y", "mag") if name in header}
    frame, xs, ys, mags = [], [], [], []
    for row, ln in zip(records, rows):
        frame.append(parse_int(row[col["frame"]], path, ln, "frame", 0, 10**9) if "frame" in col else 0)
        for name, out in (("x", xs), ("y", ys)):
            v = parse_number(row[col[name]], path, ln, name)
            if abs(v) > max_abs_px:
                raise CatalogFormatError(path, ln, name, row[col[name]], f"beyond +-{max_abs_px:g} pixels")
            out.append(v)
        m = parse_number(row[col["mag"]], path, ln, "mag") if "mag" in col else float(len(mags))
        if abs(m) > max_abs_mag:
            raise CatalogFormatError(path, ln, "mag", row[col["mag"]], f"beyond +-{max_abs_mag:g} magnitudes")
        mags.append(m)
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
    return Centroids(offsets, x, y, mag, numbers, sha256_of(path))


def read_truth(csv_path, centroids):
    """The truth beside a simulated centroid file, as a :class:`~starsieve.identify.simulate.Frames`, or None
    when there is none. ``centroids``: the file as :func:`read_centroids` read it. Refuses a truth file that
    belongs to another CSV, or whose frames the CSV's do not match (a frame without centroids has no rows)."""
    tp = truth_path(csv_path)
    if not tp.is_file():
        return None
    doc = load_json(check_regular_file(tp, "a truth file").read_bytes(), tp, TRUTH)
    if doc.get("version") != TRUTH_VERSION:
        raise StarsieveError(f"{tp}: a truth file of version {doc.get('version')!r}, from an older starsieve; this one "
                             f"reads version {TRUTH_VERSION}: simulate the frames again")
    if doc["centroids_sha256"] != centroids.sha256:
        raise StarsieveError(f"{tp}: belongs to another centroid file (its sha256 differs from {csv_path}'s)")
    ft = doc["frame_truth"]
    numbers = [f["frame"] for f in ft]
    if len(set(numbers)) != len(numbers):
        raise StarsieveError(f"{tp}: frame numbers repeat")
    cent = centroids.with_frames(np.asarray(numbers, np.int64), tp)
    counts = [len(f["ids"]) for f in ft]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    if not np.array_equal(cent.offsets, offsets):
        raise StarsieveError(f"{tp}: its frames do not match {csv_path}'s")
    blends = {}
    for f, lo, n in zip(ft, offsets[:-1], counts):
        for r, mem in f.get("blends", {}).items():
            if not r.isdigit() or int(r) >= n:
                raise StarsieveError(f"{tp}: frame {f['frame']}: blend row {r!r} is not one of its {n} centroids")
            blends[int(lo) + int(r)] = mem
    try:
        camera = Camera.from_record(doc["camera"])
        det = Detection(**doc["detection"])
    except StarsieveError as exc:
        raise StarsieveError(f"{tp}: {exc}") from None
    return Frames(offsets, cent.x, cent.y, cent.mag, np.concatenate([[0]] + [f["ids"] for f in ft])[1:].astype(np.int64),
                  np.array([f["ra_deg"] for f in ft], float), np.array([f["dec_deg"] for f in ft], float),
                  np.array([f["roll_deg"] for f in ft], float), camera, det,
                  {k: doc[k] for k in ("seed", "truth_stars") if k in doc}, blends, numbers=cent.numbers)
