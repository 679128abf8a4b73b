import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import starsieve
from starsieve import Sensor
from starsieve.cli import main
from starsieve.io.export.formats import export_files, read_export
from starsieve.io.export.image import check_image, decode_image, image_bytes, image_queries
from starsieve.sky.geometry import radec_to_unit
from starsieve.screening.pipeline import screen

CORE = Path(__file__).resolve().parents[1] / "core"
SENSOR = Sensor()
PROV = {"source": "embedded test", "sha256": "ab" * 32, "name": "embedded"}


@pytest.fixture(scope="module")
def nav():
    cat = starsieve.propagate(starsieve.load_catalog("embedded"), 2000.0)
    return screen(cat, SENSOR, samples=20000, seed=1).catalog


@pytest.fixture(scope="module")
def image(nav):
    return image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"])


def test_image_header_and_records_round_trip(nav, image):
    header, a = decode_image(image)
    assert header["stars"] == len(nav) and header["level"] == 5 and header["cells"] == 2048
    assert header["epoch_yr"] == 2000.0 and header["stars_per_fov"] == 15 and header["min_stars"] == 4
    assert header["source_sha256"] == PROV["sha256"] and header["source_name"] == "embedded"
    assert header["radius_deg"] == pytest.approx(SENSOR.circumscribed_radius_deg, abs=1e-6)
    # each record is a star of the catalog: id, position to 0.5 mas, V to 0.5 mmag
    pos = {int(i): k for k, i in enumerate(nav.id)}
    k = np.array([pos[int(i)] for i in a["id"]])
    u = nav.unit_vectors()[k]
    sep = np.degrees(np.arctan2(np.linalg.norm(np.cross(a["xyz"], u), axis=1), np.einsum("ij,ij->i", a["xyz"], u)))
    assert sep.max() * 3.6e6 < 0.5
    assert np.abs(a["vmag"] - nav.vmag[k]).max() <= 0.0005 + 1e-12
    assert sorted(a["id"]) == sorted(nav.id)
    assert header["bytes_per_star"] < 16 + 8 + 4
    assert len(image) == 160 + 4 * 2049 + 16 * len(nav) + 8 * len(nav) + 4 + (-(4 * 2049) % 8)


def test_image_is_byte_identical_for_the_same_input(nav, image):
    assert image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"]) == image


def test_c_queries_equal_python_brute_force(image):
    # 1e4 random boresights: the C reader's cones and brightest-15 on the
    # image equal a brute force over the decoded records
    _, a = decode_image(image)
    rng = np.random.default_rng(4)
    m, r = 10_000, SENSOR.circumscribed_radius_deg
    ra, dec = rng.random(m) * 360, np.degrees(np.arcsin(rng.random(m) * 2 - 1))
    ra[:3], dec[:3] = [0.0, 0.0, 359.999], [90.0, -90.0, 0.0]
    off, idx = image_queries(image, ra, dec, r)
    boff, bidx = image_queries(image, ra, dec, r, n_brightest=15)
    cos_r = np.cos(np.radians(r))
    for lo in range(0, m, 2000):
        dots = radec_to_unit(ra[lo:lo + 2000], dec[lo:lo + 2000]) @ a["xyz"].T
        for j in range(dots.shape[0]):
            k = lo + j
            rim = np.abs(dots[j] - cos_r) < 1e-12
            want = np.flatnonzero(dots[j] >= cos_r)
            got = idx[off[k]:off[k + 1]]
            if rim.any():
                assert set(got) ^ set(want) <= set(np.flatnonzero(rim))
                continue
            assert got.tolist() == want.tolist()
            order = want[np.lexsort((want, np.rint(a["vmag"][want] * 1000)))][:15]
            assert bidx[boff[k]:boff[k + 1]].tolist() == order.tolist()


