"""The tables starsieve prints, writes and draws: seed 000's Table 1 and Table 2 for the terminal, and the
comparison tables as one model (:class:`Table`) with its Markdown and HTML renderers."""

from __future__ import annotations

import html
from dataclasses import dataclass

__all__ = ["PAPER", "Table", "table1", "table2", "step_label", "methods_table", "convergence_table",
           "partitions_table", "ranking_table", "sweeps_table", "certificate_text", "shortfall_line", "stars"]

# Seed 000 (15x15 deg, V <= 5.6, 1 deg, N_B = 15): Tables 1 and 2.
PAPER = {
    "stars": [3209, 2732, 2455],
    "range": [(7, 84), (6, 61), (6, 41)],
    "mode": [21, 19, 20],
    "share_below_31": [0.7108, 0.8209, 0.9572],
    "around": [74, 54, 31],
    "boresight": (123.4, -41.9),
}
_LABELS = {"magnitude_limit": "magnitude limit", "close_pairs": "close pairs", "brightest_per_fov": "brightest per FOV",
           "isolation": "isolation"}


def step_label(name):
    return _LABELS.get(name, name)


def table1(steps, shape="circumscribed", paper=True):
    """Stars per field after each step: catalog size, range, mode, mean, sd, W (<31)."""
    lines = [f"Table 1 - stars per {shape} field after each step"
             + (" (paper's figures in brackets)" if paper else ""),
             f"{'step':<19}{'stars':>13}{'range':>15}{'mode':>10}{'mean':>7}{'sd':>6}{'W (<31)':>17}"]
    for k, st in enumerate(steps):
        s = st["fov"][shape]
        p = paper and k < 3
        stars = f"{st['stars']}" + (f" [{PAPER['stars'][k]}]" if p else "")
        rng = f"{s['min']}-{s['max']}" + (f" [{PAPER['range'][k][0]}-{PAPER['range'][k][1]}]" if p else "")
        mode = f"{s['mode']}" + (f" [{PAPER['mode'][k]}]" if p else "")
        w = f"{100 * s['share_below_31']:.2f}%" + (f" [{100 * PAPER['share_below_31'][k]:.2f}%]" if p else "")
        lines.append(f"{step_label(st['name']):<19}{stars:>13}{rng:>15}{mode:>10} {s['mean']:>6.1f} {s['sd']:>5.1f}"
                     f"{w:>17}")
    return "\n".join(lines)


def table2(steps, boresight, paper=True):
    """Stars of one field after each step (circumscribed circle and true rectangle at roll 0)."""
    ra, dec = boresight
    lines = [f"Table 2 - stars around boresight RA {ra:g} deg, Dec {dec:g} deg"
             + (" (paper's figures in brackets)" if paper else ""),
             f"{'step':<19}{'circumscribed':>16}{'rectangle':>11}"]
    for k, st in enumerate(steps):
        a = st["around"]
        c = f"{a['circumscribed']}" + (f" [{PAPER['around'][k]}]" if paper and k < 3 else "")
        lines.append(f"{step_label(st['name']):<19}{c:>16}{a['rectangle']:>11}")
    return "\n".join(lines)


def stars(n):
    """``n`` stars, in words: "1 star", "4 stars"."""
    return f"{n} star" if n == 1 else f"{n} stars"


def shortfall_line(short, what="the certificate"):
    """One line on a proof that fell short (:func:`starsieve.sky.certificate.shortfall`)."""
    if short.get("outcome") == "undecided":
        return (f"{what} is undecided: it proves at least {stars(short['proved'])} in the true field, and finds no "
                f"attitude below the {short['asked']} asked; the least cell near RA {short['ra_deg']:.4f} Dec "
                f"{short['dec_deg']:.4f}")
    return (f"{what} proves at least {stars(short['proved'])} in the true field, not the {short['asked']} asked; "
            f"worst attitude {attitude_text(short)}: the "
            f"catalog holds {stars(short['catalog_stars'])} there, the sky to V {short['sky_mag_limit']:g} holds "
            f"{stars(short['sky_stars'])}")


