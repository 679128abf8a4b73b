"""The report's figures (matplotlib, written as PNG files).

Each function draws one figure into ``path`` and returns it, from numbers a
build or a comparison already stored (:mod:`starsieve.evaluation.record`):
nothing here computes a statistic. Sky maps use
the Mollweide (equal-area) projection with RA increasing to the left, as on
the sky, and wrap RA at 180 deg on both edges. Needs matplotlib (the
``report`` extra).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from ..errors import StarsieveError
from ..sky.geometry import radec_to_unit, sensor_axes

__all__ = ["boresights_map", "counts_histograms", "around_boresight", "catalog_map", "coverage_map",
           "mesh_radec", "mesh_sphere", "octant_codes", "size_vs_coverage", "figure_bytes"]

DPI = 110
_STEP_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")


def _plt():
    try:
        import matplotlib
    except ImportError:
        raise StarsieveError("figures need matplotlib: pip install 'starsieve[report]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    # no timestamps or version strings in the file: the same inputs give the same bytes
    fig.savefig(path, dpi=DPI, metadata={"Software": None}, bbox_inches="tight", pad_inches=0.15)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def figure_bytes(draw, *args, **kwargs):
    """The PNG bytes of ``draw(*args, path, **kwargs)``, drawn through a temporary file."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "figure.png"
        draw(*args, path, **kwargs)
        return path.read_bytes()


def _mollweide_xy(ra_deg):
    """RA to Mollweide longitude (radians): RA 180 at both edges, increasing to the left."""
    lon = np.radians(np.asarray(ra_deg, dtype=np.float64))
    lon = np.where(lon > np.pi, lon - 2 * np.pi, lon)
    return -lon


def _sky_axes(plt, title):
    fig = plt.figure(figsize=(9.0, 5.0))
    ax = fig.add_subplot(111, projection="mollweide")
    ax.set_title(title, pad=14)
    ax.grid(True, color="0.8", linewidth=0.6)
    ticks = np.radians(np.arange(-150, 181, 30))
    ax.set_xticks(ticks)
    labels = ax.set_xticklabels([f"{round(-math.degrees(t)) % 360}°" for t in ticks], fontsize=7, color="0.25")
    for label in labels:  # readable over the data they sit on (Mollweide puts them on the equator)
        label.set_bbox({"facecolor": "white", "alpha": 0.75, "edgecolor": "none", "pad": 0.6})
    ax.set_xlabel("right ascension (deg)")
    ax.set_ylabel("declination (deg)")
    return fig, ax


def boresights_map(ra_deg, dec_deg, total, path):
    """The first random boresights of a build on the sky (seed 000 fig. 2); ``total`` drawn in all."""
    plt = _plt()
    ra_deg, dec_deg = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    fig, ax = _sky_axes(plt, f"Random boresights (first {len(ra_deg)} of {total}), uniform on the sphere")
    ax.scatter(_mollweide_xy(ra_deg), np.radians(dec_deg), s=2.5, color="#1f77b4", alpha=0.8, linewidths=0,
               label="boresight")
    ax.legend(loc="lower right", fontsize=8, markerscale=8)
    return _save(fig, path)


