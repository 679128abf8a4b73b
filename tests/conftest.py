from pathlib import Path

import numpy as np
import pytest

import starsieve

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
HIP = DATA / "hip_main.dat.gz"
BSC5 = DATA / "bsc5_xplanet.txt"
BIGSKY = DATA / "bigsky.0.4.0.stars.mag11.parquet"


def need(path):
    return pytest.mark.skipif(not path.exists(), reason=f"{path.name} not present (../shared/data)")


def sky(ra, dec, vmag, ids=None):
    """A hand-made catalog."""
    return starsieve.Catalog.from_columns(ra_deg=np.asarray(ra, float) % 360.0, dec_deg=dec, vmag=vmag,
                                          id=ids, epoch_yr=2000.0)


@pytest.fixture(scope="session")
def embedded_j2000():
    return starsieve.propagate(starsieve.read_embedded(), 2000.0)


def cli(*args):
    """Run the CLI in this process: (exit code, stdout, stderr). An escaping exception fails the test."""
    import contextlib
    import io

    from starsieve.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


BUILD_ARGS = ("--samples", "20000", "--stats-samples", "5000")


@pytest.fixture(scope="session")
def built(tmp_path_factory):
    """One build of the embedded catalog with its report, shared by the tests that only read it:
    (directory, what the build printed)."""
    pytest.importorskip("matplotlib")
    out = tmp_path_factory.mktemp("build") / "out"
    code, stdout, stderr = cli("build", *BUILD_ARGS, "--out", out, "--report")
    assert code == 0, stderr
    return out, stdout


@pytest.fixture
def built_copy(built, tmp_path):
    """A copy of the shared build that a test may change."""
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(built[0], d)
    return d
