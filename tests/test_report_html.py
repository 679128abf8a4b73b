import json
import re
import struct

import pytest

from starsieve.cli import main
from starsieve.report.page import FIGURES

pytest.importorskip("matplotlib")


def png_size(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    d = tmp_path_factory.mktemp("rep")
    assert main(["build", "--out", str(d), "--samples", "5000", "--stats-samples", "3000", "--report"]) == 0
    return d


def test_every_figure_is_a_real_image_the_page_shows(built):
    page = (built / "report.html").read_text()
    for name in FIGURES:
        data = (built / "figures" / name).read_bytes()
        w, h = png_size(data)
        assert 500 <= w <= 2000 and 400 <= h <= 1200, (name, w, h)
        assert 20_000 < len(data) < 2_000_000, name
        assert f'src="figures/{name}"' in page
    # offline: no scripts, no remote resources
    assert "<script" not in page and not re.search(r'(src|href)="https?:', page)


def test_page_tables_carry_the_reports_numbers(built):
    page = (built / "report.html").read_text()
    rep = json.loads((built / "report.json").read_text())
    for st in rep["steps"]:
        c = st["fov"]["circumscribed"]
        assert f"<td>{st['stars']} " in page or f"<td>{st['stars']}<" in page
        assert f"{c['min']}-{c['max']}" in page
        assert f"{100 * c['share_below_31']:.2f}%" in page
        assert f"<td>{st['around']['rectangle']}</td>" in page
    for r in rep["rounds"]:
        assert " → ".join(map(str, r["stars"])) in page
    assert "does not hold" in page  # the partition verdicts


def test_report_command_reproduces_the_build(built, capsys):
    before = {n: (built / "figures" / n).read_bytes() for n in FIGURES}
    assert main(["report", str(built)]) == 0
    assert "wrote" in capsys.readouterr().out
    after = {n: (built / "figures" / n).read_bytes() for n in FIGURES}
    assert before == after  # same inputs and seed: byte-identical figures


def test_report_refuses_a_directory_whose_catalog_it_cannot_reproduce(built, tmp_path, capsys):
    rep = json.loads((built / "report.json").read_text())
    rep["outputs"]["catalog.csv"]["sha256"] = "0" * 64
    (tmp_path / "report.json").write_text(json.dumps(rep))
    assert main(["report", str(tmp_path)]) == 2
    assert "different catalog" in capsys.readouterr().err
    assert not (tmp_path / "report.html").exists()
    assert main(["report", str(tmp_path / "nowhere")]) == 2


def test_report_adds_the_methods_comparison_of_its_directory(built):
    assert main(["compare", "--out", str(built), "--methods", "mc,lattice", "--samples", "5000",
                 "--stats-samples", "3000", "--convergence", ""]) == 0
    assert main(["report", str(built)]) == 0
    page = (built / "report.html").read_text()
    rep = json.loads((built / "compare.json").read_text())
    assert "Selection methods side by side" in page and 'src="figures/size_vs_coverage.png"' in page
    w, h = png_size((built / "figures" / "size_vs_coverage.png").read_bytes())
    assert w > 500 and h > 300
    for r in rep["rows"]:
        assert f"<td>{r['method']}</td><td>{r['stars']}</td>" in page
