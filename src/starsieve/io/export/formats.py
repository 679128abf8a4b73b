"""Export a navigation catalog in the formats other tools read.

:data:`FORMATS` maps each format name to its writer, the optional library it
needs (checked before any work) and a line of help; each writer returns
``{file name: bytes}`` and the CLI writes them atomically. A new format is a
writer and one row.
"""

from __future__ import annotations

import io
import json
import re
from dataclasses import dataclass

import numpy as np

from ...catalog import COLUMNS, Catalog
from ...errors import StarsieveError
from ..outputs import catalog_csv_bytes, json_bytes
from .image import image_bytes

__all__ = ["FORMATS", "ExportFormat", "export_files", "read_export", "c_identifier"]

_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if inline int long "
    "register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while "
    "_Bool _Complex _Imaginary bool true false NULL main".split())


def _meta(catalog, sensor, provenance):
    return {"format": "starsieve navigation catalog", "epoch_yr": float(catalog.epoch_yr), "stars": len(catalog),
            "sensor": {"fov_x_deg": sensor.fov_x_deg, "fov_y_deg": sensor.fov_y_deg, "shape": sensor.shape,
                       "mag_limit": sensor.mag_limit, "min_sep_deg": sensor.min_sep_deg,
                       "stars_per_fov": sensor.stars_per_fov, "min_stars": sensor.min_stars},
            "provenance": provenance}


def _json(catalog, sensor, provenance):
    cols = {}
    for name, arr in catalog.columns().items():
        if arr.dtype.kind == "f":
            cols[name] = [float(x) if np.isfinite(x) else None for x in arr.tolist()]
        else:
            cols[name] = [int(x) for x in arr.tolist()]
    return json_bytes({**_meta(catalog, sensor, provenance), "columns": cols})


def _fits(catalog, sensor, provenance):
    try:
        from astropy.io import fits
    except ImportError:
        raise StarsieveError("FITS export needs astropy: pip install 'starsieve[fits]'") from None
    cols = [fits.Column(name=name, format="K" if arr.dtype.kind in "iu" else "D", array=arr)
            for name, arr in catalog.columns().items()]
    hdu = fits.BinTableHDU.from_columns(cols, name="NAVSTARS")
    h = hdu.header
    h["EPOCH"] = (float(catalog.epoch_yr), "Julian epoch of the positions")
    h["FOVX"], h["FOVY"] = (sensor.fov_x_deg, "field width, deg"), (sensor.fov_y_deg, "field height, deg")
    h["MAGLIM"] = (sensor.mag_limit, "limiting V magnitude")
    h["MINSEP"] = (sensor.min_sep_deg, "close-pair threshold, deg")
    h["NBRIGHT"] = (sensor.stars_per_fov, "brightest stars kept per field")
    h["MINSTARS"] = (sensor.min_stars, "fewest stars a field needs")
    h["SRCSHA"] = provenance.get("sha256", "")  # sha256 of the input catalog (no room for a comment)
    h["SOURCE"] = provenance.get("source", "")[:68]
    buf = io.BytesIO()
    fits.HDUList([fits.PrimaryHDU(), hdu]).writeto(buf)
    return buf.getvalue()


def _parquet(catalog, sensor, provenance):
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise StarsieveError("Parquet export needs pyarrow: pip install 'starsieve[parquet]'") from None
    table = pa.table(dict(catalog.columns()))
    table = table.replace_schema_metadata({"starsieve": json.dumps(_meta(catalog, sensor, provenance))})
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return buf.getvalue()


