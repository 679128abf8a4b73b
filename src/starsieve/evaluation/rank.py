"""Catalogs ranked by what they identify: every selection method and the solver's own catalog, solved
by every solver on the same simulated frames, then the same over sweeps of the sensor's conditions.

The frames come from the full source catalog (:mod:`.simulate`); the
"solver's own" catalog is the source cut at the detection limit, as a user of
tetra3rs would build its database. Each row: availability, false
identifications, attitude errors, solve time (mean, median, p95), database
bytes, catalog size, and the frames that were not available with the
catalog stars each held.
"""

from __future__ import annotations

import dataclasses

from ..identify.score import score
from ..identify.simulate import simulate_frames
from ..identify.matcher import MATCHER_DEFAULTS
from ..identify.solvers import Solver
from ..images.render import render_frames
from ..images.stars import StarFinder
from ..images.truth import frames_with_truth
from ..screening.methods import select
from ..screening.steps import magnitude_limit
from ..seeding import rngs_for
from ..sky.geometry import random_boresights
from .compare import base_catalog

__all__ = ["rank_catalogs", "SWEEPS", "OWN"]

OWN = "solver's own"
SWEEPS = {
    "centroid_noise_px": (0.0, 0.3, 0.6, 1.0, 1.5),
    "false_stars": (0.0, 2.0, 5.0, 10.0),
    "detect_offset_mag": (-0.4, 0.0, 0.4, 0.8),  # detection limit = mag limit + this
    "focal_error": (0.0, 0.002, 0.005, 0.01),
}


def _catalogs(source, sensor, methods, samples, seed, camera, isolation_arcmin=None, isolation_mag=None):
    base = base_catalog(source, sensor, isolation_arcmin=isolation_arcmin, isolation_mag=isolation_mag)
    ra, dec = random_boresights(rngs_for(seed)[0], int(samples))
    out = [(m, m, select(m, base, sensor, ra, dec, source=source).catalog) for m in methods]
    own = magnitude_limit(source, camera.detection_limit_mag).catalog
    out.append((f"{OWN} (V <= {camera.detection_limit_mag:g})", None, own))
    return out


def _solve(catalog, camera, solver, frames, progress, solver_options=None):
    # the built-in matcher is told the frames' noise (one rung), as the sweeps need to show each noise's own
    opts = {"centroid_noise_px": max(camera.centroid_noise_px, 0.1), "noise_steps": 1} if solver == "builtin" \
        else {}
    opts.update((solver_options or {}).get(solver, {}))
    s = Solver(catalog, camera, solver, **opts)
    res = s.solve_frames(frames, progress)
    return s, score(frames, res, catalog.id)


def rank_catalogs(source, sensor, camera, detection, methods=("magnitude", "mc", "lattice", "greedy-cover"),
                  solvers=("builtin", "tetra3rs"), frames=10_000, seed=0, samples=100_000, sweeps=True,
                  sweep_frames=1000, sweep_catalogs=("mc", OWN), progress=None, keep_failures=100,
                  isolation_arcmin=None, isolation_mag=None, solver_options=None, extra_catalogs=(),
                  image_model=None):
    """The ranking as a JSON-ready dict (see module doc); ``camera``: the camera the frames are taken with and
    solved with (its detection limit and noise); ``detection``: what the frames add (false stars, blends);
    ``extra_catalogs`` are (label, catalog) ranked too. With ``image_model`` (:class:`~starsieve.images.render.ImageModel`) the frames are images rendered from the
    source and their stars found (:mod:`starsieve.images`): pixels to attitude; the built-in matcher is then
    told nothing of the noise, and no sweep runs."""
    cats = _catalogs(source, sensor, methods, samples, seed, camera, isolation_arcmin, isolation_mag)
    cats[-1:-1] = [(label, "build", cat) for label, cat in extra_catalogs]
    if image_model is not None:
        fr = _image_frames(source, camera, image_model, frames, seed, progress)
        solver_options = {**(solver_options or {}),
                          "builtin": {"noise_steps": 3, **(solver_options or {}).get("builtin", {})}}
        camera = camera.replace(centroid_noise_px=MATCHER_DEFAULTS["centroid_noise_px"])  # the solver's ladder start
        sweeps = False
    else:
        fr = simulate_frames(source, camera, detection, frames, seed)
    rows = []
    for label, method, cat in cats:
        for solver in solvers:
            s, sc = _solve(cat, camera, solver, fr, progress, solver_options)
            rows.append({"catalog": label, "method": method, "stars": len(cat), "solver": solver,
                         "database_bytes": s.database_bytes, "database_seconds": round(s.build_seconds, 3),
                         **{k: v for k, v in sc.items() if k != "not_available"},
                         "not_available": sc["not_available"][:keep_failures]})
    out = {"parameters": {"frames": int(frames), "seed": int(seed), "samples": int(samples),
                          "methods": list(methods), "solvers": list(solvers), "camera": camera.record(),
                          "isolation_arcmin": isolation_arcmin, "isolation_mag": isolation_mag,
                          "extra_catalogs": [label for label, _ in extra_catalogs],
                          "solver_options": solver_options or {},
                          "detection": dataclasses.asdict(detection),
                          "truth_stars": fr.provenance.get("truth_stars", len(source)),
                          **({"images": image_model.record()} if image_model is not None else {})},
           "rows": rows}
    if sweeps:
        swept = [c for c in cats if c[1] in sweep_catalogs or c[1] == "build" or
                 (OWN in sweep_catalogs and c[1] is None)]
        out["sweeps"] = _sweeps(source, sensor, camera, detection, swept, solvers, sweep_frames, seed, progress,
                                solver_options)
    return out


def _image_frames(source, camera, model, n, seed, progress):
    """Frames of the stars found in ``n`` images rendered from the source, with their truth."""
    finder, found, truths = StarFinder(), [], []
    for fr in render_frames(source, camera, model, n, seed, progress):
        found.append(finder.find(fr.pixels))
        truths.append(fr)
    return frames_with_truth(found, truths, camera)


def _sweeps(source, sensor, camera, detection, cats, solvers, n, seed, progress, solver_options):
    """Each sweep varies one condition of the frames: the camera's centroid noise or detection limit, the false
    stars, or the focal length the frames are taken at (solved at the nominal one)."""
    out = {}
    for name, values in SWEEPS.items():
        rows = []
        for v in values:
            taken, det = camera, detection
            if name == "detect_offset_mag":
                taken = camera.replace(detection_limit_mag=round(sensor.mag_limit + v, 6))
            elif name == "centroid_noise_px":
                taken = camera.replace(centroid_noise_px=v)
            elif name == "focal_error":
                taken = camera.replace(focal_px=camera.focal_px * (1.0 + v))
            else:
                det = dataclasses.replace(detection, **{name: v})
            fr = simulate_frames(source, taken, det, n, seed)
            solve_with = camera if name == "focal_error" else taken  # the solver knows the nominal focal length
            for label, _, cat in cats:
                for solver in solvers:
                    _, sc = _solve(cat, solve_with, solver, fr, progress, solver_options)
                    rows.append({"value": v, "catalog": label, "solver": solver, "availability": sc["availability"],
                                 "false_rate": sc["false_rate"], "ms_median": sc["ms_per_frame"]["median"]})
        out[name] = {"values": list(values), "frames": int(n), "rows": rows}
    return out
