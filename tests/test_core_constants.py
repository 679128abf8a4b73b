"""The C core's constants reach Python through the extension, never copied by hand: each name Python uses is
the core's own number (the header's, read here from core/include/starsieve.h), and what uses it takes it."""

import re
from pathlib import Path

import pytest

from starsieve import _core

HEADER = (Path(__file__).resolve().parents[1] / "core" / "include" / "starsieve.h").read_text()


def header_value(name):
    m = re.search(rf"#define {name} \(([-+0-9.eE]+)u?\)", HEADER)
    assert m, name
    return float(m.group(1))


@pytest.mark.parametrize("python, core", [
    ("PAT_DISK_FILL", "SS_PAT_DISK_FILL"), ("LIS_NOISE_STEP", "SS_LIS_NOISE_STEP"),
    ("LIS_MAX_FOCAL_TOLERANCE", "SS_LIS_MAX_FOCAL_TOLERANCE"), ("LIS_BAND_TOLERANCE", "SS_LIS_BAND_TOLERANCE"),
    ("LIS_MAX_PIXEL_DEG", "SS_LIS_MAX_PIXEL_DEG"), ("LIS_MAX_FIELD_DEG", "SS_LIS_MAX_FIELD_DEG"),
    ("MATCH_GATE", "SS_MATCH_GATE"), ("MATCH_FLOOR_PX", "SS_MATCH_FLOOR_PX"),
    ("SECOND_LOOK_SIGMA", "SS_SECOND_LOOK_SIGMA"), ("LIS_MAX_NOISE_STEPS", "SS_LIS_MAX_NOISE_STEPS"),
    ("LIS_MAX_CENTROIDS", "SS_LIS_MAX_CENTROIDS"), ("SECOND_LOOK_STARS", "SS_SECOND_LOOK_STARS"),
    ("LIS_MAX_PATTERN", "SS_LIS_MAX_PATTERN"), ("ROLL_MAX_EDGES", "SS_ROLL_MAX_EDGES"),
    ("CAMERA_UNDISTORT_STEPS", "SS_CAMERA_UNDISTORT_STEPS")])
def test_the_extension_exports_the_headers_number(python, core):
    assert getattr(_core, python) == header_value(core)


def test_python_takes_the_cores_numbers():
    import importlib

    match, model, matcher, patterns, pixels = (importlib.import_module(f"starsieve.{m}") for m in (
        "camera.match", "camera.model", "identify.matcher", "identify.patterns", "images.pixels"))

    assert (match.GATE, match.GATE_FLOOR_PX) == (_core.MATCH_GATE, _core.MATCH_FLOOR_PX)
    assert (matcher.NOISE_STEP, matcher.MAX_NOISE_STEPS, matcher.MAX_FOCAL_TOLERANCE, matcher.BAND_TOLERANCE,
            matcher.MAX_CENTROIDS, matcher.MAX_PATTERN_STARS) == (
        _core.LIS_NOISE_STEP, _core.LIS_MAX_NOISE_STEPS, _core.LIS_MAX_FOCAL_TOLERANCE, _core.LIS_BAND_TOLERANCE,
        _core.LIS_MAX_CENTROIDS, _core.LIS_MAX_PATTERN)
    assert (model.MAX_PIXEL_DEG, model.MAX_FIELD_DEG, model.UNDISTORT_STEPS) == (
        _core.LIS_MAX_PIXEL_DEG, _core.LIS_MAX_FIELD_DEG, _core.CAMERA_UNDISTORT_STEPS)
    assert (pixels.SECOND_LOOK_STARS, pixels.SECOND_LOOK_SIGMA) == (_core.SECOND_LOOK_STARS, _core.SECOND_LOOK_SIGMA)
    assert patterns.DISK_FILL == _core.PAT_DISK_FILL


def test_no_core_constant_is_written_again_in_python():
    """The numbers above appear in the Python sources only as the extension's names (a literal 512 for the
    centroids, 0.75 for the focal tolerance, 4.0 for the gate would be a second copy)."""
    src = Path(__file__).resolve().parents[1] / "src" / "starsieve"
    for name in ("identify/matcher.py", "identify/solvers.py", "images/pixels.py", "camera/match.py",
                 "camera/model.py", "identify/patterns.py"):
        text = (src / name).read_text()
        for literal in ("512,", "(512)", "= 0.75", "= 2.5\n", "= 0.02 ", "GATE = 4.0", "= 12, 0.8", "DISK_FILL = 0.8"):
            assert literal not in text, (name, literal)


def test_the_cores_crc32_is_zlibs():
    """ss_crc32 (slicing by 8, every image's and flight image's check; from 12 KiB three blocks side by side,
    their CRCs combined) gives zlib's CRC-32 at every length and alignment, either side of the blocks' start
    and of each block's 8-byte rounding."""
    import zlib

    import numpy as np

    rng = np.random.default_rng(5)
    data = rng.integers(0, 256, 100_003, dtype=np.uint8).tobytes()
    blocks = 3 * 4096  # CRC_BLOCKS_FROM
    for n in list(range(0, 40)) + [1000, 4097, *range(blocks - 9, blocks + 26), 65_536, 99_999]:
        for start in (0, 1, 3):
            chunk = data[start:start + n]
            assert _core.crc32(chunk) == zlib.crc32(chunk)
