"""Night-sky images in: TIFF (8/16-bit, or float), PNG and JPEG, and FITS, read with the libraries made for
them (tifffile, Pillow, astropy), as one channel of pixels, row 0 at the top: 8 and 16-bit images as they are
(uint8, uint16: what the C core's star finder reads without a copy), any other as float64.

Every image is checked before its pixels are used: a regular file, no more than :data:`MAX_PIXELS` pixels
(the header's size, before the pixels are read), at least 16 x 16, one channel or three (RGB, averaged to
one), finite pixels, not a constant. An image that cannot be read (truncated, not the format its name
says) is an error naming the file.
"""

from __future__ import annotations

import importlib.util

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import StarsieveError
from ..io.astropy_warnings import astropy_module
from ..io.readers._text import check_regular_file, sha256_of

__all__ = ["Image", "read_image", "image_files", "IMAGE_SUFFIXES", "MAX_PIXELS"]

MAX_PIXELS = 64 * 1024 * 1024  # 64 megapixels: a star camera's detector is well below it
MIN_SIDE = 16
TIFF = (".tif", ".tiff")
PNG_JPEG = (".png", ".jpg", ".jpeg")
FITS = (".fits", ".fit", ".fts", ".fits.gz", ".fit.gz")
IMAGE_SUFFIXES = TIFF + PNG_JPEG + FITS


@dataclass(frozen=True)
class Image:
    """One image: ``pixels`` (height, width) uint8, uint16 or float64, row 0 at the top; ``saturation`` the
    largest value the file's type can hold (None for float data); ``path`` and ``sha256`` of the file (None
    when it was not asked for)."""
    pixels: np.ndarray
    saturation: float | None
    path: str
    sha256: str | None

    @property
    def width(self):
        return int(self.pixels.shape[1])

    @property
    def height(self):
        return int(self.pixels.shape[0])


def _suffix(path):
    name = path.name.lower()
    for s in sorted(IMAGE_SUFFIXES, key=len, reverse=True):
        if name.endswith(s):
            return s
    return path.suffix.lower()


def _check_size(path, shape):
    """Refuse an image by its header's shape: empty, too small, or more than MAX_PIXELS."""
    if len(shape) not in (2, 3) or (len(shape) == 3 and shape[-1] not in (1, 3, 4) and shape[0] not in (1, 3)):
        raise StarsieveError(f"{path}: holds an array of shape {tuple(shape)}, not one image of one or three "
                             "channels")
    h, w = (shape[1], shape[2]) if len(shape) == 3 and shape[0] in (1, 3) and shape[-1] not in (1, 3, 4) \
        else (shape[0], shape[1])
    if h * w == 0:
        raise StarsieveError(f"{path}: the image is empty ({w} x {h} pixels)")
    if h * w > MAX_PIXELS:
        raise StarsieveError(f"{path}: {w} x {h} pixels ({h * w / 1e6:.0f} megapixels) is more than the "
                             f"{MAX_PIXELS / 2 ** 20:.0f} megapixels an image may have")
    if min(h, w) < MIN_SIDE:
        raise StarsieveError(f"{path}: {w} x {h} pixels is smaller than {MIN_SIDE} x {MIN_SIDE}")


def _saturation(dtype):
    return float(np.iinfo(dtype).max) if np.issubdtype(dtype, np.integer) else None


def _read_tiff(path):
    import tifffile

    with tifffile.TiffFile(path) as tif:
        if not tif.pages:
            raise StarsieveError(f"{path}: a TIFF file without an image")
        page = tif.pages[0]
        # a second full image in one file is a stack, not one exposure: which to take is not ours to guess
        # (pages marked as reduced-resolution copies, a thumbnail, are skipped)
        images = [p for p in tif.pages if not (getattr(p, "subfiletype", 0) & 1)]
        if len(images) > 1:
            shapes = sorted({tuple(p.shape) for p in images})
            raise StarsieveError(f"{path}: holds {len(images)} images ({', '.join('x'.join(map(str, s)) for s in shapes)}"
                                 "); give one image a file")
        _check_size(path, page.shape)
        data = page.asarray()
    return data, _saturation(data.dtype)


def _read_png_jpeg(path):
    from PIL import Image as PILImage

    PILImage.MAX_IMAGE_PIXELS = MAX_PIXELS  # Pillow's own bomb guard, at our bound
    with PILImage.open(path) as im:
        _check_size(path, (im.size[1], im.size[0]))
        im.load()
        if im.mode in ("RGB", "RGBA", "P", "CMYK", "YCbCr", "LA", "PA"):
            im = im.convert("RGB")
        data = np.asarray(im)
    if data.dtype == np.int32:  # Pillow's 16-bit PNG mode I;16 arrives as int32 of 16-bit values
        return data, 65535.0
    return data, _saturation(data.dtype)