def counts_histograms(hists_by_step, labels, path, paper_modes=None, threshold=31, min_stars=None):
    """Stars per field after each step, one panel per field shape (seed 000 fig. 7).

    ``hists_by_step``: list (per step) of dicts shape -> histogram (fields
    holding 0, 1, 2, ... stars). The paper's modes (circumscribed field) are
    marked when given.
    """
    plt = _plt()
    shapes = ("circumscribed", "inscribed", "rectangle")
    titles = {"circumscribed": "circumscribed circle", "inscribed": "inscribed circle",
              "rectangle": "true rectangle, random roll"}
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.2), sharey=True)
    for ax, shape in zip(axes, shapes):
        top = max(len(c[shape]) for c in hists_by_step)
        for k, (c, label) in enumerate(zip(hists_by_step, labels)):
            h = np.zeros(top + 1)
            h[:len(c[shape])] = c[shape]
            h /= h.sum()
            ax.step(np.arange(h.size), 100 * h, where="mid", color=_STEP_COLOURS[k % 4], label=label, linewidth=1.3)
            if shape == "circumscribed" and paper_modes and k < len(paper_modes):
                ax.axvline(paper_modes[k], color=_STEP_COLOURS[k % 4], linestyle=":", linewidth=1.0)
        if shape == "circumscribed":
            ax.axvline(threshold, color="0.3", linestyle="--", linewidth=0.9)
            ax.text(threshold + 1, 0.97, f"W: < {threshold}", transform=ax.get_xaxis_transform(), fontsize=8,
                    va="top", color="0.3")
        if min_stars:
            ax.axvline(min_stars, color="#d62728", linestyle="--", linewidth=0.9)
            ax.text(min_stars + 0.5, 0.88, f"min stars {min_stars}", transform=ax.get_xaxis_transform(), fontsize=8,
                    va="top", color="#d62728")
        ax.set_title(titles[shape])
        ax.set_xlabel("stars in the field")
        ax.set_xlim(0, min(top, 100))
    axes[0].set_ylabel("share of fields (%)")
    handles, names = axes[0].get_legend_handles_labels()
    if paper_modes:
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="0.4", linestyle=":"))
        names.append("paper's mode")
    axes[2].legend(handles, names, fontsize=8, loc="upper right")
    fig.suptitle("Stars per field after each step", y=0.99)
    fig.tight_layout()
    return _save(fig, path)


def _tangent(xyz, b, u, v):
    w = xyz @ b
    return np.degrees(xyz @ u / w), np.degrees(xyz @ v / w)


def around_boresight(stars_by_step, labels, sensor, boresight, path, counts=None, paper=None):
    """The stars of the chosen field after each step, with its outline (seed 000 fig. 8, Table 2).

    ``stars_by_step``: per step, [[ra_deg, dec_deg, V, in the circle], ...] of the stars near the boresight, as
    the build decided them.
    """
    plt = _plt()
    ra0, dec0 = boresight
    b, u, v = (a[0] for a in sensor_axes(np.array([ra0]), np.array([dec0]), np.array([0.0])))
    r = sensor.circumscribed_radius_deg
    fig, axes = plt.subplots(1, len(stars_by_step), figsize=(4.4 * len(stars_by_step), 5.1), sharey=True)
    axes = np.atleast_1d(axes)
    lim = math.degrees(math.tan(math.radians(r))) * 1.08
    t = np.linspace(0, 2 * np.pi, 361)
    for k, (ax, stars, label) in enumerate(zip(axes, stars_by_step, labels)):
        st = np.asarray(stars, dtype=float).reshape(-1, 4)
        xyz = radec_to_unit(st[:, 0], st[:, 1])
        x, y = _tangent(xyz, b, u, v)
        size = np.clip(3.0 * (7.0 - st[:, 2]) ** 1.6, 2, 200)
        inside = st[:, 3] > 0.5
        ax.scatter(x[inside], y[inside], s=size[inside], color="k", linewidths=0, label="in the circle")
        ax.scatter(x[~inside], y[~inside], s=size[~inside], color="0.7", linewidths=0, label="outside")
        # the circumscribed circle is a circle of radius tan(r) on the tangent plane
        rt = math.degrees(math.tan(math.radians(r)))
        ax.plot(rt * np.cos(t), rt * np.sin(t), color="#1f77b4", linewidth=1.0, label="circumscribed circle")
        if sensor.shape == "rectangle":
            hx = math.degrees(math.tan(math.radians(sensor.fov_x_deg / 2)))
            hy = math.degrees(math.tan(math.radians(sensor.fov_y_deg / 2)))
            ax.plot([-hx, hx, hx, -hx, -hx], [-hy, -hy, hy, hy, -hy], color="#d62728", linewidth=1.0,
                    label=f"{sensor.fov_label()} field, roll 0")
        title = label
        if counts is not None:
            c = counts[k]
            title += f"\n{c['circumscribed']} in the circle" + (f" [paper {paper[k]}]" if paper and k < len(paper) else "")
            title += f", {c['rectangle']} in the field"
        ax.set_title(title, fontsize=10)
        ax.set_xlim(lim, -lim)  # east to the left, as on the sky
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("east (deg, gnomonic)")
    axes[0].set_ylabel("north (deg, gnomonic)")
    handles, names = axes[-1].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=len(names),
               frameon=False)
    fig.suptitle(f"Stars around RA {ra0:g} deg, Dec {dec0:g} deg after each step (dot size: brightness)")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)


