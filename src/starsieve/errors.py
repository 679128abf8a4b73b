"""Exceptions raised by starsieve.

Every error a user can cause is a :class:`StarsieveError`; the CLI prints its
message without a traceback and exits with status 2.
"""

from __future__ import annotations

import math
from numbers import Real

__all__ = ["StarsieveError", "CatalogFormatError", "ParameterError", "check_fields"]


class StarsieveError(ValueError):
    """Base class of every error starsieve raises on bad input."""


class ParameterError(StarsieveError):
    """A parameter (sensor, run option) is out of its valid range."""


class CatalogFormatError(StarsieveError):
    """A catalog file holds a value that cannot be read.

    Attributes name where: ``path``, ``line`` (1-based line, or row of a
    columnar file as ``unit`` says; None for the whole file), ``field`` and
    the offending ``value``.
    """

    def __init__(self, path, line, field, value, reason, unit="line"):
        self.path = str(path)
        self.line = line
        self.field = field
        self.value = value
        self.reason = reason
        where = f"{self.path}, {unit} {line}" if line is not None else self.path
        if field == "header":
            super().__init__(f"{where} (header): {reason}")
        elif field == "file":
            super().__init__(f"{where}: {reason}")
        else:
            super().__init__(f"{where}: field {field} is {value!r}: {reason}")


def check_fields(obj, ranges):
    """Raise :class:`ParameterError` for the first field of ``obj`` (a settings dataclass) that is not a finite
    number within its range: ``ranges`` holds (name, lo, hi), both ends allowed."""
    for name, lo, hi in ranges:
        v = getattr(obj, name)
        if isinstance(v, bool) or not (isinstance(v, Real) and math.isfinite(v) and lo <= v <= hi):
            raise ParameterError(f"{name} = {v!r} is out of range [{lo:g}, {hi:g}]")
