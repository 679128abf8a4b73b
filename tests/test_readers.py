import gzip

import numpy as np
import pytest

import starsieve
from starsieve import CatalogFormatError, load_catalog, read_bsc5, read_csv, read_hipparcos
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
])
def test_hipparcos_bad_values_name_line_field_value(tmp_path, fields, where):
    p = write(tmp_path, "hip.dat", HIP1 + "\n" + hip_line(**fields) + "\n")
    with pytest.raises(CatalogFormatError, match=where) as e:
        read_hipparcos(p)
    assert e.value.line == 2 and str(p) in str(e.value)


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
])
def test_bsc5_bad_lines(tmp_path, line, where):
    with pytest.raises(CatalogFormatError, match=where):
        read_bsc5(write(tmp_path, "bsc", "# c\n\n" + line + "\n"))


def test_csv_mapping_and_units(tmp_path):
    p = write(tmp_path, "c.csv", "HIP,RA_h,DE,V,plx\n5,1.5,-10,3.2,\n6,23.5,10,4.0,12.5\n")
    cat = read_csv(p, columns=parse_column_mapping("id=HIP,ra_deg=RA_h,dec_deg=DE,vmag=V,parallax_mas=plx"),
                   ra_unit="hours")
    assert cat.id.tolist() == [5, 6] and cat.ra_deg.tolist() == [22.5, 352.5]
    assert np.isnan(cat.parallax_mas[0]) and cat.parallax_mas[1] == 12.5
    assert np.isnan(cat.bv).all()


@pytest.mark.parametrize("text, where", [
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2,\n", r"line 3: field vmag is '': required value is missing"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2,bright\n", r"line 3: field vmag is 'bright': not a number"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n400,2,3\n", r"line 3: field ra_deg is 400.0"),
    ("ra_deg,dec_deg,vmag\n1,2,3\n1,2\n", r"line 3: field record .* has 2 fields, the header has 3"),
    ("ra_deg,vmag\n1,3\n", r"line 1: field header .* no column for dec_deg"),
    ("", r"line 1: field header is '': file is empty"),
])
def test_csv_errors(tmp_path, text, where):
    with pytest.raises(CatalogFormatError, match=where):
        read_csv(write(tmp_path, "c.csv", text))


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
