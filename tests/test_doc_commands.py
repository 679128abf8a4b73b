"""Every fenced shell command of the README and the docs, run as a user types it: each block in a fresh
folder (beside it ``../shared/data``, the data folder, where it exists), its commands in order, each to the
exit code its comment states ("# exit 1: ..."), else 0. A block that reads the data folder or a named
catalog is skipped without it. ``pip install`` is the reader's, not the test's, and the test command is this
suite itself: both are left out."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
NEEDS_DATA = re.compile(r"\.\./shared/data|--catalog (hipparcos|bsc5|bigsky)\b")

pytestmark = pytest.mark.slow  # about 3 minutes: python -m pytest -m slow (and .ci/run)


def commands(block):
    """(command, expected exit code) of a block: continued lines joined, pip's part and the suite left out."""
    out = []
    for line in block.replace("\\\n", " ").splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        line = re.sub(r"^pip install \S+\s*(&&\s*)?", "", line)
        if not line or line.startswith("python -m pytest"):
            continue
        code = re.search(r"#\s*exit (\d+)", line)
        out.append((line, int(code.group(1)) if code else 0))
    return out


BLOCKS = [(f"{page.relative_to(ROOT)} block {k}", block) for page in PAGES
          for k, block in enumerate(re.findall(r"```sh\n(.*?)```", page.read_text(), flags=re.S))]


def test_the_pages_hold_blocks_to_run():
    names = {w.split(" block")[0] for w, b in BLOCKS if commands(b)}
    assert {"README.md", "docs/images.md", "docs/camera.md", "docs/small_catalogs.md"} <= names
    assert commands("pip install . && starsieve build --out out\npip install '.[test]' && python -m pytest\n") == \
        [("starsieve build --out out", 0)]
    assert commands("starsieve certify nav   # exit 0: proved\nstarsieve build \\\n  --out x  # exit 1\n") == \
        [("starsieve certify nav   # exit 0: proved", 0), ("starsieve build    --out x  # exit 1", 1)]


@pytest.mark.parametrize("where, block", BLOCKS, ids=[w for w, _ in BLOCKS])
def test_every_fenced_command_runs_as_typed(where, block, tmp_path):
    if NEEDS_DATA.search(block) and not DATA.is_dir():
        pytest.skip(f"{where} reads ../shared/data, which is not here")
    work = tmp_path / "work"
    work.mkdir()
    if DATA.is_dir():
        (tmp_path / "shared").mkdir()
        (tmp_path / "shared" / "data").symlink_to(DATA)
    shell = f'starsieve() {{ "{sys.executable}" -m starsieve "$@"; }}\n'
    env = {k: v for k, v in __import__("os").environ.items() if k != "STARSIEVE_DATA"}
    for command, expected in commands(block):
        run = subprocess.run(["bash", "-c", shell + command], cwd=work, capture_output=True, text=True, env=env)
        assert run.returncode == expected, f"{where}: {command}\n{run.stderr[-2000:]}"
        assert "Traceback" not in run.stderr and "internal error" not in run.stderr, f"{where}: {command}"