@pytest.mark.parametrize("fmt", ["csv", "json", "fits", "parquet"])
def test_ground_formats_read_back_to_the_same_catalog(nav, fmt):
    files = export_files(fmt, nav, SENSOR, PROV, f"nav.{fmt}", 5)
    back = read_export(fmt, files[f"nav.{fmt}"])
    for name, arr in nav.columns().items():
        got = back.columns()[name]
        if arr.dtype.kind == "f":
            tol = {"csv": 5e-9 if "deg" in name else 5e-4}.get(fmt, 0)
            assert np.allclose(got, arr, rtol=0, atol=tol, equal_nan=True), name
        else:
            assert np.array_equal(got, arr), name
    assert export_files(fmt, nav, SENSOR, PROV, f"nav.{fmt}", 5) == files  # reproducible bytes


def test_bad_images_are_refused_with_their_reason(image):
    assert check_image(image)[0] == 0
    assert check_image(image[:-1])[1].startswith("image truncated")
    assert check_image(b"XX" + image[2:])[1].startswith("not a starsieve")
    flipped = bytearray(image)
    flipped[5000] ^= 0x10
    assert "CRC" in check_image(bytes(flipped))[1]
    assert check_image(image + b"\0")[1].startswith("bytes after the image's CRC")


def _with_header(image, offset, fmt, value):
    """The image with one header field changed and its CRC made good again."""
    import struct
    import zlib

    b = bytearray(image)
    struct.pack_into(fmt, b, offset, value)
    struct.pack_into("<I", b, len(b) - 4, zlib.crc32(bytes(b[:-4])))
    return bytes(b)


@pytest.mark.parametrize("offset, fmt, value", [
    (48, "<d", float("nan")), (48, "<d", 99999.0),  # epoch
    (56, "<f", float("inf")), (56, "<f", 0.0), (60, "<f", -15.0), (72, "<f", float("nan")),  # field, radius
    (64, "<f", float("nan")), (68, "<f", -1.0),  # V limit, close-pair threshold
    (76, "<H", 0), (78, "<H", 16), (78, "<H", 0),  # N_B, min stars > N_B
    (44, "<I", 1), (150, "<B", 7),  # reserved
    (112, "<8s", "Sternkatalog ä".encode("utf-8")[:8].replace(b"a", b"\xe4")),  # a name that is not ASCII
    (112, "<3s", b"a\0b"),  # bytes after the NUL padding
])
def test_header_fields_the_reader_cannot_use_are_refused(image, offset, fmt, value):
    bad = _with_header(image, offset, fmt, value)
    status, message, header = check_image(bad)
    assert status != 0 and header is None
    assert message.startswith("image header field out of range"), message


def test_check_image_prints_names_escaped_and_refuses_what_is_not_a_file(image, tmp_path, capsys):
    good = tmp_path / "good.img"
    good.write_bytes(_with_header(image, 112, "<9s", b"navcat v2"))
    assert main(["check-image", str(good)]) == 0
    assert "source navcat v2," in capsys.readouterr().out
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for p, reason in ((tmp_path, "a directory"), (fifo, "not a regular file"), ("/dev/zero", "not a regular file")):
        assert main(["check-image", str(p)]) == 1
        assert f"bad image: {reason}" in capsys.readouterr().out


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_c_header_compiles_and_the_core_reads_it(nav, tmp_path):
    files = export_files("c-header", nav, SENSOR, PROV, "navcat", 5)
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "navcat.h"\n#include "starsieve.h"\n'
        "int main(void) { ss_image im; int st = ss_image_open(navcat, navcat_len, &im);\n"
        '  printf("%d %u\\n", st, (unsigned)im.n_stars); return st != 0; }\n')
    srcs = [str(p) for p in sorted((CORE / "src").glob("ss_*.c"))]
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{CORE / 'include'}", f"-I{tmp_path}"]
    subprocess.run(["cc", *flags, "-c", str(tmp_path / "navcat.c"), "-o", str(tmp_path / "navcat.o")], check=True)
    exe = tmp_path / "main"
    subprocess.run(["cc", *flags, str(tmp_path / "main.c"), str(tmp_path / "navcat.c"), *srcs, "-lm", "-o", str(exe)],
                   check=True)
    assert subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split() == ["0", str(len(nav))]


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
@pytest.mark.parametrize("stem, ident", [("int", "ss_int"), ("9lives", "ss_9lives"), ("_x", "ss_x"),
                                         ("nav-cat.v1", "nav_cat_v1"), ("static", "ss_static"), ("nav", "nav"),
                                         # names C's library owns: each broke the header it was given to
                                         ("uint8_t", "ss_uint8_t"), ("size_t", "ss_size_t"), ("int64_t", "ss_int64_t"),
                                         ("wchar_t", "ss_wchar_t"), ("SIZE_MAX", "ss_SIZE_MAX"), ("INT8_MAX", "ss_INT8_MAX"),
                                         ("strlen", "ss_strlen"), ("EDOM", "ss_EDOM"), ("errno", "ss_errno"),
                                         ("printf", "ss_printf"), ("isalpha", "ss_isalpha"), ("FILE", "ss_FILE"),
                                         ("sin", "ss_sin"), ("INFINITY", "ss_INFINITY"), ("PRId64", "ss_PRId64")])
