"""What the commands share: argument types that refuse bad values, the sensor and catalog from
arguments, optional dependencies checked up front, and progress on a terminal."""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time

from ..errors import StarsieveError
from ..numbers import NotANumber, parse_float, parse_int

# The argument types are imported by the CLI before it knows its command: what only some commands use (the
# catalog readers, pyerfa, the screening's rules) is imported by the function that uses it.

__all__ = ["counted", "sensor_from", "load_catalog_args", "catalog_inputs", "parse_boresight", "Progress", "require", "seed_type",
           "positive_int", "int_in", "float_in"]

MAX_SEED = 2 ** 63 - 1
DEFAULT_FOV = "15x15"  # the screening paper's sensor


def _int(text):
    try:
        return parse_int(text)
    except NotANumber as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _float(text):
    try:
        return parse_float(text)
    except NotANumber as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def int_in(lo, hi):
    """argparse type: an integer in [lo, hi]."""

    def parse(text):
        v = _int(text)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{text} is out of range [{lo}, {hi}]")
        return v
    parse.__name__ = "integer"
    return parse


def float_in(lo, hi, lo_open=False):
    """argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""

    def parse(text):
        v = _float(text)
        if not ((lo < v) if lo_open else (lo <= v)) or v > hi:
            raise argparse.ArgumentTypeError(f"{text} is out of range {'(' if lo_open else '['}{lo:g}, {hi:g}]")
        return v
    parse.__name__ = "number"
    return parse


seed_type = int_in(0, MAX_SEED)
positive_int = int_in(1, 10**9)


def sensor_from(args, rule=None):
    """The :class:`Sensor` the arguments describe; its close-pair distance ``--min-sep``, else the detector's
    (:func:`~starsieve.screening.close_pair_rule.close_pair_rule` of ``--width``, or of ``rule``'s camera
    keywords), and the rule's record in ``args.close_pair_rule``."""
    from ..screening.close_pair_rule import DETECTOR_WIDTH_PX, close_pair_rule
    from ..sensor import Sensor, parse_fov

    fx, fy, shape = parse_fov(args.fov or DEFAULT_FOV)
    try:
        rule = close_pair_rule(fx, fy, args.min_sep, **(rule or {"width_px": getattr(args, "width", None)}))
    except StarsieveError as exc:  # the detector the flags give: named by its flag
        width = getattr(args, "width", None) or DETECTOR_WIDTH_PX
        raise StarsieveError(f"--width {width} across a {fx:g} deg field: {exc}") from None
    args.close_pair_rule = rule
    return Sensor(fov_x_deg=fx, fov_y_deg=fy, shape=shape, mag_limit=args.mag_limit, min_sep_deg=rule["min_sep_deg"],
                  stars_per_fov=args.stars_per_fov, min_stars=args.min_stars)


def counted(n, noun, plural=None):
    """'1 star', '2 stars': a count and its noun, in the number it takes."""
    return f"{n} {noun if n == 1 else plural or noun + 's'}"


def require(module, extra, what):
    """Fail before any work when an optional library is missing."""
    if importlib.util.find_spec(module) is None:
        raise StarsieveError(f"{what} needs {module}: pip install 'starsieve[{extra}]'")


class Progress:
    """``progress(done, total, stage)``: a bar per stage on a terminal's stderr; elsewhere (a log, a pipe, CI)
    a line when a stage has run LOG_AFTER_S seconds and then every LOG_EVERY_S, so a long run is never
    silent, and nothing for the short ones.

    A new stage (or a new total) closes the bar before it, so a multi-round
    build never runs a bar past its total.
    """

    LOG_AFTER_S, LOG_EVERY_S = 10.0, 60.0

    def __init__(self, enabled=None, clock=time.monotonic, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.bar, self.key = None, None
        self.clock, self.done, self.start, self.next_log = clock, 0, None, None

    def __call__(self, done, total, stage):
        if not self.enabled:
            return self._log(done, total, stage)
        if self.key != (stage, total):
            self.close()
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=stage, unit="", leave=False, file=self.stream, dynamic_ncols=True)
            self.key = (stage, total)
        self.bar.update(min(done, self.bar.total - self.bar.n))

    def _log(self, done, total, stage):
        now = self.clock()
        if self.key != (stage, total):
            self.key, self.done, self.start, self.next_log = (stage, total), 0, now, now + self.LOG_AFTER_S
        self.done = min(self.done + done, total)
        if now >= self.next_log:
            print(f"starsieve: {stage}: {self.done} of {total} after {now - self.start:.0f} s", file=self.stream,
                  flush=True)
            self.next_log = now + self.LOG_EVERY_S
        if self.done >= total:  # the stage is over: the same stage again (the next round's) starts anew
            self.key = None

    def close(self):
        if self.bar is not None:
            self.bar.close()
        self.bar, self.key = None, None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def catalog_inputs(spec):
    """The files a ``--catalog`` spec reads ([] for the embedded catalog): inputs of the command, which no
    output of it may be."""
    from ..io.readers import catalog_file

    path = catalog_file(spec)
    return [] if path is None else [path]


def source_inputs(build_dir):
    """The source catalog file a build directory's record names (read again by simulate), if it can be told;
    a build that cannot be opened says so when it is opened."""
    from ..io.rundir import open_run

    try:
        spec = open_run(build_dir, "build").report.get("parameters", {}).get("catalog")
        return catalog_inputs(None if spec == "embedded" else spec)
    except StarsieveError:
        return []


def load_catalog_args(args):
    """(catalog as read, catalog at ``--epoch``) from the catalog arguments."""
    from ..epoch import check_epoch, propagate
    from ..io.readers import load_catalog
    from ..io.readers.csvfile import parse_column_mapping

    epoch = check_epoch(args.epoch, "--epoch")
    source_epoch = None if args.source_epoch is None else check_epoch(args.source_epoch, "--source-epoch")
    cat = load_catalog(args.catalog, columns=parse_column_mapping(args.columns), ra_unit=args.ra_unit,
                       epoch_yr=source_epoch)
    return cat, propagate(cat, epoch)


def parse_boresight(text):
    try:
        ra, dec = (parse_float(x) for x in text.split(","))
    except ValueError:
        raise StarsieveError(f"--boresight = {text!r} is not RA,DEC in degrees (e.g. 123.4,-41.9)") from None
    if not (0 <= ra < 360 and -90 <= dec <= 90):
        raise StarsieveError(f"--boresight = {text!r} is outside RA [0, 360), Dec [-90, 90]")
    return ra, dec
