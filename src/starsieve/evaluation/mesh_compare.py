"""Seed 001's mesh against the partitions it names and those used today.

For each partition: cells; cell area min / max / max-to-min ratio / sd; and,
over random boresights at random roll, the cells an Fx x Fy field touches
(mean, 95th percentile, max), the share of the sky those cells cover, and
their area over the field's (the candidates examined per true hit when stars
are spread evenly). Then a verdict on each of seed 001's claims.

Cells touched are found by locating points of the field: its four edges
sampled finely and its inside on a grid finer than the partition's cells.
A cell met only by a sliver thinner than the edge spacing (F / 128) can be
missed, so the counts are exact to that spacing.
"""

from __future__ import annotations

import math

import numpy as np

from ..seeding import generators
from ..sky.geometry import random_boresights, sensor_axes
from ..sky.mesh import n_cells
from ..sky.partitions import HTM, HEALPix, InscribedCube, RaDecGrid, SeedMesh, healpix_available

__all__ = ["compare_partitions", "partitions_for_levels", "field_points", "field_solid_angle"]

EDGE_SAMPLES = 128  # points per field edge
CHUNK = 500  # boresights per locate call


def field_solid_angle(fx_deg, fy_deg):
    """Solid angle (sr) of a gnomonic Fx x Fy field."""
    tx, ty = math.tan(math.radians(fx_deg / 2)), math.tan(math.radians(fy_deg / 2))
    return 4.0 * math.atan(tx * ty / math.sqrt(1.0 + tx * tx + ty * ty))


def field_points(fx_deg, fy_deg, grid):
    """Tangent-plane points (x, y) of a field: its edges (EDGE_SAMPLES each) and a grid x grid inside."""
    tx, ty = math.tan(math.radians(fx_deg / 2)), math.tan(math.radians(fy_deg / 2))
    t = np.linspace(-1.0, 1.0, EDGE_SAMPLES + 1)
    one = np.ones_like(t)
    edges = np.concatenate([np.stack([t, -one], 1), np.stack([t, one], 1), np.stack([-one, t], 1),
                            np.stack([one, t], 1)])
    g = (np.arange(grid) + 0.5) / grid * 2.0 - 1.0
    gx, gy = np.meshgrid(g, g)
    inside = np.stack([gx.ravel(), gy.ravel()], 1)
    pts = np.concatenate([edges, inside])
    return pts[:, 0] * tx, pts[:, 1] * ty


def partitions_for_levels(levels, with_healpix=True):
    """The partitions compared at each seed level: (level, [partition, ...]).

    Each comparator has about the seed level's number of cells: HTM of the
    same count (depth L-1), the cube with 6 N^2 nearest, HEALPix with
    nside 2^(L-1) (1.5x the cells). The 40 x 20 grid comes once, separately.
    """
    out = []
    for level in levels:
        n = n_cells(level)
        row = [SeedMesh(level), HTM(level - 1), InscribedCube(max(1, round(math.sqrt(n / 6))))]
        if with_healpix:
            row.append(HEALPix(2 ** (level - 1)))
        out.append((level, row))
    return out


def _touched(partition, xyz_fields, areas):
    """Per field: cells touched and their total area. xyz_fields is (m, k, 3)."""
    m, k, _ = xyz_fields.shape
    cells = partition.locate(xyz_fields.reshape(-1, 3)).reshape(m, k)
    keys = np.unique(cells + np.arange(m, dtype=np.int64)[:, None] * partition.n_cells)
    field, cell = np.divmod(keys, partition.n_cells)
    return np.bincount(field, minlength=m), np.bincount(field, weights=areas[cell], minlength=m)


def _grid_for(partition, fov):
    """Inside grid finer than the partition's cells (at least 8, at most 64 a side)."""
    cell_deg = math.degrees(math.sqrt(4 * math.pi / partition.n_cells))
    return int(min(max(8, math.ceil(2.0 * max(fov) / cell_deg)), 64))


