"""The one grammar of a number a user writes (an option's value, a field of an option such as ``--fov 15x12``):
ASCII digits, an optional sign, point and exponent, nothing around them. Python's own ``float`` takes more
(``'٥'``, ``' 5 '``, ``'1_0'``, ``'inf'``), which a command line never means."""

from __future__ import annotations

import math
import re

__all__ = ["parse_float", "parse_int", "NotANumber"]

_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INT = re.compile(r"[+-]?[0-9]+")
_NAMES = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)


class NotANumber(ValueError):
    """``text`` is not a number of the grammar; ``str()`` says how (not a number, not finite, not an integer)."""


def parse_float(text):
    """``text`` as a finite float, written as the module doc says; :class:`NotANumber` otherwise."""
    s = str(text)
    if _NAMES.fullmatch(s):
        raise NotANumber(f"{s!r} is not a finite number")
    if not _FLOAT.fullmatch(s):
        raise NotANumber(f"{s!r} is not a number")
    x = float(s)
    if not math.isfinite(x):  # 1e999
        raise NotANumber(f"{s!r} is not a finite number")
    return x


def parse_int(text):
    """``text`` as an integer, ASCII digits with an optional sign; :class:`NotANumber` otherwise."""
    s = str(text)
    if not _INT.fullmatch(s):
        raise NotANumber(f"{s!r} is not an integer")
    return int(s)
