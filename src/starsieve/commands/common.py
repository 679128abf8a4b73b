"""What the commands share: the sensor and catalog from arguments, progress bars."""

from __future__ import annotations

import contextlib
import sys

from ..errors import StarsieveError


def sensor_from(args):
    """The :class:`Sensor` the arguments describe."""
    from ..sensor import Sensor, parse_fov

    fx, fy, shape = parse_fov(args.fov)
    return Sensor(fov_x_deg=fx, fov_y_deg=fy, shape=shape, mag_limit=args.mag_limit, min_sep_deg=args.min_sep,
                  stars_per_fov=args.stars_per_fov, min_stars=args.min_stars)


@contextlib.contextmanager
def progress_bar(total, desc):
    """A progress bar on stderr when it is a terminal; otherwise silent."""
    if not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit="", leave=False, file=sys.stderr, dynamic_ncols=True) as bar:
        yield bar.update


def load_catalog_args(args):
    from ..epoch import propagate
    from ..io.readers import load_catalog
    from ..io.readers.csvfile import parse_column_mapping

    cat = load_catalog(args.catalog, columns=parse_column_mapping(args.columns), ra_unit=args.ra_unit)
    return cat, propagate(cat, args.epoch)


def parse_boresight(text):
    try:
        ra, dec = (float(x) for x in text.split(","))
    except ValueError:
        raise StarsieveError(f"boresight = {text!r} is not RA,DEC in degrees (e.g. 123.4,-41.9)") from None
    if not (0 <= ra < 360 and -90 <= dec <= 90):
        raise StarsieveError(f"boresight = {text!r} is outside RA [0, 360), Dec [-90, 90]")
    return ra, dec
