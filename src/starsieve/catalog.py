"""The in-memory star catalog: columnar numpy arrays plus provenance.

A :class:`Catalog` is immutable by convention: every screening step returns a
new one built with :meth:`Catalog.take`. Positions are ICRS degrees at
``epoch_yr`` (Julian years); proper motion in RA includes the cos(Dec) factor.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .epoch import check_epoch
from .errors import CatalogFormatError
from .sky.geometry import radec_to_unit

__all__ = ["Catalog", "COLUMNS"]

# name -> (dtype, fill value where a source lacks the column)
COLUMNS = {
    "id": (np.int64, 0),
    "ra_deg": (np.float64, np.nan),
    "dec_deg": (np.float64, np.nan),
    "vmag": (np.float64, np.nan),
    "bv": (np.float64, np.nan),
    "pm_ra_mas_per_yr": (np.float64, np.nan),
    "pm_dec_mas_per_yr": (np.float64, np.nan),
    "parallax_mas": (np.float64, np.nan),
    "var_flag": (np.int8, 0),
    "mult_flag": (np.int8, 0),
    "band_mag": (np.float64, np.nan),
}
REQUIRED = ("ra_deg", "dec_deg", "vmag")
# Bounds past which a value is a typo or a sentinel, never a star: Barnard's star moves 10.4"/yr and
# Proxima's parallax is 768 mas; V from Sirius (-1.46) to far beyond any sensor.
VMAG_RANGE = (-2.0, 30.0)
PM_MAX_MAS_PER_YR = 100_000.0
PARALLAX_MAX_MAS = 2_000.0
BV_RANGE = (-2.0, 10.0)


@dataclass(frozen=True, eq=False)
class Catalog:
    """Stars as parallel arrays.

    Columns (all length ``n``): ``id`` (int64), ``ra_deg``, ``dec_deg``,
    ``vmag``, ``bv`` (NaN if unknown), ``pm_ra_mas_per_yr`` (RA*, i.e. times
    cos Dec), ``pm_dec_mas_per_yr``, ``parallax_mas`` (NaN if unknown),
    ``var_flag`` (Hipparcos H6: 0 none, 1-3 amplitude class) and ``mult_flag``
    (1 if the source flags the entry as double or multiple), ``band_mag`` (the
    star's magnitude in a calibrated camera's band, V + c (B-V); NaN when the
    catalog was not built for a camera).

    ``source`` names the origin, ``source_sha256`` its checksum, ``notes`` are
    counted gaps a reader skipped (e.g. Hipparcos entries without astrometry).
    """

    id: np.ndarray
    ra_deg: np.ndarray
    dec_deg: np.ndarray
    vmag: np.ndarray
    bv: np.ndarray
    pm_ra_mas_per_yr: np.ndarray
    pm_dec_mas_per_yr: np.ndarray
    parallax_mas: np.ndarray
    var_flag: np.ndarray
    mult_flag: np.ndarray
    band_mag: np.ndarray
    epoch_yr: float = 2000.0
    source: str = ""
    source_sha256: str = ""
    notes: tuple = field(default=())

    @classmethod
    def from_columns(cls, path="<arrays>", rows=None, **kw):
        """Build a validated catalog from column arrays.

        ``rows`` optionally gives the source line number of each entry, used
        in error messages. Missing optional columns are filled; required ones
        (``ra_deg``, ``dec_deg``, ``vmag``) raise :class:`CatalogFormatError`.
        """
        meta = {k: kw.pop(k) for k in ("epoch_yr", "source", "source_sha256", "notes") if k in kw}
        unit = kw.pop("row_unit", "line")
        unique_ids = kw.pop("unique_ids", True)
        numbered = kw.get("id") is None  # no ids: each row is a star of its own, at a place of its own
        unknown = set(kw) - set(COLUMNS)
        if unknown:
            raise TypeError(f"unknown catalog columns: {sorted(unknown)}")
        n = None
        for name in REQUIRED:
            if name not in kw:
                raise CatalogFormatError(path, None, name, None, "required column is missing")
            n = len(kw[name])
        cols = {}
        for name, (dtype, fill) in COLUMNS.items():
            if name in kw and kw[name] is not None:
                arr = np.ascontiguousarray(kw[name], dtype=dtype)
                if arr.shape != (n,):
                    raise ValueError(f"column {name} has shape {arr.shape}, expected ({n},)")
            elif name == "id":
                arr = np.arange(1, n + 1, dtype=np.int64)
            else:
                arr = np.full(n, fill, dtype=dtype)
            cols[name] = arr
        if "epoch_yr" in meta:
            check_epoch(meta["epoch_yr"], f"{path}: epoch of the positions")
        cat = cls(**cols, **meta)
        cat.validate(path, rows, unit, unique_ids=unique_ids)
        if numbered and unique_ids:
            cat._refuse_repeated_positions(path, rows, unit)
        return cat

    def _refuse_repeated_positions(self, path, rows, unit):
        """A catalog without ids names each star by its row: two rows at one position are one star listed twice
        (a file of 20,000 copies of one line would otherwise make 2e8 close pairs)."""
        if len(self) < 2:
            return
        order = np.lexsort((np.arange(len(self)), self.ra_deg, self.dec_deg))
        same = np.flatnonzero((self.ra_deg[order][1:] == self.ra_deg[order][:-1]) &
                              (self.dec_deg[order][1:] == self.dec_deg[order][:-1]))
        if same.size:
            first, again = int(order[same[0]]), int(order[same[0] + 1])
            where = (lambda i: None if rows is None else int(rows[i]))
            seen = f" of {unit} {where(first)}" if rows is not None else f" of row {first + 1}"
            raise CatalogFormatError(path, where(again), "ra_deg, dec_deg",
                                     f"{float(self.ra_deg[again])!r}, {float(self.dec_deg[again])!r}",
                                     f"repeats the position{seen}: a catalog without ids lists each star once "
                                     "(give an id column to keep two entries at one place)", unit=unit)

    def validate(self, path="<arrays>", rows=None, unit="line", unique_ids=True):
        """Raise :class:`CatalogFormatError` at the first out-of-range value.

        Required columns must be finite and in range; optional ones may be
        NaN (unknown) but not infinite or absurd (see the module's bounds).
        Ids are positive (0 marks a false star in a frame's truth) and, unless
        ``unique_ids`` is False, name one entry each.
        """
        def where(i):
            return None if rows is None else int(rows[i])

        bad = np.flatnonzero(self.id < 1)
        if bad.size:
            raise CatalogFormatError(path, where(int(bad[0])), "id", int(self.id[bad[0]]), "an id must be 1 or more",
                                     unit=unit)

        lo, hi = VMAG_RANGE
        blo, bhi = BV_RANGE

        def unknown_or(test):
            return lambda a: np.isnan(a) | test(a)

        checks = (
            ("ra_deg", lambda a: np.isfinite(a) & (a >= 0.0) & (a < 360.0), "RA must lie in [0, 360) deg"),
            ("dec_deg", lambda a: np.isfinite(a) & (a >= -90.0) & (a <= 90.0), "Dec must lie in [-90, 90] deg"),
            ("vmag", lambda a: np.isfinite(a) & (a >= lo) & (a <= hi), f"V must be a number in [{lo:g}, {hi:g}]"),
            ("bv", unknown_or(lambda a: (a >= blo) & (a <= bhi)), f"B-V must be blank or in [{blo:g}, {bhi:g}]"),
            ("band_mag", unknown_or(lambda a: (a >= lo) & (a <= hi)),
             f"a band magnitude must be blank or in [{lo:g}, {hi:g}]"),
            ("pm_ra_mas_per_yr", unknown_or(lambda a: np.abs(a) <= PM_MAX_MAS_PER_YR),
             f"proper motion must be blank or within +-{PM_MAX_MAS_PER_YR:g} mas/yr"),
            ("pm_dec_mas_per_yr", unknown_or(lambda a: np.abs(a) <= PM_MAX_MAS_PER_YR),
             f"proper motion must be blank or within +-{PM_MAX_MAS_PER_YR:g} mas/yr"),
            ("parallax_mas", unknown_or(lambda a: np.abs(a) <= PARALLAX_MAX_MAS),
             f"parallax must be blank or within +-{PARALLAX_MAX_MAS:g} mas"),
        )
        for name, ok, reason in checks:
            arr = getattr(self, name)
            bad = np.flatnonzero(~ok(arr))
            if bad.size:
                i = int(bad[0])
                line = None if rows is None else int(rows[i])
                raise CatalogFormatError(path, line, name, float(arr[i]), reason, unit=unit)
        has_ra, has_de = np.isfinite(self.pm_ra_mas_per_yr), np.isfinite(self.pm_dec_mas_per_yr)
        bad = np.flatnonzero(has_ra != has_de)
        if bad.size:
            i = int(bad[0])
            line = None if rows is None else int(rows[i])
            raise CatalogFormatError(path, line, "pm_dec_mas_per_yr" if has_ra[i] else "pm_ra_mas_per_yr", "",
                                     "one proper-motion component is given and the other is blank", unit=unit)
        if unique_ids and self.id.size > 1:
            order = np.argsort(self.id, kind="stable")
            dup = np.flatnonzero(self.id[order][1:] == self.id[order][:-1])
            if dup.size:
                first, again = int(order[dup[0]]), int(order[dup[0] + 1])
                seen = f" (as at {unit} {where(first)})" if rows is not None else ""
                raise CatalogFormatError(path, where(again), "id", int(self.id[again]),
                                         f"repeats another entry's id{seen}", unit=unit)

    def __len__(self):
        return int(self.id.shape[0])

    def columns(self):
        """Dict of column name -> array, in :data:`COLUMNS` order."""
        return {name: getattr(self, name) for name in COLUMNS}

    @property
    def sensor_mag(self):
        """The magnitude a sensor sees each star at: its band magnitude where the catalog was built for a
        camera's band, else V (what exports and images store, brightest first)."""
        return np.where(np.isfinite(self.band_mag), self.band_mag, self.vmag)

    def take(self, index):
        """A new catalog holding the rows ``index`` (int array or bool mask)."""
        cols = {name: arr[index] for name, arr in self.columns().items()}
        return dataclasses.replace(self, **cols)

    def replace(self, **changes):
        """A copy with some columns or metadata replaced."""
        return dataclasses.replace(self, **changes)

    def sorted_by_magnitude(self):
        """Rows ordered brightest first; ties broken by id, so the order is total."""
        return self.take(np.lexsort((self.id, self.vmag)))

    def unit_vectors(self):
        """(n, 3) float64 unit vectors of the positions."""

        return radec_to_unit(self.ra_deg, self.dec_deg)
