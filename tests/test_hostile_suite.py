"""The hostile suite (scripts/hostile_suite.py) end to end: every case ends as it may, in a fresh process."""

import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def test_the_hostile_suite_passes(tmp_path, capsys):
    pytest.importorskip("astropy")
    spec = importlib.util.spec_from_file_location("hostile_suite",
                                                  Path(__file__).resolve().parents[1] / "scripts" / "hostile_suite.py")
    suite = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(suite)
    code = suite.main(["--keep", str(tmp_path / "work")])
    out = capsys.readouterr().out
    assert code == 0 and "0 failed" in out, out[-3000:]
