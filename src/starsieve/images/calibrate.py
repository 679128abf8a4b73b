"""A camera calibrated from its own night-sky images (``starsieve calibrate``).

1. Each image's stars are found (sep, up to ``max_stars``) and the image is solved by the built-in matcher
   (the focal length known to ``fov_error``) against the source catalog's stars to V ``solve_mag``.
2. One model is fitted over every solved image: focal length, principal point, radial distortion k1 and
   k2, and each image's attitude, by least squares on the pixel residuals of every source star matched
   (one to one, nearest within ``match_px``, then within 4 median residuals), matched again after each
   fit, ``rounds`` times; 1-sigma uncertainties from the fit's Jacobian and residuals.
3. Brightness: instrument magnitude -2.5 log10(flux) = zero point + V + c (B-V) over the matched stars
   that are not saturated and have a colour, by least squares clipped at 3 sigma.
4. Detection: P(found) = Phi((limit - m) / width) of the band magnitude m = V + c (B-V) of every source
   star on the detector, fitted by maximum likelihood; the centroid noise is the fit's RMS residual per
   axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares, minimize
from scipy.spatial.transform import Rotation
from scipy.special import ndtr

from ..camera import Camera, fields_as_share, photometric_system
from ..camera.match import match, rms_px
from ..camera.model import pinhole_uv, pixels_of
from ..errors import StarsieveError
from ..identify.attitude import boresight_roll
from ..identify.search import search_for_share
from ..identify.solvers import Solver
from .stars import StarFinder, find_in_files

__all__ = ["calibrate", "Calibration"]


@dataclass
class Calibration:
    """The camera (its ``calibration`` holds the fit's uncertainties and records, and the points the report
    draws: per match (image, x, y, residual dx, dy), the photometric points (band magnitude, instrument
    magnitude - V, B-V) and the detection points (band magnitude, found) with the share found per 0.25 mag),
    and the images that did not solve."""
    model: Camera
    unsolved: list


EDGE_PX = 4.0  # stars this near the edge stay out of the fit
BLIND_FOV_DEG = (8.0, 30.0)  # the fields across a calibration with no --fov searches
PP_MAX_SIGMA_PX = 5.0  # a principal point known worse than this (1 sigma) is not fitted: the centre is kept


def _project(p, xyz, R):
    """Pixels (x, y) and in-front of catalog directions at attitude R through the lens p = (f, cx, cy, k1, k2)."""
    u, v, front = pinhole_uv(xyz @ R.T)
    x, y = pixels_of(u, v, *p)
    return x, y, front


def _match(found, px, py, radius):
    """The one gated one-to-one match (:func:`starsieve.camera.match.match`) of found stars to projected ones."""
    mf, ms, _ = match(found.x, found.y, px, py, radius)
    return mf, ms


def _fit(solved, R0, near, xyz, p_cam, rot, terms, w, h, match_px, rounds, fit_pp=True):
    """The joint least-squares fit: (camera parameters, rotation vectors, matches, sigmas, residual variance,
    the rotations function); ``fit_pp`` False keeps the principal point where ``p_cam`` has it."""
    n_img = len(solved)
    n_lens = 3 if fit_pp else 1
    fit_k = [t in terms for t in ("k1", "k2")]
    p_cam = np.array(p_cam, float)
    rot = np.array(rot, float)

    def rotations(rv):
        return [Rotation.from_rotvec(rv[i]).as_matrix() @ R0[i] for i in range(n_img)]

    def unpack(q):
        p = p_cam.copy()
        p[:n_lens] = q[:n_lens]
        k = n_lens
        for j, on in enumerate(fit_k):
            if on:
                p[3 + j] = q[k]
                k += 1
        return p, q[k:].reshape(n_img, 3)

    for _ in range(rounds):
        Rs = rotations(rot)
        matches = []
        for i, (im, st) in enumerate(solved):
            px, py, front = _project(p_cam, xyz[near[i]], Rs[i])
            # a star whose light the edge cuts has its centroid pulled in: it would read as less distortion
            on = front & (np.abs(px) <= w / 2 - EDGE_PX) & (np.abs(py) <= h / 2 - EDGE_PX)
            mf, ms = _match(st, px[on], py[on], match_px)
            matches.append((mf, near[i][on][ms]))
        obs = [(solved[i][1].x[mf], solved[i][1].y[mf], xyz[ms]) for i, (mf, ms) in enumerate(matches)]

        def residuals(q):
            p, rv = unpack(q)
            Rs = rotations(rv)
            out = []
            for i, (ox, oy, v) in enumerate(obs):
                px, py, _ = _project(p, v, Rs[i])
                out += [px - ox, py - oy]
            return np.concatenate(out)

        q0 = np.concatenate([p_cam[:n_lens], p_cam[3:][fit_k], rot.ravel()])
        res = least_squares(residuals, q0, x_scale="jac", method="lm")
        p_cam, rot = unpack(res.x)
    m, n = res.fun.size, res.x.size
    s2 = float(res.fun @ res.fun) / max(m - n, 1)
    cov = np.linalg.pinv(res.jac.T @ res.jac) * s2
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    names = ["focal_px", "cx_px", "cy_px"][:n_lens] + [t for t, on in zip(("k1", "k2"), fit_k) if on]
    sigma = {"cx_px": 0.0, "cy_px": 0.0, **dict(zip(names, sd[:len(names)].tolist()))}
    return p_cam, rot, matches, sigma, s2, rotations


def calibrate(paths, source, fov_deg, fov_error=0.05, solve_mag=6.5, max_stars=300, match_px=2.0, rounds=3,
              terms=("k1",), progress=None):
    """A :class:`Calibration` of the camera of the images at ``paths`` against ``source`` (a Catalog at the
    images' epoch, with B-V where known). ``fov_deg``: the field across the width, known to ``fov_error``; None:
    not known, every field of BLIND_FOV_DEG searched."""
    if fov_deg is None:  # the range as a field known to a share of itself
        lo, hi = BLIND_FOV_DEG
        fov_deg, fov_error = fields_as_share(lo, hi)
    finder = StarFinder(max_stars=max_stars)
    images, found = find_in_files(paths, finder, progress, psf=True)
    w, h = images[0].width, images[0].height
    cam = Camera.of_field(fov_deg, width_px=w, height_px=h)
    plan = search_for_share(cam, fov_error)  # the fields fov_deg (1 +- fov_error), by pairs or by shape
    f_search = plan.camera.focal_px
    bright = source.take(np.flatnonzero(np.asarray(source.vmag) <= solve_mag))
    if len(bright) < 4:
        raise StarsieveError(f"the source holds {len(bright)} stars to V {solve_mag:g}: too few to solve with")
    solver = Solver(bright, plan.camera, engine="c", **plan.options)
    R0, f0, solved, unsolved = [], [], [], []
    for im, st in zip(images, found):
        n = min(len(st), 50)
        r = solver.solve(st.x[:n], st.y[:n], st.mag[:n])
        if r["solved"]:
            R0.append(np.asarray(r["R"]))
            f0.append(r.get("focal_px", f_search))
            solved.append((im, st))
        else:
            unsolved.append({"image": Path(im.path).name, "reason": r["reason"]})
    if not solved:
        raise StarsieveError(f"none of the {len(images)} images solved at a field of {fov_deg:g} deg +- "
                             f"{100 * fov_error:g}%: give the field better, or images with more stars")
    xyz = source.unit_vectors()
    vmag, bv = np.asarray(source.vmag, float), np.asarray(source.bv, float)
    reach = cam.replace(focal_px=float(np.min(f0))).radius_deg  # the widest field the solves found
    cos_r = math.cos(math.radians(min(reach * 1.05 + 0.2, 89.0)))
    near = [np.flatnonzero(xyz @ R[2] >= cos_r) for R in R0]
    n_img = len(solved)
    # the pinhole first (its RMS is the "before"), then with the distortion terms from where it ended
    pin = _fit(solved, R0, near, xyz, np.array([float(np.median(f0)), 0.0, 0.0, 0.0, 0.0]), np.zeros((n_img, 3)),
               (), w, h, match_px, rounds)
    p_cam, rot, matches, sigma, s2, rotations = _fit(solved, R0, near, xyz, pin[0], pin[1], terms, w, h, match_px,
                                                     rounds) if terms else pin
    pp_note = None
    if max(sigma["cx_px"], sigma["cy_px"]) > PP_MAX_SIGMA_PX:  # the images do not constrain it: the centre
        pp_note = (f"the principal point ({p_cam[1]:+.1f} +- {sigma['cx_px']:.1f}, {p_cam[2]:+.1f} +- "
                   f"{sigma['cy_px']:.1f}) px is not constrained by {n_img} image{'s' if n_img > 1 else ''} (an "
                   f"uncertainty above {PP_MAX_SIGMA_PX:g} px): kept at the image centre; calibrate with more images, "
                   "the stars spread over the field")
        start = np.array([pin[0][0], 0.0, 0.0, 0.0, 0.0])
        pin = _fit(solved, R0, near, xyz, start, np.zeros((n_img, 3)), (), w, h, match_px, rounds, fit_pp=False)
        p_cam, rot, matches, sigma, s2, rotations = _fit(solved, R0, near, xyz, pin[0], pin[1], terms, w, h, match_px,
                                                         rounds, fit_pp=False) if terms else pin
    rms_pinhole = math.sqrt(pin[4])
    Rs = rotations(rot)
    # residuals by image and the per-image records
    res_img, res_x, res_y, res_dx, res_dy, per_image = [], [], [], [], [], []
    for i, ((im, st), (mf, ms)) in enumerate(zip(solved, matches)):
        px, py, _ = _project(p_cam, xyz[ms], Rs[i])
        dx, dy = st.x[mf] - px, st.y[mf] - py
        res_img += [i] * mf.size
        res_x += st.x[mf].tolist()
        res_y += st.y[mf].tolist()
        res_dx += dx.tolist()
        res_dy += dy.tolist()
        ra, dec, roll = (float(v) for v in boresight_roll(Rs[i]))
        per_image.append({"image": Path(im.path).name, "sha256": im.sha256, "ra_deg": round(ra, 6),
                          "dec_deg": round(dec, 6), "roll_deg": round(roll, 6), "matches": int(mf.size),
                          "rms_px": round(rms_px(dx, dy), 4)})
    noise = math.sqrt(s2)
    fit_record = {"terms": list(terms), "rms_pinhole_px": round(rms_pinhole, 4), "rms_px": round(noise, 4),
                  "matches": int(sum(mf.size for mf, _ in matches)), "images": n_img, "unsolved": unsolved,
                  "principal_point_fitted": pp_note is None}
    if pp_note:
        fit_record["principal_point_note"] = pp_note
    # brightness: instrument magnitude - V = zero point + c (B-V)
    inst, v_m, bv_m = [], [], []
    for (im, st), (mf, ms) in zip(solved, matches):
        ok = ~st.saturated[mf] & (st.flux[mf] > 0)
        inst += (-2.5 * np.log10(st.flux[mf][ok])).tolist()
        v_m += vmag[ms][ok].tolist()
        bv_m += bv[ms][ok].tolist()
    inst, v_m, bv_m = np.array(inst), np.array(v_m), np.array(bv_m)
    has = np.isfinite(bv_m)
    if has.sum() < 5:
        raise StarsieveError(f"only {int(has.sum())} matched stars have a B-V: too few to fit the band")
    keep = has.copy()
    for _ in range(4):
        A = np.column_stack([np.ones(keep.sum()), bv_m[keep]])
        coef, *_ = np.linalg.lstsq(A, inst[keep] - v_m[keep], rcond=None)
        r = inst - v_m - (coef[0] + coef[1] * np.where(has, bv_m, 0.0))
        sig = float(np.std(r[keep]))
        keep = has & (np.abs(r) <= 3.0 * max(sig, 1e-3))
    A = np.column_stack([np.ones(keep.sum()), bv_m[keep]])
    r = inst[keep] - v_m[keep] - A @ coef
    pc = np.linalg.pinv(A.T @ A) * float(r @ r) / max(keep.sum() - 2, 1)
    zp, c = float(coef[0]), float(coef[1])
    mean_bv = float(np.nanmean(bv[np.isfinite(bv)])) if np.isfinite(bv).any() else 0.0
    band = {"sigma_zero_point": round(float(math.sqrt(pc[0, 0])), 5),
            "sigma_color_term": round(float(math.sqrt(pc[1, 1])), 5),
            "rms_mag": round(float(np.sqrt(np.mean(r ** 2))), 4), "stars": int(keep.sum()),
            "stars_clipped": int(has.sum() - keep.sum()), "stars_without_color": int((~has).sum())}
    # detection: every source star on the detector, found or not, by its band magnitude
    det_m, det_found = [], []
    for i, ((im, st), (mf, ms)) in enumerate(zip(solved, matches)):
        px, py, front = _project(p_cam, xyz[near[i]], Rs[i])
        on = front & (np.abs(px) <= w / 2 - 3) & (np.abs(py) <= h / 2 - 3)
        ids = near[i][on]
        det_m += (vmag[ids] + c * np.where(np.isfinite(bv[ids]), bv[ids], mean_bv)).tolist()
        det_found += np.isin(ids, ms).tolist()
    det_m, det_found = np.array(det_m), np.array(det_found, bool)

    def nll(t):
        lim, width = t[0], t[1]
        pr = np.clip(ndtr((lim - det_m) / width), 1e-9, 1 - 1e-9)
        return -float(np.sum(np.where(det_found, np.log(pr), np.log1p(-pr))))

    # bounded: where the camera finds (nearly) every star the catalog has, the likelihood only grows with the
    # limit, and the limit is known only to lie past the catalog's faintest stars
    lo, hi = float(det_m.min()) - 1.0, float(det_m.max()) + 1.0
    start = float(np.clip(np.percentile(det_m[det_found], 90), lo, hi)) if det_found.any() else float(np.median(det_m))
    fit = minimize(nll, [start, 0.3], method="Nelder-Mead", bounds=[(lo, hi), (0.02, 2.0)],
                   options={"xatol": 1e-4, "fatol": 1e-6})
    limit, width = float(fit.x[0]), float(fit.x[1])
    catalog_depth = float(np.max(det_m))
    if limit > catalog_depth - 2.0 * width:
        limit = min(limit, catalog_depth)
        band["detection_limit_note"] = (f"the camera finds nearly every star to the catalog's depth (band "
                                        f"{catalog_depth:.2f}): its limit is at least that; calibrate against a "
                                        "deeper catalog to measure it")
    r3 = (lambda a, d=3: [round(float(v), d) for v in a])
    residuals = {"image": res_img, "x": r3(res_x, 2), "y": r3(res_y, 2), "dx": r3(res_dx, 4), "dy": r3(res_dy, 4)}
    photometry = {"band_mag": r3(v_m + c * np.where(has, bv_m, mean_bv)), "inst_minus_v": r3(inst - v_m),
                  "bv": [round(float(v), 3) if np.isfinite(v) else None for v in bv_m]}
    edges = np.arange(np.floor(det_m.min() * 4) / 4, np.ceil(det_m.max() * 4) / 4 + 0.25, 0.25)
    which = np.digitize(det_m, edges) - 1
    share = [round(float(det_found[which == k].mean()), 4) if np.any(which == k) else None
             for k in range(edges.size - 1)]
    detection = {"band_mag": r3(det_m), "found": [bool(v) for v in det_found], "bin_mag": r3(edges[:-1], 2),
                 "bin_share": share}
    catalog = {"source": str(getattr(source, "source", "")), "sha256": str(getattr(source, "source_sha256", "")),
               "stars": len(source)}
    psfs = [im.psf_sigma_px for im, _ in solved if im.psf_sigma_px is not None]
    psf = round(float(np.median(psfs)), 4) if psfs else None  # the median star width of the solved images
    model = Camera(w, h, float(p_cam[0]), float(p_cam[1]), float(p_cam[2]), float(p_cam[3]), float(p_cam[4]), zp, c,
                   photometric_system(source), round(mean_bv, 4), limit, width, noise, psf_sigma_px=psf,
                   calibration={"sigma": sigma, "band": band, "fit": fit_record, "images": per_image,
                                "catalog": catalog, "points": {"residuals": residuals, "photometry": photometry,
                                                               "detection": detection}})
    return Calibration(model, unsolved)
