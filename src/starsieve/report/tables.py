"""Terminal tables in the layout of seed 000's Table 1 and Table 2."""

from __future__ import annotations

__all__ = ["PAPER", "table1", "table2", "step_label"]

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
            f"worst attitude RA {short['ra_deg']:.4f} Dec {short['dec_deg']:.4f} roll {short['roll_deg']:.3f}: the "
            f"catalog holds {stars(short['catalog_stars'])} there, the sky to V {short['sky_mag_limit']:g} holds "
            f"{stars(short['sky_stars'])}")


def certificate_text(cert, sensor):
    """A few lines on a certificate (:func:`starsieve.sky.certificate.certify`): its decision first."""
    k, fov = cert["min_stars"], sensor.fov_label()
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
            lines.append(f"  RA {w['ra_deg']:9.4f}  Dec {w['dec_deg']:8.4f}  roll {w['roll_deg']:7.3f}: "
                         f"{stars(w['stars'])}" + (f" (id {', '.join(map(str, w['ids']))})" if w["ids"] else ""))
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
