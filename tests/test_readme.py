"""What the README promises, run: its first screen, its code blocks, and the golden default build."""

import doctest
import json
import re
from pathlib import Path

import pytest

from conftest import cli

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
DOCS = {p.name: p.read_text() for p in sorted((ROOT / "docs").glob("*.md"))}
GOLDEN = json.loads((ROOT / "tests" / "golden" / "default_build.json").read_text())


def blocks(lang, text=README):
    return re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)


PYTHON_BLOCKS = [(f"README.md block {k}", b) for k, b in enumerate(blocks("python"))] + \
    [(f"docs/{name} block {k}", b) for name, text in DOCS.items() for k, b in enumerate(blocks("python", text))]


@pytest.fixture(scope="module")
def default_build(tmp_path_factory, monkeypatch_module):
    """The README's first command, as a user runs it: ``starsieve build --out out`` in a fresh folder."""
    d = tmp_path_factory.mktemp("readme")
    monkeypatch_module.chdir(d)
    code, out, err = cli("build", "--out", "out")
    assert code == 0, err
    return d / "out", out


@pytest.fixture(scope="module")
def monkeypatch_module():
    mp = pytest.MonkeyPatch()
    yield mp
    mp.undo()


def test_the_first_screen_has_two_setup_commands():
    first = blocks("sh")[0].strip().splitlines()
    assert first == ["pip install . && starsieve build --out out", "pip install '.[test]' && python -m pytest"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "pip install '.[test]' && python -m pytest" in ci


def test_the_first_command_prints_what_the_readme_shows(default_build):
    _, out = default_build
    shown = re.search(r"prints, in about \d+ s:\n\n```\n(.*?)```", README, flags=re.S).group(1)
    assert out == shown


def test_the_default_build_is_the_golden_one(default_build):
    d, _ = default_build
    csv = (d / "catalog.csv").read_bytes()
    ids = sorted(int(r.split(",")[0]) for r in csv.decode().splitlines()[1:])
    assert len(ids) == GOLDEN["stars"]
    assert ids == GOLDEN["ids"], "the default build's stars changed: if intended, run scripts/update_golden.py"
    # the bytes themselves (positions to their last printed digit) are compared on this machine only:
    # test_cli.py::test_build_is_byte_reproducible


@pytest.mark.parametrize("where,block", PYTHON_BLOCKS, ids=[w for w, _ in PYTHON_BLOCKS])
def test_every_python_block_runs_as_shown(where, block):
    """The README's and the docs' python blocks, run as doctests."""
    test = doctest.DocTestParser().get_doctest(block, {}, where, where.split()[0], 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0 and runner.tries > 0


def test_the_package_doctest_runs():
    import starsieve

    assert doctest.testmod(starsieve).failed == 0


def test_the_shipped_partition_table_is_the_computed_one():
    from importlib.resources import files

    from starsieve.evaluation.record import SHIPPED_PARTITIONS, partition_table

    shipped = json.loads(files("starsieve.data").joinpath(SHIPPED_PARTITIONS).read_text())
    computed = json.loads(partition_table(0))
    # made on another machine: counts and keys exactly, floats to a few ulps (libm's last digit differs between
    # hosts); regenerate with scripts/update_golden.py
    assert_same_numbers(shipped, computed, rel=1e-9)


def assert_same_numbers(a, b, rel, where="table"):
    """``a`` equals ``b`` key for key and item for item, floats within ``rel``, everything else exactly."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same_numbers(a[k], b[k], rel, f"{where}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same_numbers(x, y, rel, f"{where}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, (int, float)) and isinstance(b, (int, float)), where
        assert b == pytest.approx(a, rel=rel, abs=1e-12), where
    else:
        assert a == b, where


def test_the_shipped_table_check_tells_a_last_digit_from_a_real_change():
    table = {"rows": [{"cells": 8, "sd_over_mean": 0.3774462224855814}]}
    assert_same_numbers(table, {"rows": [{"cells": 8, "sd_over_mean": 0.3774462224855813}]}, rel=1e-9)
    for changed in ({"rows": [{"cells": 9, "sd_over_mean": 0.3774462224855814}]},
                    {"rows": [{"cells": 8, "sd_over_mean": 0.3775}]}, {"rows": []}):
        with pytest.raises(AssertionError):
            assert_same_numbers(table, changed, rel=1e-9)


def test_the_readme_is_short_and_links_only_pages_that_exist():
    lines = README.splitlines()
    assert len(lines) < 200
    for target in re.findall(r"\]\((docs/[^)#]+)", README):
        assert (ROOT / target).is_file(), target
    assert len(PYTHON_BLOCKS) >= 2
