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