def _field_stats(partitions, fov, boresights, rolls, progress=None):
    """Touched-cell statistics of one field size for every partition."""
    areas = [p.areas() for p in partitions]
    grids = [_grid_for(p, fov) for p in partitions]
    pts_of = {g: field_points(fov[0], fov[1], g) for g in set(grids)}
    ra, dec = boresights
    counts = [[] for _ in partitions]
    area = [[] for _ in partitions]
    for lo in range(0, len(ra), CHUNK):
        b, u, v = sensor_axes(ra[lo:lo + CHUNK], dec[lo:lo + CHUNK], rolls[lo:lo + CHUNK])
        for g, (x, y) in pts_of.items():  # the field's points once per grid, for every partition
            pts = b[:, None, :] + x[None, :, None] * u[:, None, :] + y[None, :, None] * v[:, None, :]
            pts /= np.sqrt(np.einsum("ijk,ijk->ij", pts, pts))[:, :, None]
            for i, p in enumerate(partitions):
                if grids[i] == g:
                    c, a = _touched(p, pts, areas[i])
                    counts[i].append(c)
                    area[i].append(a)
        if progress:
            progress(min(CHUNK, len(ra) - lo), len(ra), f"{fov[0]:g}x{fov[1]:g} fields")
    omega = field_solid_angle(*fov)
    out = []
    for i in range(len(partitions)):
        c, a = np.concatenate(counts[i]), np.concatenate(area[i])
        out.append({"mean": float(c.mean()), "p95": float(np.percentile(c, 95)), "max": int(c.max()),
                    "sky_share": float(a.mean() / (4 * math.pi)), "area_over_field": float(a.mean() / omega),
                    "inside_grid": grids[i]})
    return out


def _area_stats(partition):
    a = partition.areas()
    return {"min_sr": float(a.min()), "max_sr": float(a.max()), "ratio": float(a.max() / a.min()),
            "sd_over_mean": float(a.std() / a.mean()), "sum_over_4pi": float(a.sum() / (4 * math.pi))}


def compare_partitions(levels=range(1, 9), boresights=10_000, seed=0, fields=((8.0, 8.0), (15.0, 15.0)),
                       with_healpix=None, progress=None):
    """The comparison as a JSON-ready dict: parameters, rows, and verdicts on seed 001's claims.

    ``progress(done, total, stage)`` is told the fields done of each size."""
    if with_healpix is None:
        with_healpix = healpix_available()
    (rng,) = generators(seed, 1)
    ra, dec = random_boresights(rng, boresights)
    rolls = rng.random(boresights) * 360.0
    levels = list(levels)
    parts = [RaDecGrid(40, 20)] + [p for _, row in partitions_for_levels(levels, with_healpix) for p in row]
    rows = [{"partition": p.name, "family": p.family, "cells": int(p.n_cells), "area": _area_stats(p)}
            for p in parts]
    for fov in fields:
        for row, stats in zip(rows, _field_stats(parts, fov, (ra, dec), rolls, progress)):
            row[f"{fov[0]:g}x{fov[1]:g}"] = stats
    result = {
        "parameters": {"levels": levels, "boresights": int(boresights), "seed": seed,
                       "fields_deg": [list(f) for f in fields], "roll": "uniform [0, 360)",
                       "edge_samples": EDGE_SAMPLES, "healpix": bool(with_healpix)},
        "rows": rows,
    }
    result["claims"] = _verdicts(rows)
    return result


def _seed(rows, level):
    return next((r for r in rows if r["partition"] == f"seed L{level}"), None)


def _verdicts(rows):
    claims = []
    l4 = _seed(rows, 4)
    if l4 is not None and "8x8" in l4:
        worst = l4["8x8"]["max"]
        claims.append({"claim": "an 8x8 field touches at most 6 cells at 512 cells (level 4)",
                       "holds": worst <= 6,
                       "evidence": f"level 4, 8x8 at random roll: mean {l4['8x8']['mean']:.2f}, "
                                   f"p95 {l4['8x8']['p95']:g}, max {worst} cells"})
    seeds = [r for r in rows if r["family"] == "seed mesh"]
    if seeds:
        ratios = [(int(r["partition"][6:]), r["area"]["ratio"]) for r in seeds]
        text = ", ".join(f"L{lv} {q:.2f}" for lv, q in ratios)
        claims.append({"claim": "cell areas are roughly equal",
                       "holds": max(q for _, q in ratios) <= 1.5,
                       "evidence": f"max/min area: {text} (HEALPix 1.00)"})
        if len(ratios) >= 4:
            q = np.array([v for _, v in ratios])
            steps = np.diff(q)
            shrinking = bool(np.all(steps[-3:] > 0) and np.all(np.diff(steps[-3:]) < 0))
            factor = steps[-1] / steps[-2] if shrinking else float("nan")
            limit = q[-1] + steps[-1] * factor / (1 - factor) if shrinking else float("nan")
            sd = [r["area"]["sd_over_mean"] for r in seeds]
            claims.append({"claim": "the area distortion converges as the level grows",
                           "holds": shrinking,
                           "evidence": f"max/min area by level: {text}; its steps shrink by about "
                                       f"{factor:.2f} a level, towards about {limit:.1f} (not 1); sd/mean "
                                       f"{sd[-2]:.3f} -> {sd[-1]:.3f}" if shrinking else
                                       f"max/min area by level: {text}; the steps do not shrink"})
    return claims

