import gzip
import os

import numpy as np
import pytest

import starsieve
from starsieve import CatalogFormatError, load_catalog, read_bsc5, read_csv, read_hipparcos, read_parquet
from starsieve.io.readers.csvfile import parse_column_mapping

from conftest import BIGSKY, BSC5, HIP, need

# A real hip_main.dat record (HIP 1) to mutate field by field.
HIP1 = ("H|           1| |00 00 00.22|+01 05 20.4| 9.10| |H|000.00091185|+01.08901332| |   3.54|   -5.20|"
        "   -1.88|  1.32|  0.74|  1.39|  1.36|  0.81| 0.32|-0.07|-0.11|-0.24| 0.09|-0.01| 0.10|-0.01| 0.01|"
        " 0.34|  0| 0.74|     1| 9.643|0.020| 9.130|0.019| | 0.482|0.025|T|0.55|0.03|L| | 9.2043|0.0020|0.017|"
        " 87| | 9.17| 9.24|       | | | |          | |  | 1| | | |  |   |       |     |     |    |S| | |224700|"
        "B+00 5077 |          |          |0.66|F5          |S ")


def hip_line(**fields):
    h = HIP1.split("|")
    for k, v in fields.items():
        h[int(k[1:])] = v
    return "|".join(h)


def write(tmp_path, name, text, compress=False):
    p = tmp_path / name
    data = text.encode("latin-1")
    p.write_bytes(gzip.compress(data) if compress else data)
    return p


def test_hipparcos_record_fields(tmp_path):
    p = write(tmp_path, "hip.dat.gz", HIP1 + "\n" + hip_line(H1="      2", H8="180.5", H9="-89.9") + "\n",
              compress=True)
    cat = read_hipparcos(p)
    assert cat.id.tolist() == [1, 2]
    assert cat.ra_deg[0] == pytest.approx(0.00091185) and cat.dec_deg[0] == pytest.approx(1.08901332)
    assert cat.vmag[0] == 9.10 and cat.parallax_mas[0] == 3.54
    assert cat.pm_ra_mas_per_yr[0] == -5.20 and cat.pm_dec_mas_per_yr[0] == -1.88
    assert cat.bv[0] == 0.482 and cat.epoch_yr == 1991.25
    assert cat.dec_deg[1] == -89.9


def test_hipparcos_counts_entries_without_astrometry(tmp_path):
    p = write(tmp_path, "hip.dat", HIP1 + "\n" + hip_line(H1="      7", H8="   ", H9="  ") + "\n")
    cat = read_hipparcos(p)
    assert len(cat) == 1
    assert cat.notes[0]["kind"] == "no_astrometry" and cat.notes[0]["count"] == 1 and cat.notes[0]["ids"] == [7]


@pytest.mark.parametrize("fields, where", [
    ({"H8": "abc"}, r"line 2: field H8 \(RAdeg\) is 'abc': not a number"),
    ({"H8": "360.0"}, r"line 2: field ra_deg is 360.0: RA must lie in \[0, 360\)"),
    ({"H9": "-90.5"}, r"line 2: field dec_deg is -90.5: Dec must lie in \[-90, 90\]"),
    ({"H12": "x1"}, r"line 2: field H12 \(pmRA\) is 'x1'"),
    ({"H1": "12a"}, r"line 2: field H1 \(HIP\) is '12a'"),
    ({"H1": "12345678901234567890123"}, r"line 2: field H1 \(HIP\) is '12345678901234567890123': out of range"),
    ({"H5": "nan"}, r"line 2: field H5 \(Vmag\) is 'nan': not a finite number"),
    ({"H5": " inf"}, r"line 2: field H5 \(Vmag\) is 'inf': not a finite number"),
    ({"H6": "nan"}, r"line 2: field H6 \(VarFlag\) is 'nan': must be blank, 1, 2 or 3"),
    ({"H6": "inf"}, r"line 2: field H6 \(VarFlag\) is 'inf': must be blank, 1, 2 or 3"),
    ({"H12": "nan"}, r"line 2: field H12 \(pmRA\) is 'nan': not a finite number"),
    ({"H12": "1e30"}, r"line 2: field pm_ra_mas_per_yr is 1e\+30: proper motion must be blank or within"),
])
def test_hipparcos_bad_values_name_line_field_value(tmp_path, fields, where):
    p = write(tmp_path, "hip.dat", HIP1 + "\n" + hip_line(**fields) + "\n")
    with pytest.raises(CatalogFormatError, match=where) as e:
        read_hipparcos(p)
    assert e.value.line == 2 and str(p) in str(e.value)