def test_c_header_names_are_valid_identifiers(image, tmp_path, stem, ident):
    """The header compiles beside every C99 standard header, whatever the file is named."""
    from starsieve.io.export.formats import c_header_files, c_identifier

    assert c_identifier(stem) == ident
    files = c_header_files(image[:64], stem)
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    std = ("assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal stdarg stdbool "
           "stddef stdint stdio stdlib string tgmath time wchar wctype").split()
    includes = "".join(f"#include <{h}.h>\n" for h in std)
    (tmp_path / "use.c").write_text(f'{includes}#include "{stem}.h"\n'
                                    f"size_t n(void) {{ return {ident}_len + {ident}[0]; }}\n")
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{tmp_path}", "-c"]
    for src in (f"{stem}.c", "use.c"):
        subprocess.run(["cc", *flags, str(tmp_path / src), "-o", str(tmp_path / (src + ".o"))], check=True)


@pytest.fixture(scope="module")
def build_dir(built):
    return built[0]


def test_cli_export_and_check_image(build_dir, tmp_path, capsys):
    out = tmp_path / "nav.img"
    assert main(["export", str(build_dir), "--format", "binary", "--out", str(out)]) == 0
    assert main(["check-image", str(out)]) == 0
    text = capsys.readouterr().out
    assert "good image" in text and "mesh level" in text and "bytes per star" in text
    data = bytearray(out.read_bytes())
    data[200] ^= 1
    bad = tmp_path / "bad.img"
    bad.write_bytes(bytes(data))
    assert main(["check-image", str(bad)]) == 1
    assert "CRC-32 mismatch" in capsys.readouterr().out
    assert main(["check-image", str(tmp_path / "missing.img")]) == 1
    assert "bad image: cannot read" in capsys.readouterr().out


def test_cli_export_needs_a_build_directory(tmp_path, capsys):
    assert main(["export", str(tmp_path), "--format", "csv", "--out", str(tmp_path / "x.csv")]) == 2
    assert "no manifest.json; not a starsieve build directory" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.skipif(shutil.which("make") is None or shutil.which("cc") is None, reason="needs make and cc")
@pytest.mark.slow
def test_example_program_prints_the_fields_brightest_stars(build_dir, tmp_path):
    out = tmp_path / "nav.img"
    assert main(["export", str(build_dir), "--format", "binary", "--out", str(out)]) == 0
    build = tmp_path / "core-build"
    subprocess.run(["make", "-s", "-C", str(CORE), f"BUILD={build}", "examples"], check=True, capture_output=True)
    res = subprocess.run([str(build / "query_image"), str(out), "123.4", "-41.9"], capture_output=True, text=True,
                         check=True)
    rows = [line.split() for line in res.stdout.splitlines() if line.strip()[:1].isdigit()]
    data = out.read_bytes()
    _, a = decode_image(data)
    boff, bidx = image_queries(data, [123.4], [-41.9], SENSOR.circumscribed_radius_deg, n_brightest=15)
    assert [int(r[1]) for r in rows] == a["id"][bidx].tolist()


