"""The design-review page: report.html with its figures beside it in figures/.

:func:`report_files` draws every figure of a build from its record
(report.json) and catalog alone (see :mod:`starsieve.report.figures`) and
lays out the step tables, the check rounds, the coverage map's worst
directions and the partition comparison the build computed. It returns the
files; :mod:`starsieve.io.rundir` writes them into the build whole. The page
uses no scripts or remote resources: it opens offline.
"""

from __future__ import annotations

import html

from ..evaluation.record import is_paper_case
from ..sensor import Sensor
from . import figures
from .tables import PAPER, convergence_table, methods_table, partitions_table, ranking_table, step_label

__all__ = ["report_files", "render_page", "FIGURES"]

FIGURES = ("boresights.png", "fields_per_step.png", "around_boresight.png", "catalog_sky.png", "coverage.png",
           "mesh_sphere.png", "mesh_radec.png", "octant_codes.png")

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1200px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f4f7; } td:first-child, th:first-child { text-align: left; }
.paper { color: #777; } .bad { color: #b00020; font-weight: 600; } .good { color: #0a7d32; font-weight: 600; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #555; } img { max-width: 100%; border: 1px solid #eee; }
.summary { display: flex; flex-wrap: wrap; gap: 1.5em; } .summary div { background: #f7f8fa; padding: 0.6em 1em; }
.summary b { display: block; font-size: 1.4em; }
code { background: #f2f4f7; padding: 0 0.2em; }
"""


def _e(x):
    return html.escape(str(x))


def _table(head, rows):
    out = ["<table><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>")
    return "\n".join(out) + "</table>"


def _paper(value, paper):
    return f"{_e(value)}" + (f' <span class="paper">[{_e(paper)}]</span>' if paper is not None else "")


def _step_table(report, shape, paper):
    rows = []
    for k, st in enumerate(report["steps"]):
        s = st["fov"][shape]
        p = paper and shape == "circumscribed" and k < 3
        rows.append([
            _e(step_label(st["name"])),
            _paper(st["stars"], PAPER["stars"][k] if p else None),
            _paper(f"{s['min']}-{s['max']}", "{}-{}".format(*PAPER["range"][k]) if p else None),
            _paper(s["mode"], PAPER["mode"][k] if p else None),
            f"{s['mean']:.1f}", f"{s['sd']:.1f}",
            _paper(f"{100 * s['share_below_31']:.2f}%", f"{100 * PAPER['share_below_31'][k]:.2f}%" if p else None),
            f"{100 * s['p_at_least_min_stars']:.3f}%",
        ])
    return _table(["step", "stars", "range", "mode", "mean", "sd", "W (< 31)",
                   f"P(≥ {report['sensor']['min_stars']})"], rows)


def _around_table(report, paper):
    rows = []
    for k, st in enumerate(report["steps"]):
        a = st["around"]
        rows.append([_e(step_label(st["name"])), _paper(a["circumscribed"], PAPER["around"][k] if paper and k < 3 else None),
                     _e(a["rectangle"])])
    return _table(["step", "circumscribed circle", "true field, roll 0"], rows)


def _comparison_table(cmp, field):
    return partitions_table(cmp, field).html()


def _figure(name, caption):
    return (f'<figure><img src="figures/{name}" alt="{_e(caption)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def _sensor(record):
    return Sensor.from_record(record["sensor"])


def draw_figures(record, catalog, mesh=None, progress=None):
    """{file name: PNG bytes} of every figure of a build, from its record and catalog (``mesh``: the mesh
    geometry to draw, default the record's own)."""
    mesh = mesh or record["mesh"]
    sensor = _sensor(record)
    steps = record["steps"]
    labels = [step_label(st["name"]) for st in steps]
    boresight = tuple(record["parameters"]["boresight_deg"])
    paper = is_paper_case(record)
    hists = [{shape: st["fov"][shape]["histogram"] for shape in ("circumscribed", "inscribed", "rectangle")}
             for st in steps]
    b = record["boresights"]
    jobs = {
        "boresights.png": (figures.boresights_map, (b["ra_deg"], b["dec_deg"], b["total"]), {}),
        "fields_per_step.png": (figures.counts_histograms, (hists, labels),
                                {"paper_modes": PAPER["mode"] if paper else None, "min_stars": sensor.min_stars}),
        "around_boresight.png": (figures.around_boresight,
                                 ([st["around_stars"] for st in steps], labels, sensor, boresight),
                                 {"counts": [st["around"] for st in steps],
                                  "paper": PAPER["around"] if paper and boresight == PAPER["boresight"] else None}),
        "catalog_sky.png": (figures.catalog_map, (catalog,), {}),
        "coverage.png": (figures.coverage_map, (record["coverage"], sensor.min_stars), {}),
        "mesh_sphere.png": (figures.mesh_sphere, (mesh,), {}),
        "mesh_radec.png": (figures.mesh_radec, (mesh,), {}),
        "octant_codes.png": (figures.octant_codes, (mesh,), {}),
    }
    out = {}
    for name, (draw, args, kwargs) in jobs.items():
        out[name] = figures.figure_bytes(draw, *args, **kwargs)
        if progress:
            progress(1, len(jobs), "figures")
    return out


def _methods_section(methods, min_stars):
    """Selection methods side by side (from ``starsieve compare`` output), with its figure."""
    k = str(min_stars)
    parts = ["<h2>Selection methods side by side</h2>",
             f"<p>All choose from the same base catalog ({methods['parameters']['base_stars']} stars after the "
             "magnitude limit and close pairs). Circle: circumscribed; true field: the rectangle at random roll; "
             f"short of min({k}, base): fields holding fewer than the base could give them.</p>",
             methods_table(methods, min_stars).html()]
    if "convergence" in methods:
        parts.append("<p>Monte Carlo union against the exact set:</p>")
        parts.append(convergence_table(methods).html())
    parts.append(_figure("size_vs_coverage.png", "Catalog size against the fewest stars the true field holds at any "
                         "attitude, one point per method."))
    return "\n".join(parts)


def _tier_box(tier):
    """The summary's box of the verification tier (report.json's ``verification``), or nothing."""
    if not tier or not tier.get("stars"):
        return ""
    return (f"<div>verification tier, to {_e(tier['mag'])} {tier['mag_limit']:.2f}<b>{tier['stars']} stars</b>"
            "</div>")


def _certificate_box(cert, min_stars):
    if not cert:
        return ""
    cls = "good" if cert["passes"] else "bad"
    return f"<div>certified minimum, every attitude<b class='{cls}'>{cert['certified_min']}</b></div>"


def _certificate_section(cert):
    """The certificate (``build --certify``): the bound, its cells and the attitudes that reach it."""
    if not cert:
        return ""
    k = cert["min_stars"]
    levels = _table(["cell", "cells", "largest radius rho", f"below {k}"],
                    [[f"{lv['cell_deg']:g} deg", _e(lv["cells"]), f"{lv['rho_max_deg']:.4f} deg",
                      _e(lv["below_min_stars"])] for lv in cert["levels"]])
    worst = _table(["RA", "Dec", "roll", "bound", "cell radius"],
                   [[f"{w['ra_deg']:.4f}", f"{w['dec_deg']:.4f}", f"{w['roll_deg']:.3f}", _e(w["bound"]),
                     f"{w['rho_deg']:.4f} deg"] for w in cert["worst"]])
    outcome = cert.get("outcome", "proved" if cert["passes"] else "refuted")
    verdict = {"proved": f"<span class='good'>proves {k}</span>",
               "refuted": f"<span class='bad'>is refuted for {k}</span>: {cert['holes']} cells hold an attitude whose "
                          f"true field has fewer",
               "undecided": f"<span class='bad'>is undecided for {k}</span>: {cert.get('n_undecided', 0)} cells "
                            "reached the floor of refinement"}[outcome]
    witnesses = _table(["RA", "Dec", "roll", "stars in the true field", "ids"],
                       [[f"{w['ra_deg']:.4f}", f"{w['dec_deg']:.4f}", f"{w['roll_deg']:.3f}", _e(w["stars"]),
                         _e(", ".join(map(str, w["ids"])))] for w in cert.get("witnesses", [])[:10]])
    return "\n".join([
        "<h2>Certificate</h2>",
        f"<p>Every attitude (any boresight, any roll) sees at least <b>{cert['certified_min']}</b> catalog stars in "
        f"the true field; the certificate {verdict}. Boresights are cut into RA/Dec cells of "
        f"{cert['cell_deg']:g} deg, and cells short of {k} into quarters down to {cert['finest_deg']:g} deg; each "
        "cell's bound is the exact minimum over roll of the field at its centre shrunk by the cell's radius "
        "(docs/certificate.md).</p>", levels, "<p>The smallest bounds (attitude at the cell's centre):</p>", worst,
        *(["<p>Witnesses: real attitudes whose true field holds fewer than "
           f"{k} stars, the fewest first:</p>", witnesses] if cert.get("witnesses") else [])])


def render_page(report, coverage, comparison, mesh_level=3, methods=None):
    """The HTML page (a str) for a run's report dict."""
    p, s = report["parameters"], report["sensor"]
    paper = is_paper_case(report)
    last = report["steps"][-1]
    rect = last["fov"]["rectangle"]
    rounds = _table(["round", "V limit", "stars per step", "fewest in a sampled field", "fields below min stars"],
                    [[_e(r["round"]), f"{r['mag_limit']:.2f}", _e(" → ".join(map(str, r["stars"]))),
                      _e(r["fewest_in_sampled_field"]), _e(r["fields_below_min_stars"])] for r in report["rounds"]])
    verdicts = "".join(
        f'<li><span class="{"good" if c["holds"] else "bad"}">{"holds" if c["holds"] else "does not hold"}</span>: '
        f'{_e(c["claim"])} — {_e(c["evidence"])}</li>' for c in comparison["claims"])
    hole_cls = "bad" if coverage["holes"] else "good"
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>starsieve report: {_e(s['fov'])} field, V ≤ {s['mag_limit']}</title><style>{_CSS}</style></head><body>",
        f"<h1>Navigation catalog: {_e(s['fov'])} deg field, V ≤ {s['mag_limit']}, N<sub>B</sub> = {s['stars_per_fov']}</h1>",
        f"<p>Input: {_e(report['input']['source'])} ({report['input']['stars']} stars, sha256 "
        f"<code>{_e(report['input']['sha256'][:16])}…</code>); {p['samples']} random boresights, seed {p['seed']}, "
        f"epoch {p['epoch_yr']}; statistics over {p['stats_samples']} independent boresights. "
        f"starsieve {_e(report['versions']['starsieve'])}.</p>",
        "<div class='summary'>",
        f"<div>stars<b>{last['stars']}</b></div>",
        f"<div>stars per field (circle)<b>{last['fov']['circumscribed']['min']}–{last['fov']['circumscribed']['max']}</b></div>",
        f"<div>true field at random roll<b>{rect['min']}–{rect['max']}</b></div>",
        f"<div>P(≥ {s['min_stars']}) in the true field<b>{100 * rect['p_at_least_min_stars']:.3f}%</b></div>",
        f"<div>fewest over {coverage['boresights']} × {coverage['rolls']} attitudes"
        f"<b class='{hole_cls}'>{coverage['fewest']}</b></div>",
        f"<div>pair database<b>{last['pair_database']['entries']} pairs</b></div>",
        _tier_box(report.get("verification")),
        _certificate_box(report.get("certificate"), s["min_stars"]),
        "</div>",
        "<h2>Screening steps</h2>",
        "<p>Stars per circumscribed field after each step (seed 000 Table 1" +
        (", paper's figures in brackets" if paper else "") + "):</p>",
        _step_table(report, "circumscribed", paper),
        "<p>The same counted in the true rectangle at a uniformly random roll:</p>",
        _step_table(report, "rectangle", False),
        "<p>Check rounds:</p>", rounds,
        _figure("fields_per_step.png", "Stars per field after each step, in the circumscribed circle, the inscribed "
                "circle and the true rectangle at random roll (seed 000 fig. 7); dotted: the paper's modes."),
        f"<h2>The field at RA {p['boresight_deg'][0]}, Dec {p['boresight_deg'][1]}</h2>",
        _around_table(report, paper and tuple(p["boresight_deg"]) == PAPER["boresight"]),
        _figure("around_boresight.png", "Stars around the chosen boresight after each step, with the circumscribed "
                "circle and the true field at roll 0 (seed 000 fig. 8)."),
        "<h2>On the sky</h2>",
        _figure("boresights.png", "The random boresights of the build (seed 000 fig. 2), Mollweide equal-area."),
        _figure("catalog_sky.png", "The navigation catalog, dots sized by brightness."),
        _figure("coverage.png", f"Fewest stars the true field holds over 12 rolls at each direction of a "
                f"{coverage['grid_deg']:g} deg RA/Dec grid ({coverage['boresights']} directions); crosses mark holes "
                "below the matcher's minimum."),
        "<p>Worst directions (RA, Dec, fewest stars): " +
        "; ".join(f"({a:.2f}, {b:.2f}): {c}" for a, b, c in coverage["worst"]) + ".</p>",
        _certificate_section(report.get("certificate")),
        f"<h2>The sky partition (seed 001), level {mesh_level}</h2>",
        _figure("mesh_sphere.png", "The octahedral latitude/longitude mesh on the sphere (seed 001 fig. 2)."),
        _figure("mesh_radec.png", "The same mesh in the RA/Dec plane (seed 001 figs. 3, 5)."),
        _figure("octant_codes.png", "One octant at level 3 with each cell's 2-D code (seed 001 fig. 7)."),
        f"<p>Partition comparison ({comparison['parameters']['boresights']} random fields at random roll, "
        f"levels {', '.join(map(str, comparison['parameters']['levels']))}; "
        "<code>starsieve mesh compare</code> gives the full one):</p>",
        "<p>8 × 8 deg field:</p>", _comparison_table(comparison, "8x8"),
        "<p>15 × 15 deg field:</p>", _comparison_table(comparison, "15x15"),
        f"<ul>{verdicts}</ul>",
        _methods_section(methods, s["min_stars"]) if methods else "",
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def _identify_section(ident):
    """Catalogs ranked by what the solvers identify (from ``starsieve identify`` output), with its figures."""
    p = ident["parameters"]
    parts = ["<h2>Identification on simulated frames</h2>",
             f"<p>{p['frames']} frames from the full source catalog ({p['truth_stars']} stars to the detection "
             f"reach), camera {p['camera']['fov_x_deg']:g}° on {p['camera']['width_px']} × "
             f"{p['camera']['height_px']} px, detection limit {p['camera']['detection_limit_mag']:g}, centroid noise "
             f"{p['camera']['centroid_noise_px']:g} px, {p['detection']['false_stars']:g} false stars a frame. "
             "Available: solved with every id right and the boresight within 0.05°; unsolved frames with the "
             "catalog stars they held.</p>",
             ranking_table(ident).html(),
             _figure("identify_size.png", "Availability against catalog size, per catalog and solver."),
             _figure("identify_failures.png", "The attitudes not identified, on the sky.")]
    if ident.get("sweeps"):
        parts.append(_figure("identify_sweeps.png", "Availability across centroid noise, false stars, detection "
                                                    "limit and focal-length error."))
    return "\n".join(parts)


def _calibration_section(cam):
    """The camera a build was made for, as ``starsieve calibrate`` found it (or as a hand-written camera file
    gives it: what it does not say is left out), with its figures."""
    s, b, fit = cam.get("sigma", {}), cam["band"], cam.get("fit", {})

    def pm(value, key, fmt):
        return f"{value:{fmt}}" + (f" ± {s[key]:.{fmt[-2]}f}" if key in s else "")

    rows = [[_e(i["image"]), f"{i['ra_deg']:.4f}", f"{i['dec_deg']:+.4f}", f"{i['roll_deg']:.3f}", str(i["matches"]),
             f"{i['rms_px']:.3f}"] for i in cam.get("images", [])]
    dist = ", ".join(f"k{t[-1]} " + pm(cam[t], t, "+.4f") for t in fit.get("terms", [])) or "none fitted"
    if not fit.get("terms") and (cam["k1"] or cam["k2"]):
        dist = f"k1 {cam['k1']:+.4f}, k2 {cam['k2']:+.4f} (given)"
    rms = (f"; RMS {fit['rms_pinhole_px']:.3f} px per axis as a pinhole, {fit['rms_px']:.3f} px fitted"
           if "rms_px" in fit and "rms_pinhole_px" in fit else "")
    color = f"{b['color_term']:+.3f}" + (f" ± {b['sigma_color_term']:.3f}" if "sigma_color_term" in b else "")
    over = f", RMS {b['rms_mag']:.3f} mag over {b['stars']} stars" if "rms_mag" in b and "stars" in b else ""
    source = cam.get("catalog", {}).get("source", "")
    origin = (f"Calibrated from {len(cam['images'])} of its own images against {_e(source)}" if cam.get("images")
              else "As its camera file gives it")
    parts = ["<h2>The camera</h2>",
             f"<p>{origin}: focal length {pm(cam['focal_px'], 'focal_px', '.2f')} px (field {cam['fov_x_deg']:.4f}° × "
             f"{cam['fov_y_deg']:.4f}°), principal point ({pm(cam['principal_point_px'][0], 'cx_px', '+.2f')}, "
             f"{pm(cam['principal_point_px'][1], 'cy_px', '+.2f')}) px, distortion {dist}{rms}. Band: instrument "
             f"magnitude = {b['zero_point']:.3f} + V {color} (B-V){over}. Half the stars of band magnitude "
             f"{cam['detection_limit_mag']:.2f} are found; centroid noise {cam['centroid_noise_px']:.3f} px.</p>"]
    if rows:
        parts.append(_table(["image", "RA °", "Dec °", "roll °", "stars", "RMS px"], rows))
    if cam.get("calibration"):
        parts += [_figure("calibration_residuals.png", "Residuals across the detector after the fit."),
                  _figure("calibration_band.png", "The band: instrument magnitude - V against colour."),
                  _figure("calibration_detection.png", "Catalog stars found, against their band magnitude.")]
    return "\n".join(parts)


def report_files(record, catalog, mesh=None, methods=None, progress=None, identify=None):
    """{relative name: bytes}: report.html and figures/*.png of a build (``mesh``: the mesh geometry to draw,
    default the record's; ``methods``: a compare.json record, ``identify``: an identify.json record)."""
    mesh = mesh or record["mesh"]
    figs = draw_figures(record, catalog, mesh, progress)
    if methods:
        figs["size_vs_coverage.png"] = figures.figure_bytes(figures.size_vs_coverage, methods, _sensor(methods))
    if identify:
        for name, draw in figures.identify_figures().items():
            if name != "identify_sweeps.png" or identify.get("sweeps"):
                figs[name] = figures.figure_bytes(draw, identify)
    cam = record.get("camera")
    if cam and cam.get("calibration"):
        for name, draw in figures.calibration_figures().items():
            figs[name] = figures.figure_bytes(draw, cam)
    page = render_page(record, record["coverage"], record["partitions"], mesh["level"], methods).encode("utf-8")
    if cam:
        page = page.replace(b"</body></html>", _calibration_section(cam).encode("utf-8") + b"\n</body></html>")
    if identify:
        page = page.replace(b"</body></html>", _identify_section(identify).encode("utf-8") + b"\n</body></html>")
    return {"report.html": page, **{f"figures/{k}": v for k, v in figs.items()}}