def hip_fixed(**fields):
    """A record with fields replaced at their CDS width (right-aligned), as the distributed file has them."""
    h = HIP1.split("|")
    for k, v in fields.items():
        i = int(k[1:])
        h[i] = v.rjust(len(h[i]))[-len(h[i]):] if v.strip() else " " * len(h[i])
    return "|".join(h)


def _same_catalog(a, b):
    for name in ("id", "ra_deg", "dec_deg", "vmag", "bv", "pm_ra_mas_per_yr", "pm_dec_mas_per_yr", "parallax_mas",
                 "var_flag", "mult_flag"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), name
    assert a.notes == b.notes and len(a) == len(b)


def test_hipparcos_fixed_width_path_equals_the_line_reader(tmp_path):
    from starsieve.io.readers import hipparcos

    recs = [HIP1, hip_fixed(H1="2", H6="2", H59="C"), hip_fixed(H1="3", H8="", H9=""), hip_fixed(H1="4", H5=""),
            hip_fixed(H1="5", H37="", H11=""), hip_fixed(H1="6", H6="1", H8="359.99999999", H9="-89.99000000")]
    for compress in (False, True):
        p = write(tmp_path, f"hip{compress}.dat", "\n".join(recs) + "\n", compress=compress)
        fast = hipparcos._read_fixed_width(p)
        assert fast is not None
        _same_catalog(fast, hipparcos._read_lines(p))
        assert fast.id.tolist() == [1, 2, 5, 6] and fast.var_flag.tolist() == [0, 2, 0, 1]
        assert fast.mult_flag.tolist() == [0, 1, 0, 0] and np.isnan(fast.bv[2]) and np.isnan(fast.parallax_mas[2])
        assert fast.notes[0]["ids"] == [3] and fast.notes[1]["ids"] == [4]


@pytest.mark.parametrize("fields, where", [
    ({"H5": "nan"}, r"line 2: field H5 \(Vmag\) is 'nan': not a finite number"),
    ({"H8": "abc"}, r"line 2: field H8 \(RAdeg\) is 'abc': not a number"),
    ({"H6": "x"}, r"line 2: field H6 \(VarFlag\) is 'x': must be blank, 1, 2 or 3"),
    ({"H1": "0"}, r"line 2: field H1 \(HIP\) is '0': out of range"),
    ({"H12": "1e30"}, r"line 2: field pm_ra_mas_per_yr is 1e\+30: proper motion must be blank or within"),
])
def test_hipparcos_fixed_width_bad_values_go_to_the_line_reader(tmp_path, fields, where):
    from starsieve.io.readers import hipparcos

    p = write(tmp_path, "hip.dat", HIP1 + "\n" + hip_fixed(**fields) + "\n")
    if "H12" not in fields:  # a value the column path cannot take: the line reader names it
        assert hipparcos._read_fixed_width(p) is None
    with pytest.raises(CatalogFormatError, match=where) as e:
        read_hipparcos(p)
    assert e.value.line == 2


def test_hipparcos_malformed_line(tmp_path):
    p = write(tmp_path, "hip.dat", HIP1 + "\nH|1|2|3\n")
    with pytest.raises(CatalogFormatError, match="line 2: field record .*found 4"):
        read_hipparcos(p)


def test_truncated_gzip_is_an_error(tmp_path):
    data = gzip.compress(((HIP1 + "\n") * 50).encode())[:-30]
    p = tmp_path / "hip.dat.gz"
    p.write_bytes(data)
    with pytest.raises(CatalogFormatError, match="cannot be read"):
        read_hipparcos(p)


BSC = '# comment\n\n-16.7161  6.7525 -1.46 "  9Alp CMa" 2491  48915 151881\n 89.2641  2.5303  2.02 "Alp UMi" 424 8890 308\n'


def test_bsc5_fields(tmp_path):
    cat = read_bsc5(write(tmp_path, "bsc", BSC))
    assert cat.id.tolist() == [2491, 424]
    assert cat.ra_deg[0] == pytest.approx(6.7525 * 15) and cat.dec_deg[1] == 89.2641 and cat.vmag[0] == -1.46


