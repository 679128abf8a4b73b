"""Exceptions raised by starsieve.

Every error a user can cause is a :class:`StarsieveError`; the CLI prints its
message without a traceback and exits with status 2.
"""

from __future__ import annotations

__all__ = ["StarsieveError", "CatalogFormatError", "ParameterError"]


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