def catalog_map(catalog, path, title="Navigation catalog"):
    """The catalog on the sky, dots sized by magnitude."""
    plt = _plt()
    fig, ax = _sky_axes(plt, f"{title}: {len(catalog)} stars (dot size: brightness)")
    size = np.clip(1.5 * (7.0 - catalog.vmag) ** 1.8, 0.5, 120)
    ax.scatter(_mollweide_xy(catalog.ra_deg), np.radians(catalog.dec_deg), s=size, color="k", linewidths=0)
    for mag in (1, 3, 5):
        ax.scatter([], [], s=1.5 * (7.0 - mag) ** 1.8, color="k", label=f"V = {mag}")
    ax.legend(loc="lower right", fontsize=8, title="magnitude", title_fontsize=8)
    return _save(fig, path)


def coverage_map(coverage, min_stars, path):
    """Fewest stars any field sees per direction (a build's coverage record), with the holes marked."""
    plt = _plt()
    ra_grid, dec_grid = np.meshgrid(np.asarray(coverage["ra_deg"]), np.asarray(coverage["dec_deg"]))
    fewest = np.asarray(coverage["fewest_grid"], dtype=np.int64)
    rolls = coverage["rolls"]
    fig, ax = _sky_axes(plt, f"Fewest stars in the true field over {rolls} rolls, per direction")
    top = max(int(np.percentile(fewest, 99)), min_stars + 1)
    step = ra_grid[0, 1] - ra_grid[0, 0]
    edges_dec = np.radians(np.append(dec_grid[:, 0] - step / 2, 90.0))
    # RA grows to the left and wraps at 180: draw RA 0-180 and 180-360 as two meshes,
    # each with its x edges reversed into increasing order
    for part, shift in ((ra_grid[0] < 180.0, 0.0), (ra_grid[0] >= 180.0, 360.0)):
        ra_e = np.append(ra_grid[0, part] - step / 2, ra_grid[0, part][-1] + step / 2)
        x = np.radians(shift - ra_e)[::-1]
        mesh = ax.pcolormesh(x, edges_dec, np.minimum(fewest[:, part], top)[:, ::-1], cmap="viridis", vmin=0,
                             vmax=top, shading="flat")
    holes = fewest < min_stars
    ax.scatter(_mollweide_xy(ra_grid[holes]), np.radians(dec_grid[holes]), s=30, marker="x", color="#d62728",
               linewidths=1.2, label=f"hole: fewer than {min_stars} ({int(holes.sum())} of {holes.size} directions)")
    cb = fig.colorbar(mesh, ax=ax, orientation="horizontal", fraction=0.05, pad=0.1)
    cb.set_label(f"fewest stars in the field (capped at {top})")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def _corners(ra, dec):
    """A cell's corners in the RA/Dec plane; a polar cell is the rectangle from its band to the pole."""
    pts = list(zip(ra, dec))
    if abs(dec[0]) == 90.0:  # (ra0, pole), (ra0, d), (ra0 + 90, d): close along the pole line
        pts.append((ra[2], dec[0]))
    return pts


def _cell_outlines(mesh, steps=24):
    """RA/Dec polylines of the cell edges of a stored mesh geometry (straight in the RA/Dec plane)."""
    ra_v, dec_v = np.asarray(mesh["ra_deg"]), np.asarray(mesh["dec_deg"])
    lines = []
    for ra, dec in zip(ra_v, dec_v):
        pts = _corners(ra, dec)
        pts = pts + [pts[0]]
        for (a0, d0), (a1, d1) in zip(pts[:-1], pts[1:]):
            t = np.linspace(0, 1, steps)
            lines.append((a0 + (a1 - a0) * t, d0 + (d1 - d0) * t))
    return lines