@pytest.mark.parametrize("line, where", [
    ('-16.7161  6.7525 x1.46 "Sirius" 2491 1 1', r"line 3: field 3 \(Vmag\) is 'x1.46'"),
    ('-16.7161  24.5 -1.46 "Sirius" 2491 1 1', r"line 3: field 2 \(RA\) is '24.5'"),
    ('-96.7161  6.7 -1.46 "Sirius" 2491 1 1', r"line 3: field dec_deg is -96.7161"),
    ('-16.7161  6.7 -1.46 Sirius 2491 1 1', r"line 3: field record"),
    ('-16.7161  6.7 -1.46 "Sirius" 12345678901234567890123 1 1', r"line 3: field 5 \(HR\) is '1234567890123456789"),
    ('-16.7161  6.7 nan "Sirius" 2491 1 1', r"line 3: field 3 \(Vmag\) is 'nan': not a finite number"),
])
def test_bsc5_bad_lines(tmp_path, line, where):
    with pytest.raises(CatalogFormatError, match=where):
        read_bsc5(write(tmp_path, "bsc", "# c\n\n" + line + "\n"))


def test_csv_mapping_and_units(tmp_path):
    p = write(tmp_path, "c.csv", "HIP,RA_h,DE,V,plx\n5,1.5,-10,3.2,\n6,23.5,10,4.0,12.5\n")
    cat = read_csv(p, columns=parse_column_mapping("id=HIP,ra_deg=RA_h,dec_deg=DE,vmag=V,parallax_mas=plx"),
                   ra_unit="hours", epoch_yr=2000.0)
    assert cat.id.tolist() == [5, 6] and cat.ra_deg.tolist() == [22.5, 352.5]
    assert np.isnan(cat.parallax_mas[0]) and cat.parallax_mas[1] == 12.5
    assert np.isnan(cat.bv).all()


@pytest.mark.parametrize("text, where", [
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2,\n", r"line 3: field vmag is '': required value is missing"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2,bright\n", r"line 3: field vmag is 'bright': not a number"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n400,2,3\n", r"line 3: field ra_deg is 400.0"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2\n", r"line 3: field record .* has 2 fields, the header has 3"),
    ("ra_deg,vmag\n1,3\n", r"line 1 \(header\): no column for dec_deg; name one with --columns"),
    ("", r"line 1 \(header\): the file is empty: no header, no stars"),
    ("ra_deg,dec_deg,vmag\n1,2,nan\n", r"line 2: field vmag is 'nan': not a finite number"),
    ("ra_deg,dec_deg,vmag\n1,2,-inf\n", r"line 2: field vmag is '-inf': not a finite number"),
    ("ra_deg,dec_deg,vmag\n1,2,99.9\n", r"line 2: field vmag is 99.9: V must be a number in \[-2, 30\]"),
    ("id,ra_deg,dec_deg,vmag\n123456789012345678901234,1,2,3\n", r"line 2: field id is '123456789012345678901234': "
     r"out of range"),
    ("ra_deg,dec_deg,vmag,pm_ra_mas_per_yr,pm_dec_mas_per_yr\n1,2,3,1e30,0\n",
     r"line 2: field pm_ra_mas_per_yr is 1e\+30: proper motion must be blank or within"),
    ("ra_deg,dec_deg,vmag,pm_ra_mas_per_yr\n1,2,3,nan\n", r"line 2: field pm_ra_mas_per_yr is 'nan': not a finite"),
    ("ra_deg,dec_deg,vmag,pm_ra_mas_per_yr\n1,2,3,5\n", r"line 2: field pm_dec_mas_per_yr is '': one proper-motion"),
    ("ra_deg,dec_deg,vmag,parallax_mas\n1,2,3,5000\n", r"line 2: field parallax_mas is 5000.0: parallax"),
])
def test_csv_errors(tmp_path, text, where):
    with pytest.raises(CatalogFormatError, match=where):
        read_csv(write(tmp_path, "c.csv", text), epoch_yr=2000.0)


def test_csv_needs_its_epoch(tmp_path):
    with pytest.raises(starsieve.StarsieveError, match="does not give the epoch of its positions; say it with "
                                                       "--source-epoch"):
        read_csv(write(tmp_path, "c.csv", "ra_deg,dec_deg,vmag\n1,2,3\n"))
    with pytest.raises(starsieve.StarsieveError, match=r"epoch of the positions = 99999.0 is out of range"):
        read_csv(write(tmp_path, "c.csv", "ra_deg,dec_deg,vmag\n1,2,3\n"), epoch_yr=99999.0)
    # a Tycho-1 style CSV at J1991.25 keeps its epoch, and moves to J2000 with its proper motion
    p = write(tmp_path, "t.csv", "ra_deg,dec_deg,vmag,pm_ra_mas_per_yr,pm_dec_mas_per_yr\n10,20,5,0,1000\n")
    cat = read_csv(p, epoch_yr=1991.25)
    assert cat.epoch_yr == 1991.25
    moved = starsieve.propagate(cat, 2000.0)
    assert moved.dec_deg[0] - 20.0 == pytest.approx(8.75 / 3600.0, rel=1e-6)