@pytest.mark.parametrize("module, call, message", [
    ("astropy", lambda nav: export_files("fits", nav, SENSOR, PROV, "x.fits", 5), "pip install 'starsieve[fits]'"),
    ("pyarrow", lambda nav: export_files("parquet", nav, SENSOR, PROV, "x.parquet", 5),
     "pip install 'starsieve[parquet]'"),
    ("healpy", lambda nav: __import__("starsieve.screening.methods", fromlist=["select"]).select("equal-area", nav, SENSOR),
     "pip install 'starsieve[healpix]'"),
    ("matplotlib", lambda nav: __import__("starsieve.report.figures", fromlist=["x"]).catalog_map(nav, "/nonexistent.png"),
     "pip install 'starsieve[report]'"),
])
def test_a_missing_optional_library_gets_a_clear_message(nav, monkeypatch, module, call, message):
    import builtins

    real = builtins.__import__

    def no_module(name, *args, **kwargs):
        if name == module or name.startswith(module + "."):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_module)
    with pytest.raises(starsieve.StarsieveError, match=re.escape(message)):
        call(nav)


def test_cli_exports_gdr3_and_hip_main_that_read_back(build_dir, tmp_path):
    from starsieve.io.export.formats import read_gdr3

    run = starsieve.open_run(build_dir)
    assert main(["export", str(build_dir), "--format", "gdr3", "--out", str(tmp_path / "nav.bin")]) == 0
    back = read_gdr3((tmp_path / "nav.bin").read_bytes())
    assert np.array_equal(back.id, run.catalog.id) and np.array_equal(back.ra_deg, run.catalog.ra_deg)
    assert main(["export", str(build_dir), "--format", "hip-main", "--out", str(tmp_path / "hip_main.dat")]) == 0
    hip = starsieve.read_hipparcos(tmp_path / "hip_main.dat")
    assert np.array_equal(hip.id, run.catalog.id) and np.allclose(hip.dec_deg, run.catalog.dec_deg, atol=5e-9)
    assert main(["export", str(build_dir), "--format", "gdr3", "--level", "3", "--out", str(tmp_path / "x")]) == 2


@pytest.fixture(scope="module")
def paired(nav):
    return image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"], pairs=(0.0, SENSOR.diagonal_deg))


def _brute_pairs(nav_image):
    """Every record pair, its exact integer key (dot product of the stored vectors) and angle."""
    header, arrays = decode_image(nav_image)
    q = np.rint(arrays["xyz"] * 2 ** 30).astype(np.int64)
    i, j = np.triu_indices(len(q), 1)
    key = (q[i] * q[j]).sum(axis=1)
    return q, i, j, key


