import html
import json
import re
import struct

import pytest

from conftest import cli
from starsieve.report.page import FIGURES

pytest.importorskip("matplotlib")


def png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_every_figure_is_a_real_image_the_page_shows(built):
    d = built[0]
    page = (d / "report.html").read_text()
    for name in FIGURES:
        data = (d / "figures" / name).read_bytes()
        w, h = png_size(data)
        assert 500 <= w <= 2000 and 400 <= h <= 1200, (name, w, h)
        assert 20_000 < len(data) < 2_000_000, name
        assert f'src="figures/{name}"' in page
    # offline: no scripts, no remote resources
    assert "<script" not in page and not re.search(r'(src|href)="https?:', page)


def test_page_tables_carry_the_reports_numbers(built):
    d = built[0]
    page = (d / "report.html").read_text()
    rep = json.loads((d / "report.json").read_text())
    for st in rep["steps"]:
        c = st["fov"]["circumscribed"]
        assert f"<td>{st['stars']} " in page or f"<td>{st['stars']}<" in page
        assert f"{c['min']}-{c['max']}" in page
        assert f"{100 * c['share_below_31']:.2f}%" in page
        assert f"<td>{st['around']['rectangle']}</td>" in page
    for r in rep["rounds"]:
        assert " → ".join(map(str, r["stars"])) in page
    assert "does not hold" in page  # the partition verdicts
    worst = rep["coverage"]["worst"][0]
    assert f"({worst[0]:.2f}, {worst[1]:.2f}): {worst[2]}" in page


def test_report_draws_from_the_record_alone_and_byte_identically(built, built_copy, monkeypatch):
    import starsieve.evaluation.record as record
    import starsieve.screening.pipeline as pipeline

    def forbidden(*a, **k):
        pytest.fail("report recomputed what the build stored")

    for mod, name in ((pipeline, "screen"), (record, "build_record"), (record, "catalog_statistics")):
        monkeypatch.setattr(mod, name, forbidden)
    code, out, err = cli("report", built_copy)
    assert code == 0, err and "wrote" in out
    for name in ["report.html", "manifest.json"] + [f"figures/{n}" for n in FIGURES]:
        assert (built_copy / name).read_bytes() == (built[0] / name).read_bytes(), name


def test_report_refuses_a_changed_build_and_writes_nothing(built_copy):
    csv = built_copy / "catalog.csv"
    lines = csv.read_text().splitlines(keepends=True)
    csv.write_text("".join(lines[:5] + lines[6:]))  # a star deleted by hand
    page = (built_copy / "report.html").read_bytes()
    code, _, err = cli("report", built_copy)
    assert code == 2 and f"{csv}: " in err and "differs from manifest.json" in err  # its size, before any hash
    assert (built_copy / "report.html").read_bytes() == page
    code, _, err = cli("report", built_copy / "nowhere")
    assert code == 2 and "not found" in err


def test_a_rebuild_without_report_leaves_no_old_report(built_copy):
    assert (built_copy / "report.html").exists()
    code, _, err = cli("build", "--samples", "2000", "--stats-samples", "500", "--out", built_copy)
    assert code == 0, err
    assert not (built_copy / "report.html").exists() and not (built_copy / "figures").exists()
    names = {p.name for p in built_copy.iterdir()}
    assert names == {"catalog.csv", "verify.csv", "report.json", "manifest.json"}


@pytest.mark.slow
def test_report_adds_a_methods_comparison(built_copy, tmp_path):
    cmp = tmp_path / "cmp"
    code, _, err = cli("compare", "--out", cmp, "--methods", "mc,lattice", "--samples", "5000", "--stats-samples",
                       "3000", "--convergence", "", "--search-grid", "3")
    assert code == 0, err
    assert cli("report", built_copy, "--compare", cmp)[0] == 0
    page = (built_copy / "report.html").read_text()
    rep = json.loads((cmp / "compare.json").read_text())
    assert "Selection methods side by side" in page and 'src="figures/size_vs_coverage.png"' in page
    fig = (built_copy / "figures" / "size_vs_coverage.png").read_bytes()
    w, h = png_size(fig)
    assert w > 500 and h > 300 and fig == (cmp / "size_vs_coverage.png").read_bytes()
    for r in rep["rows"]:
        assert f"<td>{r['method']}</td><td>{r['stars']}</td>" in page
    assert cli("report", built_copy, "--compare", built_copy)[0] == 2  # a build is not a comparison


def test_build_report_without_matplotlib_fails_before_any_work(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a))
    code, _, err = cli("build", "--report", "--out", tmp_path / "o")
    assert code == 2 and "build --report needs matplotlib: pip install 'starsieve[report]'" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_report_adds_an_identification_ranking(built_copy, tmp_path):
    ident = tmp_path / "id"
    code, _, err = cli("identify", "--frames", "100", "--no-sweeps", "--methods", "mc", "--solvers", "builtin",
                       "--samples", "5000", "--out", ident)
    assert code == 0, err
    assert cli("report", built_copy, "--identify", ident)[0] == 0
    page = (built_copy / "report.html").read_text()
    rep = json.loads((ident / "identify.json").read_text())
    assert "Identification on simulated frames" in page
    for r in rep["rows"]:
        assert f"<td>{html.escape(r['catalog'])}</td><td>{r['stars']}</td><td>{r['solver']}</td>" in page
    for name in ("identify_size.png", "identify_failures.png"):
        w, h = png_size((built_copy / "figures" / name).read_bytes())
        assert w > 500 and h > 300 and f'src="figures/{name}"' in page


def test_the_mesh_figures_draw_the_stored_geometry_not_the_core(built):
    """The build stores the mesh the report draws (level 3, every cell's corners and code); the report's
    modules call no core function (report/ imports no sky.mesh), and another level comes from the command."""
    import ast
    from pathlib import Path

    import numpy as np

    import starsieve
    from starsieve.sky.mesh import Mesh

    out, _ = built
    mesh = json.loads((out / "report.json").read_text())["mesh"]
    m = Mesh(3)
    ra, dec = m.vertices(np.arange(m.n_cells))
    assert mesh["level"] == 3 and np.allclose(mesh["ra_deg"], ra) and np.allclose(mesh["dec_deg"], dec)
    assert [tuple(c) for c in mesh["codes"][:2]] == [m.code(0), m.code(1)]
    for f in (Path(starsieve.__file__).parent / "report").glob("*.py"):
        imports = {n.module for n in ast.walk(ast.parse(f.read_text())) if isinstance(n, ast.ImportFrom)}
        assert not any(i and i.endswith(("sky.mesh", "_core")) for i in imports), f.name


def test_the_page_shows_the_verification_tier_the_build_stored(built):
    import json

    tier = json.loads((built[0] / "report.json").read_text())["verification"]
    page = (built[0] / "report.html").read_text()
    assert tier["stars"] > 0
    assert f"<div>verification tier, to V {tier['mag_limit']:.2f}<b>{tier['stars']} stars</b></div>" in page