def test_a_csv_column_that_is_not_there_is_named_with_the_header(tmp_path):
    p = write(tmp_path, "c.csv", "RA,DE,Vmag\n1,2,3\n")
    with pytest.raises(CatalogFormatError, match=r"line 1 \(header\): no column 'V' for vmag; the header has: RA, DE, "
                                                 r"Vmag"):
        read_csv(p, columns={"ra_deg": "RA", "dec_deg": "DE", "vmag": "V"}, epoch_yr=2000.0)


def test_column_mapping_errors():
    assert parse_column_mapping("ra_deg=RA, vmag=V") == {"ra_deg": "RA", "vmag": "V"}
    with pytest.raises(starsieve.StarsieveError, match="'colour=BV'"):
        parse_column_mapping("colour=BV")


def test_embedded_catalog_matches_provenance():
    from starsieve.io.readers.embedded import embedded_provenance
    cat = starsieve.read_embedded()
    prov = embedded_provenance()
    assert len(cat) == prov["stars"] == 41394
    assert cat.vmag.max() <= 8.0 and cat.epoch_yr == 1991.25
    assert np.isfinite(cat.pm_ra_mas_per_yr).mean() > 0.99 and np.isfinite(cat.bv).mean() > 0.99
    assert set(np.unique(cat.var_flag)) <= {0, 1, 2, 3} and cat.mult_flag.sum() > 1000
    assert len(np.unique(cat.id)) == len(cat)


@need(HIP)
def test_real_hipparcos():
    cat = read_hipparcos(HIP)
    assert len(cat) + 263 == 118218
    assert cat.notes[0]["count"] == 263
    assert int((cat.vmag <= 5.6).sum()) == 3229  # 3232 with the 3 bright entries lacking astrometry
    assert cat.source_sha256 == "c03a54bdc8eb165f09ed0374b7f5c00c0aedfe2437fcacb6ae8b37fea50f8857"


@need(HIP)
def test_real_hipparcos_by_columns_equals_line_by_line():
    from starsieve.io.readers import hipparcos

    fast = hipparcos._read_fixed_width(HIP)
    assert fast is not None
    _same_catalog(fast, hipparcos._read_lines(HIP))


@need(HIP)
def test_embedded_is_the_hipparcos_subset():
    full = read_hipparcos(HIP)
    emb = starsieve.read_embedded()
    sub = full.take(np.flatnonzero(full.vmag <= 8.0))
    assert np.array_equal(sub.id, emb.id)
    assert np.allclose(sub.ra_deg, emb.ra_deg, atol=1e-8) and np.array_equal(sub.vmag, emb.vmag)


@need(BSC5)
def test_real_bsc5():
    cat = load_catalog(str(BSC5))
    assert len(cat) == 9096 and int((cat.vmag <= 5.6).sum()) == 3249
    sirius = cat.id.tolist().index(2491)
    assert cat.ra_deg[sirius] == pytest.approx(101.2875) and cat.vmag[sirius] == -1.46


@need(BIGSKY)
def test_real_bigsky_parquet():
    cat = load_catalog(str(BIGSKY))
    assert len(cat) == 981853 and cat.epoch_yr == 2000.0
    assert cat.id[0] == 10**10 + 5949 * 10**6 + 2777 * 10 + 1  # Sirius: TYC 5949-2777-1
    assert [n["count"] for n in cat.notes if n["kind"] == "repeated_ids"] == [len(cat) - len(np.unique(cat.id))]
    assert cat.vmag.max() <= 11.0 + 1e-9


def _parquet(tmp_path, **columns):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    p = tmp_path / "t.parquet"
    pq.write_table(pa.table(columns), p)
    return p


BIGSKY_ROWS = {"tyc_id": ["1-2-1", "3-4-1"], "hip": [None, 7], "ra_degrees": [10.0, 20.0],
               "dec_degrees": [1.0, 2.0], "magnitude": [5.0, 6.0], "epoch_year": [2000.0, 2000.0]}