def attitude_text(w):
    """A witness's attitude as it is stored, every digit (:data:`starsieve.sky.certificate.WITNESS_DIGITS`):
    counted again at what is printed, it holds what is printed."""
    return f"RA {w['ra_deg']:.9f} Dec {w['dec_deg']:.9f} roll {w['roll_deg']:.9f}"


def certificate_text(cert, sensor, camera=None):
    """A few lines on a certificate (:func:`starsieve.sky.certificate.certify`): its decision first; with the
    ``camera`` it was made for, the detector it was proved over."""
    k, fov = cert["min_stars"], sensor.fov_label()
    if camera is not None:
        f = cert["field"]
        fov = (f"{camera.width_px} x {camera.height_px} px detector, {f['fov_x_deg']:.4f} x {f['fov_y_deg']:.4f} deg "
               f"(as calibrated, through its lens: the {f.get('edges', 0)}-edge polygon it sees whole, at every roll "
               "of a turn)")
    outcome = cert.get("outcome", "proved" if cert["passes"] else "refuted")
    head = {"proved": f"proved: at least {stars(cert['certified_min'])} in the true {fov} field at every attitude "
                      f"(it proves {k})",
            "refuted": f"refuted: {cert['holes']} cells hold an attitude whose true {fov} field has fewer than {k} "
                       f"stars (certified minimum {cert['certified_min']})",
            "undecided": f"undecided: {cert.get('n_undecided', 0)} cells reached the floor ({cert.get('floor_deg', 0):g} "
                         f"deg) neither proving {k} nor showing an attitude below it (certified minimum "
                         f"{cert['certified_min']})"}[outcome]
    lines = [head,
             f"cells: {cert['cells']} final, from {cert['cell_deg']:g} deg cut where short; "
             + ", ".join(f"{lv['cells']} of {lv['cell_deg']:g} deg (rho <= {lv['rho_max_deg']:.4f})"
                         for lv in cert["levels"])]
    if outcome == "refuted":
        lines.append("witnesses, the fewest first (attitude, the stars inside):")
        for w in cert["witnesses"][:5]:
            lines.append(f"  {attitude_text(w)}: {stars(w['stars'])}"
                         + (f" (id {', '.join(map(str, w['ids']))})" if w["ids"] else ""))
    elif outcome == "undecided":
        for u in cert["undecided"][:5]:
            lines.append(f"  RA {u['ra_deg']:.6f}  Dec {u['dec_deg']:.6f}: bound {u['bound']}, cell radius "
                         f"{u['rho_deg']:.2e} deg")
    else:
        lines.append("the smallest bounds:")
        for w in cert["worst"][:5]:
            lines.append(f"  RA {w['ra_deg']:9.4f}  Dec {w['dec_deg']:8.4f}  roll {w['roll_deg']:7.3f}: "
                         f"{stars(w['bound'])} (cell radius {w['rho_deg']:.4f} deg)")
    return "\n".join(lines)


@dataclass(frozen=True)
class Table:
    """One table of stored numbers, already formatted, and its renderers: Markdown (the CLI and docs/) and
    HTML (the report). A table is built once, by the functions below, and drawn either way."""

    columns: tuple  # of (header, "left" or "right")
    rows: tuple  # of tuples of cell text

    def markdown(self):
        align = {"left": "---", "right": "---:"}
        lines = ["| " + " | ".join(h for h, _ in self.columns) + " |",
                 "|" + "|".join(align[a] for _, a in self.columns) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines)

    def html(self):
        out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h, _ in self.columns) + "</tr>"]
        for row in self.rows:
            out.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>")
        return "\n".join(out) + "</table>"


def _table(columns, rows):
    return Table(tuple((h, "left" if a == "l" else "right") for h, a in columns), tuple(tuple(r) for r in rows))