def mesh_radec(mesh, path):
    """The mesh in the RA/Dec plane (seed 001 figs. 3 and 5), from its stored geometry
    (``evaluation.record.mesh_geometry``)."""
    plt = _plt()
    level, n_cells = mesh["level"], len(mesh["codes"])
    fig, ax = plt.subplots(figsize=(10.0, 5.2))
    for a, d in _cell_outlines(mesh, steps=2):
        ax.plot(a, d, color="#1f77b4", linewidth=0.6)
    ax.set_xlim(0, 360)
    ax.set_ylim(-90, 90)
    ax.set_xticks(range(0, 361, 45))
    ax.set_yticks(range(-90, 91, 30))
    ax.set_xlabel("right ascension (deg)")
    ax.set_ylabel("declination (deg)")
    ax.set_title(f"Seed-001 mesh at level {level} in the RA/Dec plane: {n_cells} cells")
    ax.plot([], [], color="#1f77b4", linewidth=0.6, label="cell edge")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def mesh_sphere(mesh, path, view=(30.0, 25.0)):
    """The mesh on the sphere, orthographic view from (RA, Dec) = ``view`` (seed 001 fig. 2), from its stored
    geometry."""
    plt = _plt()
    level = mesh["level"]
    b, u, v = (a[0] for a in sensor_axes(np.array([view[0]]), np.array([view[1]]), np.array([0.0])))
    fig, ax = plt.subplots(figsize=(6.0, 6.2))
    t = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(t), np.sin(t), color="0.3", linewidth=1.0, label="limb")
    for a, d in _cell_outlines(mesh):
        p = radec_to_unit(a, d)
        front = p @ b >= 0
        x, y = -(p @ u), p @ v  # east to the left
        ax.plot(np.where(front, x, np.nan), np.where(front, y, np.nan), color="#1f77b4", linewidth=0.7)
    ax.plot([], [], color="#1f77b4", linewidth=0.7, label="cell edge")
    ax.set_aspect("equal")
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("x (unit sphere, orthographic)")
    ax.set_ylabel("y (unit sphere, orthographic)")
    ax.set_title(f"Seed-001 mesh at level {level} on the sphere\nseen from RA {view[0]:g}, Dec {view[1]:g} deg")
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, path)


def octant_codes(mesh, path, octant=0):
    """One octant with each cell's 2-D code (octant, latitude, longitude) written in it (seed 001 fig. 7), from
    the stored geometry."""
    plt = _plt()
    level = mesh["level"]
    codes = np.asarray(mesh["codes"])
    ids = np.flatnonzero(codes[:, 0] == octant)
    fig, ax = plt.subplots(figsize=(8.0, 6.0))
    ra_v, dec_v = np.asarray(mesh["ra_deg"])[ids], np.asarray(mesh["dec_deg"])[ids]
    la, lo = codes[ids, 1], codes[ids, 2]
    for ra, dec, a, b in zip(ra_v, dec_v, la, lo):
        pts = np.array(_corners(ra, dec))
        ax.fill(pts[:, 0], pts[:, 1], facecolor="#dbe9f6", edgecolor="#1f77b4", linewidth=1.0)
        ax.text(pts[:, 0].mean(), pts[:, 1].mean(), f"({octant},{a},{b})", ha="center", va="center", fontsize=8)
    q0 = 90 * (octant % 4)
    ax.set_xlim(q0 - 2, q0 + 92)
    ax.set_ylim(-2, 92) if octant < 4 else ax.set_ylim(-92, 2)
    ax.set_xlabel("right ascension (deg)")
    ax.set_ylabel("declination (deg)")
    ax.set_title(f"Octant {octant} at level {level}: each cell's code (octant, latitude, longitude)")
    from matplotlib.patches import Patch

    ax.legend([Patch(facecolor="#dbe9f6", edgecolor="#1f77b4")], ["cell (edges straight in RA/Dec)"], fontsize=8,
              loc="upper right")
    return _save(fig, path)