def test_parquet_reads_bigsky_layout(tmp_path):
    cat = read_parquet(_parquet(tmp_path, **BIGSKY_ROWS))
    assert cat.id.tolist() == [10**10 + 1 * 10**6 + 2 * 10 + 1, 10**10 + 3 * 10**6 + 4 * 10 + 1]
    assert cat.epoch_yr == 2000.0 and cat.vmag.tolist() == [5.0, 6.0]


def test_parquet_tycho_ids_in_one_pass_are_the_row_by_row_ones():
    pa = pytest.importorskip("pyarrow")
    from starsieve.io.readers.parquet import _tycho_ids, _tycho_ids_fast

    tyc = ["1-2-1", None, "9999-99999-9", "0012-00345-3", "5949-2777-1", None]
    assert _tycho_ids_fast(pa.chunked_array([tyc[:2], tyc[2:]])).tolist() == _tycho_ids(tyc, "t").tolist()
    for odd in (["1-2-1", "12345-1-1"], ["1-2-1", "1-2-12"], ["\u0661-2-3"], [" 1-2-3"]):  # judged row by row
        assert _tycho_ids_fast(pa.chunked_array([odd])) is None
    assert _tycho_ids_fast(pa.chunked_array([[1, 2]])) is None  # not strings


@pytest.mark.parametrize("change, where", [
    ({"ra_degrees": ["10.0", "abc"]}, r"row 2: field ra_degrees is 'abc': not a number"),
    ({"tyc_id": ["1-2-1", "x-y"]}, r"row 2: field tyc_id is 'x-y': not a Tycho id"),
    ({"magnitude": [5.0, float("nan")]}, r"row 2: field vmag is nan: V must be a number"),
    ({"epoch_year": [99999.0, 99999.0]}, r"epoch of the positions = 99999.0 is out of range \[1900, 2100\]"),
    ({"epoch_year": [2000.0, 2015.5]}, r"field epoch_year is \[2000.0, 2015.5\]: mixed epochs"),
])
def test_parquet_errors_name_row_field_value(tmp_path, change, where):
    with pytest.raises(starsieve.StarsieveError, match=where):
        read_parquet(_parquet(tmp_path, **{**BIGSKY_ROWS, **change}))


def test_parquet_without_rows_or_epoch(tmp_path):
    empty = {k: v[:0] for k, v in BIGSKY_ROWS.items() if k != "hip"}
    with pytest.raises(CatalogFormatError, match="has no rows: no stars"):
        read_parquet(_parquet(tmp_path, **{**empty, "ra_degrees": pytest.importorskip("pyarrow").array([], "f8")}))
    no_epoch = {k: v for k, v in BIGSKY_ROWS.items() if k != "epoch_year"}
    with pytest.raises(starsieve.StarsieveError, match="no epoch_year column; say the epoch .* --source-epoch"):
        read_parquet(_parquet(tmp_path, **no_epoch))
    assert read_parquet(_parquet(tmp_path, **no_epoch), epoch_yr=1991.25).epoch_yr == 1991.25


@pytest.mark.parametrize("make", [lambda p: p.mkdir(), lambda p: os.mkfifo(p)])
def test_what_is_not_a_regular_file_is_refused_before_reading(tmp_path, make):
    p = tmp_path / "cat.csv"
    make(p)
    with pytest.raises(starsieve.StarsieveError, match="is (a directory|not a regular file)"):
        load_catalog(str(p), epoch_yr=2000.0)


def test_options_a_reader_does_not_take_are_refused(tmp_path):
    p = write(tmp_path, "hip.dat", HIP1 + "\n")
    with pytest.raises(starsieve.StarsieveError, match="--columns does not apply to the hipparcos reader"):
        load_catalog(str(p), columns={"vmag": "V"})
    with pytest.raises(starsieve.StarsieveError, match="--source-epoch does not apply to the embedded catalog"):
        load_catalog("embedded", epoch_yr=2000.0)


def test_a_line_too_long_to_be_a_catalog_is_an_error(tmp_path):
    p = write(tmp_path, "c.csv", "ra_deg,dec_deg,vmag\n" + "1" * 100_000 + "\n")
    with pytest.raises(CatalogFormatError, match="line 2: .*longer than 65536 characters"):
        read_csv(p, epoch_yr=2000.0)


def test_every_format_is_in_the_reader_table():
    assert set(starsieve.READERS) == {"hipparcos", "gaia-binary", "gaia", "parquet", "csv", "bsc5"}
    for r in starsieve.READERS.values():
        assert callable(r.read) and set(r.options) <= {"columns", "ra_unit", "epoch_yr"}
