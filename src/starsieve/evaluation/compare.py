"""Selection methods side by side on one base catalog and sensor.

Every method chooses from the same base (steps 1-2 of seed 000). For each:
stars; stars per field in the circumscribed circle and in the true rectangle
at random roll (min, mean, sd, coefficient of variation, P(count >= k));
the fewest stars the true field holds anywhere (deterministic search, see
:mod:`starsieve.evaluation.true_field`); pair-database entries and bytes; and
the time the method took. Also the convergence of the Monte Carlo union on
the exact set.
"""

from __future__ import annotations

import time

import numpy as np

from ..sky.geometry import random_boresights
from ..screening.methods import METHODS, select
from .true_field import worst_true_field
from ..screening.pipeline import rngs_for
from .record import stats_boresights
from .statistics import field_counts, pair_database
from ..screening.steps import close_pairs, magnitude_limit

__all__ = ["compare_methods", "convergence", "markdown_table", "convergence_table", "base_catalog",
           "size_vs_coverage_figure"]


def base_catalog(catalog, sensor, pair_policy="fainter-of-pair"):
    """Steps 1-2: the catalog every method chooses from."""
    return close_pairs(magnitude_limit(catalog, sensor.mag_limit).catalog, sensor.min_sep_deg, pair_policy).catalog


def _shape_stats(counts, sensor):
    c = np.asarray(counts)
    mean = float(c.mean())
    return {"min": int(c.min()), "max": int(c.max()), "mean": round(mean, 3), "sd": round(float(c.std()), 3),
            "cv": round(float(c.std()) / mean, 4) if mean else None,
            "p_at_least": {str(k): round(float(np.mean(c >= k)), 6) for k in range(1, sensor.stars_per_fov + 1)}}


def evaluate(name, step, seconds, sensor, ra, dec, roll, search, base_rect):
    """The comparison row of one method's catalog; ``base_rect`` are the base catalog's true-field counts."""
    cat = step.catalog
    counts = field_counts(cat, sensor, ra, dec, roll)
    # where the base itself holds fewer than min_stars no method can do better: the
    # shortfall counts the fields below min(min_stars, what the base holds)
    shortfall = np.mean(counts["rectangle"] < np.minimum(sensor.min_stars, base_rect))
    fewest, worst = worst_true_field(cat, sensor, **search)
    pdb = pair_database(cat, sensor)
    return {"method": name, "stars": len(cat), "seconds": round(seconds, 3), "record": step.record,
            "circumscribed": _shape_stats(counts["circumscribed"], sensor),
            "rectangle": _shape_stats(counts["rectangle"], sensor),
            "true_field_shortfall": round(float(shortfall), 6),
            "true_field_fewest": fewest, "true_field_worst": worst[:5],
            "pair_database": {"entries": pdb["entries"], "bytes": pdb["bytes"]}}


def convergence(base, sensor, exact_ids, samples=(10**3, 10**4, 10**5, 10**6, 10**7), seed=0):
    """Size of the Monte Carlo union at each M, and whether it lies inside the exact set."""
    rows = []
    exact = set(int(i) for i in exact_ids)
    for m in samples:
        ra, dec = random_boresights(rngs_for(seed)[0], int(m))
        t = time.perf_counter()
        mc = select("mc", base, sensor, ra, dec).catalog
        ids = set(int(i) for i in mc.id)
        rows.append({"samples": int(m), "stars": len(mc), "seconds": round(time.perf_counter() - t, 3),
                     "subset_of_exact": ids <= exact, "missing_from_exact": len(exact - ids)})
    return rows


def compare_methods(catalog, sensor, methods=METHODS, samples=100_000, seed=0, stats_samples=100_000,
                    pair_policy="fainter-of-pair", search=None, extra=(("greedy-cover", {"min_stars": 5,
                                                                                         "shape": "inscribed"}),),
                    convergence_samples=(10**3, 10**4, 10**5, 10**6, 10**7)):
    """The side-by-side comparison as a JSON-ready dict."""
    search = dict(search or {"grid_deg": 1.0, "roll_step_deg": 7.5})
    base = base_catalog(catalog, sensor, pair_policy)
    ra_b, dec_b = random_boresights(rngs_for(seed)[0], int(samples))
    ra, dec, roll = stats_boresights(seed, stats_samples)
    base_rect = field_counts(base, sensor, ra, dec, roll)["rectangle"]
    rows, exact_ids = [], None
    runs = [(m, m, {}) for m in methods]
    runs += [(f"{m} ({', '.join(f'{k}={v}' for k, v in opts.items())})", m, opts) for m, opts in extra]
    for label, method, opts in runs:
        t = time.perf_counter()
        step = select(method, base, sensor, ra_b, dec_b, **opts)
        seconds = time.perf_counter() - t
        if method == "exact":
            exact_ids = step.catalog.id
        rows.append(evaluate(label, step, seconds, sensor, ra, dec, roll, search, base_rect))
    out = {"parameters": {"samples": int(samples), "seed": seed, "stats_samples": int(stats_samples),
                          "pair_policy": pair_policy, "base_stars": len(base), "true_field_search": search,
                          "methods": [r["method"] for r in rows]},
           "rows": rows}
    if exact_ids is not None and convergence_samples:
        out["convergence"] = convergence(base, sensor, exact_ids, convergence_samples, seed)
        out["exact_stars"] = len(exact_ids)
    return out


def markdown_table(result, min_stars):
    """The comparison as a Markdown table."""
    k = str(min_stars)
    lines = [f"| method | stars | circle min / mean / CV | true field min / mean / CV | P(≥ {k}) true field | "
             f"short of min({k}, base) | fewest, any attitude | pair db entries | time |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in result["rows"]:
        c, t = r["circumscribed"], r["rectangle"]
        lines.append(f"| {r['method']} | {r['stars']} | {c['min']} / {c['mean']:.1f} / {c['cv']:.3f} | "
                     f"{t['min']} / {t['mean']:.1f} / {t['cv']:.3f} | {100 * t['p_at_least'][k]:.3f}% | "
                     f"{100 * r['true_field_shortfall']:.3f}% | {r['true_field_fewest']} | "
                     f"{r['pair_database']['entries']} | {r['seconds']:.2f} s |")
    return "\n".join(lines)


def convergence_table(result):
    rows = ["| M | Monte Carlo stars | inside the exact set | exact stars |", "|---:|---:|---|---:|"]
    for c in result.get("convergence", []):
        rows.append(f"| {c['samples']:.0e} | {c['stars']} | {'yes' if c['subset_of_exact'] else 'NO'} | "
                    f"{result['exact_stars']} |")
    return "\n".join(rows)


def size_vs_coverage_figure(result, sensor, path):
    """Catalog size against coverage, one point per method: the fewest stars the true field
    holds at any attitude (left) and the share of random attitudes holding min_stars (right)."""
    from ..report.figures import _plt, _save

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
