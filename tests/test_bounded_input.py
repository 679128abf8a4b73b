"""Input that would take memory without a bound is refused first: a catalog without ids that lists one star
many times (its close pairs grow as the square of the copies), and a CSV whose header names nothing asked
for, refused before its rows are read."""

import numpy as np
import pytest

from conftest import cli, sky
from starsieve.errors import CatalogFormatError
from starsieve.io.readers.csvfile import read_csv


def one_error_line(code, err):
    assert code == 2 and err.startswith("starsieve: error: ") and len(err.strip().splitlines()) == 1, err


def test_twenty_thousand_copies_of_one_line_are_refused_at_the_second(tmp_path):
    p = tmp_path / "copies.csv"
    p.write_text("ra_deg,dec_deg,vmag\n" + "10.0,20.0,3.0\n" * 20_000)
    code, _, err = cli("build", "--samples", "2000", "--stats-samples", "200", "--source-epoch", "2000",
                       "--catalog", p, "--out", tmp_path / "o")
    one_error_line(code, err)
    assert "line 3: field ra_deg, dec_deg is '10.0, 20.0': repeats the position of line 2" in err
    assert not (tmp_path / "o").exists()


def test_a_million_copies_do_not_pass_stats(tmp_path):
    p = tmp_path / "copies.csv"
    p.write_text("ra_deg,dec_deg,vmag\n1.0,2.0,4.0\n" + "33.5,-12.25,5.0\n" * 1_000_000)
    code, _, err = cli("stats", p, "--source-epoch", "2000", "--stats-samples", "100")
    one_error_line(code, err)
    assert "line 4" in err and "repeats the position of line 3" in err


def test_two_entries_at_one_place_with_ids_are_two_stars():
    """BSC5 and Big Sky list a few components at one position under their own ids: kept, as the close pairs
    then treat them."""
    cat = sky([10.0, 10.0, 50.0], [20.0, 20.0, -5.0], [3.0, 4.0, 5.0], ids=[7, 8, 9])
    assert len(cat) == 3


def test_a_header_that_names_nothing_asked_for_is_refused_before_the_rows(tmp_path):
    p = tmp_path / "bad.csv"
    # the third line is no CSV record of the header's width: read, it would be the error named
    p.write_text("alpha,delta,brightness\n1,2,3\n1,2\n" + "4,5,6\n" * 1000)
    with pytest.raises(CatalogFormatError, match=r"\(header\): no column for ra_deg"):
        read_csv(p, epoch_yr=2000.0)
    with pytest.raises(CatalogFormatError, match="no column 'RA' for ra_deg"):
        read_csv(p, columns={"ra_deg": "RA"}, epoch_yr=2000.0)
    good = tmp_path / "good.csv"
    good.write_text("alpha,delta,brightness\n1,2,3\n4,5,6\n")
    cat = read_csv(good, columns={"ra_deg": "alpha", "dec_deg": "delta", "vmag": "brightness"}, epoch_yr=2000.0)
    assert np.allclose(cat.ra_deg, [1, 4])