def size_vs_coverage(result, sensor, path):
    """Catalog size against coverage, one point per method of a comparison: the fewest stars the true
    field holds at any attitude (left) and the share of random attitudes holding min_stars (right)."""
    plt = _plt()
    k = str(sensor.min_stars)
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.8))
    for ax, key, label in ((axes[0], "fewest", "fewest stars in the true field, any attitude"),
                           (axes[1], "p", f"P(true field holds ≥ {k}), random attitudes (%)")):
        for i, r in enumerate(result["rows"]):
            y = r["true_field_fewest"] if key == "fewest" else 100 * r["rectangle"]["p_at_least"][k]
            ax.scatter(r["stars"], y, s=40, color=f"C{i % 10}", label=r["method"])
        if key == "fewest":
            ax.axhline(sensor.min_stars, color="#d62728", linestyle="--", linewidth=1.0,
                       label=f"matcher's minimum ({sensor.min_stars})")
            ax.set_ylim(0, max(sensor.min_stars + 1, max(r["true_field_fewest"] for r in result["rows"]) + 1))
        ax.set_xlabel("navigation catalog size (stars)")
        ax.set_ylabel(label)
        ax.grid(True, color="0.9")
    axes[1].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Catalog size against true-field coverage ({sensor.fov_label()} field, V ≤ {sensor.mag_limit})")
    fig.tight_layout()
    return _save(fig, path)


def _solver_style(name):
    return {"builtin": ("o", "#1f77b4"), "tetra3rs": ("s", "#d62728"), "cedar": ("^", "#2ca02c")}.get(name, ("x", "k"))