def methods_table(result, min_stars):
    """Selection methods side by side (``starsieve compare``)."""
    k = str(min_stars)
    rows = []
    for r in result["rows"]:
        c, t = r["circumscribed"], r["rectangle"]
        lb = r["record"].get("lp_lower_bound")
        rows.append([r["method"], str(r["stars"]), f"{c['min']} / {c['mean']:.1f} / {c['cv']:.3f}",
                     f"{t['min']} / {t['mean']:.1f} / {t['cv']:.3f}", f"{100 * t['p_at_least'][k]:.3f}%",
                     f"{100 * r['true_field_shortfall']:.3f}%", str(r["true_field_fewest"]),
                     str(r.get("certified_min", "-")), "-" if lb is None else f"{lb:.0f}",
                     str(r["pair_database"]["entries"]), f"{r['seconds']:.2f} s"])
    return _table([("method", "l"), ("stars", "r"), ("circle min / mean / CV", "r"),
                   ("true field min / mean / CV", "r"), (f"P(≥ {k}) true field", "r"),
                   (f"short of min({k}, base)", "r"), ("fewest, any attitude (search)", "r"),
                   ("certified minimum", "r"), ("LP bound", "r"), ("pair db entries", "r"), ("time", "r")], rows)


def convergence_table(result):
    """The Monte Carlo union against the exact set, by the number of boresights."""
    rows = [[f"{c['samples']:.0e}", str(c["stars"]), "yes" if c["subset_of_exact"] else "NO",
             str(result["exact_stars"])] for c in result.get("convergence", [])]
    return _table([("M", "r"), ("Monte Carlo stars", "r"), ("inside the exact set", "l"), ("exact stars", "r")], rows)


def partitions_table(result, field="8x8"):
    """Partitions side by side for one field size (``starsieve mesh compare``)."""
    rows = []
    for r in result["rows"]:
        f = r[field]
        rows.append([r["partition"], str(r["cells"]), f"{r['area']['ratio']:.2f}", f"{r['area']['sd_over_mean']:.3f}",
                     f"{f['mean']:.2f}", f"{f['p95']:g}", str(f["max"]), f"{100 * f['sky_share']:.2f}%",
                     f"{f['area_over_field']:.2f}"])
    return _table([("partition", "l"), ("cells", "r"), ("area max/min", "r"), ("area sd/mean", "r"),
                   (f"{field} cells mean", "r"), ("p95", "r"), ("max", "r"), ("sky searched", "r"),
                   ("area / field", "r")], rows)


def ranking_table(result):
    """Catalogs ranked by what the solvers identify (``starsieve identify``)."""
    rows = []
    for r in result["rows"]:
        held = ", ".join(f"{k}: {v}" for k, v in r["unsolved_catalog_stars"].items()) or "-"
        b, t = r["boresight_error_arcsec"], r["ms_per_frame"]
        rows.append([r["catalog"], str(r["stars"]), r["solver"], f"{100 * r['availability']:.2f}%", str(r["false"]),
                     f"{r['unsolved']} ({held})", f"{b['median']}\" / {b['p95']}\"", f"{t['median']} / {t['p95']}",
                     f"{r['database_bytes'] / 1024:.0f} KiB"])
    return _table([("catalog", "l"), ("stars", "r"), ("solver", "l"), ("available", "r"), ("false IDs", "r"),
                   ("unsolved (catalog stars held)", "l"), ("boresight error median / p95", "r"),
                   ("ms median / p95", "r"), ("database", "r")], rows)

def sweeps_table(result):
    """Availability (false identifications) at each point of each sweep, one row per catalog and solver."""
    out = []
    for name, sw in result.get("sweeps", {}).items():
        values = sw["values"]
        out.append(f"| {name} | " + " | ".join(f"{v:g}" for v in values) + " |")
        out.append("|---|" + "---:|" * len(values))
        series = {}
        for r in sw["rows"]:
            series.setdefault(f"{r['catalog']}, {r['solver']}", {})[r["value"]] = r
        for label, by in series.items():
            cells = []
            for v in values:
                r = by.get(v)
                false = round(r["false_rate"] * sw["frames"]) if r else 0
                cells.append(f"{100 * r['availability']:.1f}%" + (f" ({false} false)" if false else "") if r else "-")
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out).rstrip()