def test_pair_section_holds_every_pair_in_range_sorted_by_angle(nav, paired):
    status, message, h = check_image(paired)
    assert status == 0, message
    assert h["version"] == 2 and h["pair_max_deg"] == pytest.approx(SENSOR.diagonal_deg, abs=1e-4)
    header, arrays = decode_image(paired)
    q, i, j, key = _brute_pairs(paired)
    key_min = int(np.floor(np.cos(np.radians(SENSOR.diagonal_deg)) * 2 ** 60))
    want = np.flatnonzero(key >= key_min)
    got = arrays["pairs"]
    assert len(got) == h["pairs"] == want.size  # complete: every pair up to the diagonal
    order = np.lexsort((j[want], i[want], -key[want]))
    assert np.array_equal(got, np.stack([i[want][order], j[want][order]], axis=1))  # by angle, ties by (i, j)
    # the build's own estimate of the pair database counts the same pairs
    from starsieve.evaluation.visibility import pair_database
    assert abs(pair_database(nav, SENSOR)["entries"] - len(got)) <= 2  # rounding of the stored vectors
    # the same records and ids as version 1: only the section is new
    _, v1 = decode_image(image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"]))
    assert np.array_equal(v1["id"], arrays["id"]) and np.array_equal(v1["xyz"], arrays["xyz"])


@pytest.mark.parametrize("lo, hi", [(0.0, 180.0), (3.0, 3.2), (10.0, 10.001), (20.9, 21.5), (25.0, 30.0),
                                    (0.0, 1.0), (7.77, 7.77)])
def test_k_vector_ranges_hold_every_pair_of_their_angles(paired, lo, hi):
    from starsieve import _core

    header, arrays = decode_image(paired)
    q = np.rint(arrays["xyz"] * 2 ** 30).astype(np.int64)
    p = arrays["pairs"]
    key = (q[p[:, 0]] * q[p[:, 1]]).sum(axis=1)
    ang = np.degrees(np.arccos(np.clip(key / 2 ** 60, -1, 1)))
    first, last = _core.image_pairs(paired, lo, hi)
    inside = np.flatnonzero((ang >= lo - 1e-9) & (ang <= hi + 1e-9))
    assert 0 <= first <= last <= len(p)
    if inside.size:
        assert first <= inside.min() and inside.max() < last  # a superset, contiguous
    # and not much more than the range: a bin holds PAIRS_PER_BIN pairs on average
    assert last - first <= inside.size + 4 * 16 + 64


def test_bad_pair_sections_are_refused(paired):
    import struct
    import zlib

    def resealed(b):
        struct.pack_into("<I", b, len(b) - 4, zlib.crc32(bytes(b[:-4])))
        return bytes(b)

    off_pairs = struct.unpack_from("<I", paired, 160)[0]
    swapped = bytearray(paired)  # two pairs out of angle order
    swapped[off_pairs:off_pairs + 4], swapped[off_pairs + 4:off_pairs + 8] = \
        paired[off_pairs + 4:off_pairs + 8], paired[off_pairs:off_pairs + 4]
    assert check_image(resealed(swapped))[0] == -21
    flipped = bytearray(paired)  # i > j
    flipped[off_pairs:off_pairs + 4] = paired[off_pairs + 2:off_pairs + 4] + paired[off_pairs:off_pairs + 2]
    assert check_image(resealed(flipped))[0] == -21
    outside = bytearray(paired)  # a star index past the records
    struct.pack_into("<H", outside, off_pairs + 2, 65000)
    assert check_image(resealed(outside))[0] == -21
    for offset, fmt, value in ((170, "<H", 1), (180, "<f", float("nan")), (184, "<f", 200.0), (216, "<Q", 1)):
        bad = _with_header(paired, offset, fmt, value)
        assert check_image(bad)[1].startswith("image header field out of range")
    assert check_image(_with_header(paired, 176, "<I", 7))[0] != 0  # bins that do not match the key range
    assert check_image(paired[:200])[0] != 0


def test_cli_exports_the_pair_section_under_512_kib(build_dir, tmp_path, capsys):
    out = tmp_path / "nav.img"
    assert main(["export", str(build_dir), "--format", "binary", "--pairs", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "pair section: " in text and out.stat().st_size < 512 * 1024
    assert main(["check-image", str(out)]) == 0
    assert "format version 2" in capsys.readouterr().out
    assert main(["export", str(build_dir), "--format", "csv", "--pairs", "--out", str(tmp_path / "x.csv")]) == 2
    assert main(["export", str(build_dir), "--format", "binary", "--pair-range", "5,1",
                 "--out", str(tmp_path / "y.img")]) == 2


@pytest.fixture(scope="module")
def capped(nav):
    return image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"], pairs=(0.0, SENSOR.diagonal_deg), caps=5)


def test_cell_caps_of_the_image_answer_as_its_mesh_and_brute_force(nav, capped):
    # version 3: the cell-cap lists give the mesh query's records at the image's query radius and
    # below, from 3000 random centres and every cap cell's corners; each list holds only records
    # (ascending) and every record is in the lists of the cells whose cones can see it
    header, a = decode_image(capped)
    assert header["version"] == 3 and header["cap_level"] == 5 and header["cap_cells"] == 2048
    assert header["cap_radius_deg"] == pytest.approx(SENSOR.circumscribed_radius_deg, abs=1e-6)
    start, entries = a["cap_start"], a["cap_entries"]
    assert start[0] == 0 and start[-1] == entries.size == header["cap_entries"]
    assert entries.max() < header["stars"]
    owner = np.repeat(np.arange(2048), np.diff(start))
    assert (np.diff(entries)[owner[1:] == owner[:-1]] > 0).all()
    rng = np.random.default_rng(3)
    ra, dec = rng.random(3000) * 360, np.degrees(np.arcsin(rng.random(3000) * 2 - 1))
    c_ra, c_dec = starsieve.Mesh(5).vertices(np.arange(2048))
    ra, dec = np.concatenate([ra, c_ra.ravel() % 360.0]), np.concatenate([dec, c_dec.ravel()])
    for r in (header["radius_deg"], 6.0):
        mesh_off, mesh = image_queries(capped, ra, dec, r)
        caps_off, caps = image_queries(capped, ra, dec, r, caps=True)
        assert np.array_equal(mesh_off, caps_off) and np.array_equal(mesh, caps)
        dots = radec_to_unit(ra[:400], dec[:400]) @ a["xyz"].T
        want = dots >= np.cos(np.radians(r))
        rim = (np.abs(dots - np.cos(np.radians(r))) < 1e-12).any(axis=1)
        assert np.array_equal(np.diff(caps_off)[:400][~rim], want.sum(axis=1)[~rim])
    with pytest.raises(starsieve.StarsieveError):
        image_queries(capped, [10.0], [10.0], header["radius_deg"] + 0.5, caps=True)


def test_image_versions_nest_and_caps_need_pairs(nav, capped):
    v2 = image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"], pairs=(0.0, SENSOR.diagonal_deg))
    h2, a2 = decode_image(v2)
    h3, a3 = decode_image(capped)
    # the same records and pairs; version 2's header and tables, then the cap section
    assert np.array_equal(a2["xyz"], a3["xyz"]) and np.array_equal(a2["pairs"], a3["pairs"])
    assert h2["version"] == 2 and h2["cap_entries"] == 0 and len(capped) > len(v2)
    with pytest.raises(starsieve.StarsieveError, match="comes with the pair section"):
        image_bytes(nav, SENSOR, 5, caps=5)
    with pytest.raises(starsieve.StarsieveError):
        image_queries(v2, [10.0], [10.0], 5.0, caps=True)  # no cap section
    assert image_bytes(nav, SENSOR, 5, PROV["sha256"], PROV["name"], pairs=(0.0, SENSOR.diagonal_deg),
                       caps=5) == capped  # byte-identical for the same input


def test_cli_exports_the_cell_caps(build_dir, tmp_path, capsys):
    out = tmp_path / "nav3.img"
    assert main(["export", str(build_dir), "--format", "binary", "--caps", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "cell-cap section: mesh level 5" in text and "pair section: " in text
    assert main(["check-image", str(out)]) == 0
    text = capsys.readouterr().out
    assert "format version 3" in text and "cell-cap section" in text
    assert main(["export", str(build_dir), "--format", "binary", "--caps", "4", "--out", str(tmp_path / "l4.img")]) == 0
    assert "mesh level 4 (512 cells)" in capsys.readouterr().out
    for bad in (["--format", "csv", "--caps"], ["--format", "binary", "--caps", "2"],
                ["--format", "binary", "--caps", "x"]):
        assert main(["export", str(build_dir), *bad, "--out", str(tmp_path / "bad.out")]) == 2
        assert not (tmp_path / "bad.out").exists()


def test_one_figure_for_a_pair_databases_size(nav):
    """The pair section the exporter writes, the stats' pair database and both engines' database: one size."""
    from starsieve.evaluation.visibility import pair_database
    from starsieve.io.export.image import image_size
    from starsieve.onboard import pair_section_size
    from starsieve.camera import Camera
    from starsieve.identify.solvers import Solver

    data = image_bytes(nav, SENSOR, 3, pairs=(0.0, SENSOR.diagonal_deg))
    h, a = decode_image(data)
    plain = image_bytes(nav, SENSOR, 3)
    section = len(data) - (len(plain) - 4) - 4 - (224 - 160)  # the image less version 1's tables and header
    assert pair_section_size(len(nav), len(a["pairs"]), 0.0, SENSOR.diagonal_deg) == section
    assert image_size(len(nav), 3) == len(plain)
    assert image_size(len(nav), 3, (0.0, SENSOR.diagonal_deg), len(a["pairs"])) == len(data)
    pdb = pair_database(nav, SENSOR)
    assert abs(pdb["bytes"] - section) <= 8 and pdb["bytes_per_entry"] == 4
    cam = Camera()
    assert Solver(nav, cam, engine="python").database_bytes == Solver(nav, cam, engine="c").database_bytes