def _read_fits(path):
    fits = astropy_module("astropy.io.fits")

    with warnings.catch_warnings(record=True) as caught, fits.open(path, memmap=False) as hdus:
        warnings.simplefilter("always")
        for hdu in hdus:
            naxis = int(hdu.header.get("NAXIS", 0))
            if naxis >= 2 and hdu.header.get("XTENSION", "IMAGE") == "IMAGE":
                shape = tuple(int(hdu.header[f"NAXIS{k}"]) for k in range(naxis, 0, -1))
                _check_size(path, shape)
                if any("truncated" in str(w.message) for w in caught):
                    raise StarsieveError(f"{path}: the FITS file is truncated (shorter than its header says)")
                data = np.asarray(hdu.data)
                bitpix = int(hdu.header["BITPIX"])
                sat = (2.0 ** bitpix - 1.0 if "BZERO" in hdu.header else 2.0 ** (bitpix - 1) - 1.0) \
                    if bitpix > 0 else None
                return data, sat
    raise StarsieveError(f"{path}: no image HDU in this FITS file")


def read_image(path, checksum=True):
    """The image at ``path`` as :class:`Image` (see the module doc for what is refused); ``checksum``: its
    file's sha256 too (what records of it need; a solve does not)."""
    path = check_regular_file(path, "an image file")
    suffix = _suffix(path)
    reader, module, extra = {**dict.fromkeys(TIFF, (_read_tiff, "tifffile", "images")),
                             **dict.fromkeys(PNG_JPEG, (_read_png_jpeg, "PIL", "images")),
                             **dict.fromkeys(FITS, (_read_fits, "astropy", "fits"))}.get(suffix, (None,) * 3)
    if reader is None:
        raise StarsieveError(f"{path}: {suffix or 'no suffix'} is not an image this reads "
                             f"({', '.join(IMAGE_SUFFIXES)})")
    if importlib.util.find_spec(module) is None:
        raise StarsieveError(f"{path}: reading it needs {module}: pip install 'starsieve[{extra}]'")
    try:
        data, saturation = reader(path)
    except StarsieveError:
        raise
    except MemoryError:
        raise StarsieveError(f"{path}: too large to read") from None
    except Exception:  # each library has its own errors for a damaged file; all mean the same here
        kind = "TIFF" if suffix in TIFF else "FITS" if suffix in FITS else "JPEG" if "jp" in suffix else "PNG"
        raise StarsieveError(f"{path}: not a readable {kind} image ({path.stat().st_size} bytes: damaged, cut "
                             f"short, or not {kind} inside)") from None
    if data is None:
        raise StarsieveError(f"{path}: holds no pixels")
    data = np.asarray(data)
    if not np.issubdtype(data.dtype, np.number) or np.issubdtype(data.dtype, np.complexfloating):
        raise StarsieveError(f"{path}: pixels of type {data.dtype} are not intensities")
    if data.ndim == 3:  # channels last (or first): one channel is their mean
        axis = 0 if data.shape[0] in (1, 3) and data.shape[-1] not in (1, 3, 4) else -1
        if data.shape[axis] == 4:  # RGBA: the alpha channel is not light
            data = np.take(data, [0, 1, 2], axis=axis)
        data = data.astype(np.float64).mean(axis=axis)
    elif data.ndim != 2:
        raise StarsieveError(f"{path}: holds an array of shape {data.shape}, not an image")
    if data.dtype == np.int32 and saturation == 65535.0:  # Pillow's 16-bit PNG: 16-bit values in int32
        data = data.astype(np.uint16)
    if data.dtype in (np.uint8, np.uint16):  # as read: every value is a pixel's, no check can fail but one
        pixels = np.ascontiguousarray(data)
    else:
        pixels = np.ascontiguousarray(data, dtype=np.float64)
        bad = ~np.isfinite(pixels)
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise StarsieveError(f"{path}: pixel (x {c}, y {r}) is {pixels[r, c]!r}; {int(bad.sum())} pixels are "
                                 "not finite numbers")
    lo, hi = float(pixels.min()), float(pixels.max())
    if lo == hi:
        raise StarsieveError(f"{path}: every pixel is {lo:g}: an image of a constant holds no stars")
    if not math.isfinite(hi - lo):
        raise StarsieveError(f"{path}: its pixel range {lo:g} .. {hi:g} overflows")
    return Image(pixels, saturation, str(path), sha256_of(path) if checksum else None)


def image_files(items):
    """The image files of ``items`` (files, or directories whose images are taken in name order), checked to
    exist; an empty list is an error."""
    out = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and _suffix(q) in IMAGE_SUFFIXES)
            if not found:
                raise StarsieveError(f"{p}: a directory without images ({', '.join(IMAGE_SUFFIXES)})")
            out.extend(found)
        else:
            out.append(check_regular_file(p, "an image file"))
    if not out:
        raise StarsieveError("no images given")
    return out
