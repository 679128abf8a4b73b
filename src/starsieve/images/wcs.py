"""A solved image's world coordinate system as a FITS header: gnomonic (TAN), with SIP polynomials for the lens.

The camera model (:mod:`starsieve.camera.model`) and FITS WCS say the same thing in two languages. A raw
pixel's offset from the principal point goes through the lens to the pinhole (:meth:`Camera.to_pinhole
<starsieve.camera.Camera.to_pinhole>`), the pinhole's pixels over the focal length are the standard
coordinates of the tangent plane at the principal axis, and the attitude turns those to the sky. In FITS:
CRPIX is the principal point (1-based, FITS pixel 1 the centre of the first column), CRVAL the principal
axis's RA and Dec, CD the attitude's turn of the detector's axes onto east and north over the focal length,
and SIP's A and B polynomials the lens (raw offset -> pinhole offset), AP and BP its inverse. The forward
lens (pinhole -> raw) is a polynomial, so AP and BP are fitted to a few 1e-9 px; A and B, the undistortion,
are fitted to the order whose largest error over the detector is under :data:`SIP_TOLERANCE_PX`.

Written as astrometry.net writes its ``.wcs`` files: a FITS file of one header and no data, which
``astropy.wcs.WCS(astropy.io.fits.getheader(path))`` reads (``all_pix2world`` applies the SIP terms).
"""

from __future__ import annotations

import io
import math

import numpy as np

from ..errors import StarsieveError

__all__ = ["SIP_TOLERANCE_PX", "wcs_header", "wcs_file_bytes"]

#: The largest error of the SIP polynomials over the detector, pixels (0.4 mas at the real camera's 40"/px).
SIP_TOLERANCE_PX = 1e-5
_ORDERS = range(3, 10)  # SIP's orders, tried in turn (9 is the most SIP readers take)


def _terms(order):
    return [(p, t - p) for t in range(2, order + 1) for p in range(t, -1, -1)]


def _fit(u, v, du, scale, order):
    """SIP coefficients {(p, q): c} of the polynomial ``du`` ~ sum c u^p v^q (2 <= p + q <= order), fitted in
    units of ``scale`` pixels (for conditioning), and its largest error."""
    terms = _terms(order)
    a = np.stack([(u / scale) ** p * (v / scale) ** q for p, q in terms], axis=1)
    c, *_ = np.linalg.lstsq(a, du / scale, rcond=None)
    worst = float(np.max(np.abs(a @ c - du / scale))) * scale
    return {pq: float(k) / scale ** (sum(pq) - 1) for pq, k in zip(terms, c)}, worst


def _sip(u, v, du, dv, scale):
    """(order, A, B, error): the lowest order whose polynomials map (u, v) to (du, dv) within tolerance."""
    for order in _ORDERS:
        a, ea = _fit(u, v, du, scale, order)
        b, eb = _fit(u, v, dv, scale, order)
        if max(ea, eb) <= SIP_TOLERANCE_PX:
            return order, a, b, max(ea, eb)
    raise StarsieveError(f"the lens is not a polynomial of order {_ORDERS[-1]} over the detector to "
                         f"{SIP_TOLERANCE_PX:g} px (its SIP error is {max(ea, eb):.2g} px)")


def _grid(camera, n=41):
    """Raw pixels (frame convention) over the detector and one pixel past its edges."""
    hx, hy = camera.width_px / 2.0 + 1.0, camera.height_px / 2.0 + 1.0
    gx, gy = np.meshgrid(np.linspace(-hx, hx, n), np.linspace(-hy, hy, n))
    return gx.ravel(), gy.ravel()