def identify_size(result, path):
    """Availability against catalog size, one point per catalog and solver (from ``starsieve identify``)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.5, 5.0))
    named = set()
    for r in result["rows"]:
        marker, colour = _solver_style(r["solver"])
        ax.scatter(r["stars"], 100 * r["availability"], marker=marker, color=colour, s=45, zorder=3)
        if r["catalog"] not in named:  # one label a catalog, beside its best point
            named.add(r["catalog"])
            best = max(100 * x["availability"] for x in result["rows"] if x["catalog"] == r["catalog"])
            ax.annotate(r["catalog"], (r["stars"], best), fontsize=7, xytext=(4, 4), textcoords="offset points",
                        rotation=30)
    for name in dict.fromkeys(r["solver"] for r in result["rows"]):
        marker, colour = _solver_style(name)
        ax.scatter([], [], marker=marker, color=colour, label=name)
    ax.axhline(99.9, color="0.4", linestyle="--", linewidth=0.9, label="99.9%")
    ax.set_xlabel("navigation catalog size (stars)")
    ax.set_ylabel("frames identified, every id right (%)")
    ax.set_title(f"Availability on {result['parameters']['frames']} simulated frames")
    ax.grid(True, color="0.9")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return _save(fig, path)


_SWEEP_LABELS = {"centroid_noise_px": "centroid noise (px)", "false_stars": "false stars per frame",
                 "detect_offset_mag": "detection limit - mag limit (mag)", "focal_error": "focal-length error"}


def identify_sweeps(result, path):
    """Availability against each sweep of the sensor's conditions, per catalog and solver."""
    plt = _plt()
    sweeps = result.get("sweeps", {})
    fig, axes = plt.subplots(1, max(len(sweeps), 1), figsize=(4.2 * max(len(sweeps), 1), 4.2), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (name, sw) in zip(axes, sweeps.items()):
        series = {}
        for r in sw["rows"]:
            series.setdefault((r["catalog"], r["solver"]), []).append((r["value"], 100 * r["availability"]))
        cats = list(dict.fromkeys(c for c, _ in series))
        for (cat, solver), pts in series.items():
            marker, colour = _solver_style(solver)
            xs, ys = zip(*pts)
            ax.plot(xs, ys, marker=marker, color=colour, linestyle=("-", "--", ":", "-.")[cats.index(cat) % 4],
                    label=f"{cat}, {solver}")
        ax.set_xlabel(_SWEEP_LABELS.get(name, name))
        ax.grid(True, color="0.9")
    axes[0].set_ylabel("frames identified (%)")
    if sweeps:
        axes[-1].legend(fontsize=6, loc="lower left")
        fig.suptitle(f"Availability across conditions ({next(iter(sweeps.values()))['frames']} frames a point)")
    fig.tight_layout()
    return _save(fig, path)


def identify_failures(result, path):
    """The attitudes that were not identified, on the sky, per catalog (first solver's rows)."""
    plt = _plt()
    fig, ax = _sky_axes(plt, "Frames not identified (unsolved: dot, false: cross)")
    first = result["rows"][0]["solver"] if result["rows"] else None
    for i, r in enumerate(x for x in result["rows"] if x["solver"] == first):
        ra = np.array([b["ra_deg"] for b in r["not_available"]], float)
        dec = np.array([b["dec_deg"] for b in r["not_available"]], float)
        false = np.array([b["outcome"] == "false" for b in r["not_available"]], bool)
        colour = f"C{i % 10}"
        ax.scatter(_mollweide_xy(ra[~false]), np.radians(dec[~false]), s=12, color=colour,
                   label=f"{r['catalog']} ({r['unsolved']} unsolved, {r['false']} false)")
        ax.scatter(_mollweide_xy(ra[false]), np.radians(dec[false]), s=40, marker="x", color=colour)
    ax.legend(loc="lower right", fontsize=7, title=first, title_fontsize=7)
    return _save(fig, path)


def identify_figures():
    """{file name: drawing function(result, path)} of an identify run."""
    return {"identify_size.png": identify_size, "identify_sweeps.png": identify_sweeps,
            "identify_failures.png": identify_failures}


def calibration_residuals(camera, path):
    """Each match's residual across the detector, 200 times its size."""
    plt = _plt()
    r, w, h = camera["calibration"]["residuals"], camera["width_px"], camera["height_px"]
    fig, ax = plt.subplots(figsize=(7, 7 * h / w))
    ax.quiver(r["x"], r["y"], np.array(r["dx"]) * 200, np.array(r["dy"]) * 200, r["image"], angles="xy",
              scale_units="xy", scale=1, cmap="tab10", width=0.003)
    ax.set_xlim(-w / 2, w / 2)
    ax.set_ylim(h / 2, -h / 2)
    ax.set_aspect("equal")
    ax.set_xlabel("x, px (right)")
    ax.set_ylabel("y, px (down)")
    ax.set_title(f"Residuals after the fit (x 200; RMS {camera['fit']['rms_px']:.3f} px per axis), by image")
    return _save(fig, path)


def calibration_band(camera, path):
    """Instrument magnitude - V against B-V, and the fitted line."""
    plt = _plt()
    p, b = camera["calibration"]["photometry"], camera["band"]
    bv = np.array([np.nan if v is None else v for v in p["bv"]], float)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.scatter(bv, p["inst_minus_v"], s=6, alpha=0.6)
    x = np.linspace(np.nanmin(bv), np.nanmax(bv), 2)
    ax.plot(x, b["zero_point"] + b["color_term"] * x, color="C3",
            label=f"{b['zero_point']:.3f} {b['color_term']:+.3f} (B-V), RMS {b['rms_mag']:.3f} mag")
    ax.set_xlabel("B-V" if b.get("system", "V, B-V").startswith("V") else "BP-RP")
    ax.set_ylabel("instrument magnitude - V")
    ax.legend()
    ax.set_title("The camera's band")
    return _save(fig, path)


def calibration_detection(camera, path):
    """The share of catalog stars found per 0.25 mag of band magnitude (as calibrate stored it), and the
    fitted limit's curve."""
    from scipy.special import ndtr

    plt = _plt()
    d = camera["calibration"]["detection"]
    edges = np.array(d["bin_mag"], float)
    share = np.array([np.nan if v is None else v for v in d["bin_share"]], float)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.step(edges, share, where="post", label="found, per 0.25 mag")
    x = np.linspace(edges[0], edges[-1] + 0.25, 200)
    lim, width = camera["detection_limit_mag"], camera["detection_width_mag"]
    ax.plot(x, ndtr((lim - x) / width), color="C3", label=f"Phi((limit - m) / {width:.2f}), limit {lim:.2f}")
    ax.set_xlabel("band magnitude")
    ax.set_ylabel("share of catalog stars found")
    ax.legend()
    ax.set_title("Detection")
    return _save(fig, path)


def calibration_figures():
    """{file name: drawing function(camera record, path)} of a calibration."""
    return {"calibration_residuals.png": calibration_residuals, "calibration_band.png": calibration_band,
            "calibration_detection.png": calibration_detection}
