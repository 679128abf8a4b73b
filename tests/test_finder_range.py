"""The star finder reads a frame of doubles whatever its units: the frame times any factor, plus any offset,
gives the same stars (the C finder's rows are floats, so a double frame is read into its own range first; sep
the same), and a frame it cannot take is refused by name."""

import numpy as np
import pytest

from conftest import DATA, cli
from starsieve.images.read import read_image
from starsieve.images.stars import StarFinder

REAL = sorted((DATA / "real_images").glob("*.tiff")) if (DATA / "real_images").is_dir() else []


def synthetic_frame(seed=0):
    """A 16-bit-like frame of 30 Gaussian stars over a sky of 1000 with noise of 12."""
    rng = np.random.default_rng(seed)
    h, w = 240, 320
    y, x = np.mgrid[0:h, 0:w]
    img = rng.normal(1000.0, 12.0, (h, w))
    for cx, cy, f in zip(rng.uniform(10, w - 10, 30), rng.uniform(10, h - 10, 30), rng.uniform(2e3, 5e4, 30)):
        img += f / (2 * np.pi * 1.3 ** 2) * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * 1.3 ** 2))
    return np.round(img).clip(0, 65535)


@pytest.mark.parametrize("engine", ["c", "sep"])
@pytest.mark.parametrize("scale, offset", [(1e35, 0.0), (1e300, 0.0), (1e-300, 0.0), (1.0, 1e15), (3e-7, -5.0)])
def test_a_double_frame_finds_the_same_stars_at_any_scale_and_offset(engine, scale, offset):
    if engine == "sep":
        pytest.importorskip("sep")
    px = synthetic_frame()
    finder = StarFinder(engine=engine)
    base = finder.find(px)
    got = finder.find(px * scale + offset)
    assert len(base) >= 20 and len(got) == len(base)
    assert np.abs(got.x - base.x).max() < 1e-5 and np.abs(got.y - base.y).max() < 1e-5
    assert np.allclose(got.flux / base.flux, scale, rtol=1e-6)
    assert got.background_rms == pytest.approx(base.background_rms * scale, rel=1e-6)
    assert got.background == pytest.approx(base.background * scale + offset, rel=1e-9, abs=abs(offset) * 1e-15)


def test_the_c_finder_on_doubles_finds_what_it_finds_on_the_integers():
    px = synthetic_frame(1)
    ints, doubles = StarFinder().find(px.astype(np.uint16)), StarFinder().find(px)
    assert len(ints) == len(doubles) and np.abs(ints.x - doubles.x).max() < 1e-6


def test_a_frame_whose_light_no_double_holds_is_refused_by_name():
    px = synthetic_frame() * 1e290
    px[100:106, 100:106] = 1.7e308
    with pytest.raises(Exception, match="past what a double holds"):
        StarFinder().find(px)


@pytest.mark.skipif(not REAL, reason="../shared/data/real_images not present")
@pytest.mark.parametrize("scale, offset", [(1.0, 0.0), (1e35, 0.0), (1e300, 0.0), (1e-300, 0.0), (1.0, 1e15)])
def test_a_real_image_as_a_64_bit_fits_gives_the_tiffs_stars(tmp_path, scale, offset):
    fits = pytest.importorskip("astropy.io.fits")
    tiff = read_image(REAL[0])
    fits.PrimaryHDU((tiff.pixels.astype(np.float64) * scale + offset)).writeto(tmp_path / "real.fits")
    assert read_image(tmp_path / "real.fits").pixels.dtype == np.float64
    for name, path in (("tiff", REAL[0]), ("fits", tmp_path / "real.fits")):
        code, _, err = cli("centroids", path, "--out", tmp_path / f"{name}.csv")
        assert code == 0, err
    a, b = (np.loadtxt(tmp_path / f"{n}.csv", delimiter=",", skiprows=1, usecols=(1, 2)) for n in ("tiff", "fits"))
    assert len(a) == len(b) == 50 and np.abs(a - b).max() < 1e-3  # the CSV's digits