def wcs_header(camera, R, focal_px=None, cards=()):
    """The astropy FITS header of an image of ``camera`` (a :class:`~starsieve.camera.Camera`: the detector,
    its principal point and lens) at attitude ``R`` (ICRS to camera), the focal length ``focal_px`` (the
    solve's; None: the camera's) turning the pinhole to the sky. ``cards``: (keyword, value[, comment]) added
    after the WCS (each keyword at most 8 characters; HISTORY and COMMENT may repeat)."""
    from astropy.io import fits

    R = np.asarray(R, float).reshape(3, 3)
    f = float(camera.focal_px if focal_px is None else focal_px)
    if not (math.isfinite(f) and f > 0):
        raise StarsieveError(f"focal_px = {focal_px!r} is not a focal length")
    x_ax, y_ax, z_ax = R  # the detector's x (right), y (down) and principal axes in ICRS
    ra0 = math.atan2(z_ax[1], z_ax[0])
    east = np.array([-math.sin(ra0), math.cos(ra0), 0.0])
    north = np.cross(z_ax, east)
    m = np.array([[x_ax @ east, x_ax @ north], [y_ax @ east, y_ax @ north]])  # (u, v) / f = m (xi, eta)
    cd = math.degrees(1.0) / f * m.T
    h = fits.Header()
    lens = bool(camera.k1 or camera.k2)
    h["WCSAXES"] = (2, "the sky")
    h["CTYPE1"] = ("RA---TAN-SIP" if lens else "RA---TAN", "gnomonic" + (", SIP lens" if lens else ""))
    h["CTYPE2"] = ("DEC--TAN-SIP" if lens else "DEC--TAN", "gnomonic" + (", SIP lens" if lens else ""))
    h["CUNIT1"], h["CUNIT2"] = ("deg", "degrees"), ("deg", "degrees")
    h["RADESYS"] = ("ICRS", "the catalog's frame")
    # the principal point: frame pixel 0 is the detector's centre, FITS pixel 1 the first column's
    h["CRPIX1"] = (camera.cx_px + (camera.width_px + 1) / 2.0, "the principal point, column")
    h["CRPIX2"] = (camera.cy_px + (camera.height_px + 1) / 2.0, "the principal point, row")
    h["CRVAL1"] = (math.degrees(ra0) % 360.0, "the principal axis, RA deg")
    h["CRVAL2"] = (math.degrees(math.asin(max(-1.0, min(1.0, z_ax[2])))), "the principal axis, Dec deg")
    h["LONPOLE"] = (180.0, "the native pole's longitude (TAN's default)")
    for i in range(2):
        for j in range(2):
            h[f"CD{i + 1}_{j + 1}"] = (float(cd[i, j]), "deg per pixel")
    h["IMAGEW"] = (camera.width_px, "the image's width, px")
    h["IMAGEH"] = (camera.height_px, "the image's height, px")
    if lens:
        x, y = _grid(camera)
        u, v = x - camera.cx_px, y - camera.cy_px  # raw offsets from CRPIX
        pu, pv = camera.to_pinhole(x, y)  # the pinhole's offsets, at the camera's focal length
        order, a, b, err = _sip(u, v, pu - u, pv - v, camera.focal_px)
        iorder, ap, bp, ierr = _sip(pu, pv, u - pu, v - pv, camera.focal_px)
        for key, o, coeffs in (("A", order, a), ("B", order, b), ("AP", iorder, ap), ("BP", iorder, bp)):
            h[f"{key}_ORDER"] = (o, "SIP " + ("inverse " if "P" in key else "") + "polynomial order")
            for (p, q), c in coeffs.items():
                h[f"{key}_{p}_{q}"] = c
        h["COMMENT"] = (f"SIP: the lens k1 {camera.k1:+.6g}, k2 {camera.k2:+.6g} about the principal point, to "
                        f"{max(err, ierr):.1e} px over the detector")
    for key, value, *comment in cards:
        if key == "HISTORY":
            h.add_history(value)
        elif key == "COMMENT":
            h.add_comment(value)
        else:
            h[key] = (value, *comment)
    return h


def wcs_file_bytes(header):
    """A FITS file of ``header`` alone (a primary HDU without data): what astrometry.net writes as ``.wcs``."""
    from astropy.io import fits

    buf = io.BytesIO()
    fits.PrimaryHDU(header=header).writeto(buf)
    return buf.getvalue()