def c_identifier(stem):
    """A C identifier for ``stem`` that is never a keyword or reserved: other characters become '_',
    and a name that would start with a digit or '_', or be a keyword, gets the prefix ``ss_``."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", stem) or "image"
    if not re.match(r"[A-Za-z]", name) or name in _C_KEYWORDS or name.upper() in _C_KEYWORDS:
        name = "ss_" + name.lstrip("_")
    return name


def c_header_files(image, stem):
    """``stem.c`` and ``stem.h`` holding an image as a const uint8_t array and its length."""
    name = c_identifier(stem)
    guard = name.upper() + "_H"
    rows = [", ".join(f"0x{b:02x}" for b in image[i:i + 12]) for i in range(0, len(image), 12)]
    h = (f"/* starsieve catalog image ({len(image)} bytes); format: docs/image_format.md.\n"
         " * Read with ss_image_open(); it needs no alignment. */\n"
         f"#ifndef {guard}\n#define {guard}\n\n#include <stddef.h>\n#include <stdint.h>\n\n"
         f"#define {name.upper()}_LEN ({len(image)}u)\n\n"
         f"extern const uint8_t {name}[{name.upper()}_LEN];\nextern const size_t {name}_len;\n\n#endif\n")
    c = (f"/* starsieve catalog image; generated, do not edit. */\n#include \"{stem}.h\"\n\n"
         f"const uint8_t {name}[{name.upper()}_LEN] = {{\n    " + ",\n    ".join(rows) + "\n};\n\n"
         f"const size_t {name}_len = {name.upper()}_LEN;\n")
    return {f"{stem}.h": h.encode("ascii"), f"{stem}.c": c.encode("ascii")}


def _image(catalog, sensor, provenance, level):
    return image_bytes(catalog, sensor, level, provenance.get("sha256", ""), provenance.get("name", ""))


@dataclass(frozen=True)
class ExportFormat:
    name: str
    write: object  # callable(catalog, sensor, provenance, name, level) -> {file name: bytes}
    needs: tuple  # (module, extra) of an optional library, or ()
    help: str
    uses_level: bool = False


FORMATS = {f.name: f for f in (
    ExportFormat("csv", lambda c, s, p, n, lv: {n: catalog_csv_bytes(c)}, (), "the catalog as CSV"),
    ExportFormat("json", lambda c, s, p, n, lv: {n: _json(c, s, p)}, (), "columns and sensor as JSON"),
    ExportFormat("fits", lambda c, s, p, n, lv: {n: _fits(c, s, p)}, ("astropy", "fits"), "a FITS binary table"),
    ExportFormat("parquet", lambda c, s, p, n, lv: {n: _parquet(c, s, p)}, ("pyarrow", "parquet"),
                 "a Parquet table with the sensor in its metadata"),
    ExportFormat("binary", lambda c, s, p, n, lv: {n: _image(c, s, p, lv)}, (),
                 "the on-board image (docs/image_format.md)", uses_level=True),
    ExportFormat("c-header", lambda c, s, p, n, lv: c_header_files(_image(c, s, p, lv), n), (),
                 "the image as PATH.c and PATH.h", uses_level=True),
)}


def export_files(fmt, catalog, sensor, provenance, name, level):
    """``{file name: bytes}`` for one format; ``name`` is the output file name (stem for c-header)."""
    try:
        f = FORMATS[fmt]
    except KeyError:
        raise StarsieveError(f"format = {fmt!r} is not one of {', '.join(FORMATS)}") from None
    return f.write(catalog, sensor, provenance, name, level)


def read_export(fmt, data, path="<export>"):
    """Read a csv, json, fits or parquet export back into a :class:`Catalog` (for round trips).

    A CSV export carries no epoch; it is read as J2000.0, the default build epoch."""
    if fmt == "csv":
        from ..readers.csvfile import read_csv_bytes

        return read_csv_bytes(data, path, epoch_yr=2000.0)
    if fmt == "json":
        doc = json.loads(data)
        cols = {k: np.array([np.nan if x is None else x for x in v]) for k, v in doc["columns"].items()}
        epoch = doc["epoch_yr"]
    elif fmt == "fits":
        from astropy.io import fits

        with fits.open(io.BytesIO(data)) as hdul:
            t = hdul["NAVSTARS"]
            cols = {k: np.array(t.data[k]) for k in COLUMNS}
            epoch = float(t.header["EPOCH"])
    elif fmt == "parquet":
        import pyarrow.parquet as pq

        t = pq.read_table(io.BytesIO(data))
        cols = {k: t.column(k).to_numpy() for k in COLUMNS}
        epoch = json.loads(t.schema.metadata[b"starsieve"])["epoch_yr"]
    else:
        raise StarsieveError(f"cannot read {fmt} exports back")
    for k in ("id", "var_flag", "mult_flag"):
        cols[k] = cols[k].astype(np.int64)
    return Catalog.from_columns(path=path, epoch_yr=epoch, **cols)
