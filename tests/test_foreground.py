"""A frame whose brightest detections are not stars (a foreground's glints, hot spots) is solved by both
engines with their default options: the fainter pass searches the centroids past the brightest pattern_stars
when the first passes find nothing (ss_lis.c and identify/matcher.py alike)."""

import json

import numpy as np
import pytest

from conftest import cli

pytest.importorskip("tifffile")


@pytest.fixture(scope="module")
def glare(tmp_path_factory, embedded_j2000):
    """Three 15 deg images of the embedded sky with 15 sources brighter than any star added, and the build."""
    import tifffile

    from starsieve.camera import Camera
    from starsieve.images.render import ImageModel, render_frames

    d = tmp_path_factory.mktemp("glare")
    assert cli("build", "--samples", "20000", "--stats-samples", "2000", "--out", d / "nav")[0] == 0
    (d / "img").mkdir()
    cam = Camera.of_field(15.0, width_px=1024, height_px=1024)
    truth = []
    yy, xx = np.mgrid[0:1024, 0:1024]
    for k, fr in enumerate(render_frames(embedded_j2000, cam, ImageModel(zero_point_e=1e6), 3, seed=11)):
        px = fr.pixels.astype(float)
        rng = np.random.default_rng(k)
        for _ in range(15):
            cx, cy, s = rng.uniform(30, 994), rng.uniform(30, 994), rng.uniform(1.2, 2.5)
            px += 40000.0 * np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * s * s))
        tifffile.imwrite(d / "img" / f"g{k}.tif", np.clip(px, 0, 65535).astype(np.uint16))
        truth.append(fr)
    return d, truth


def test_fifteen_bright_false_sources_ahead_of_the_stars_are_passed_by_both_engines(glare, tmp_path):
    from starsieve.identify.attitude import attitude_matrix, rotation_angle_deg
    from starsieve.images.read import read_image
    from starsieve.images.stars import find_stars

    d, truth = glare
    # the finder's ten brightest are the false sources: the first passes' pool holds no star
    for k in range(3):
        st = find_stars(read_image(d / "img" / f"g{k}.tif"))
        assert len(st) >= 25
    frames = {}
    for engine in ("c", "python"):
        js = tmp_path / f"{engine}.json"
        code, out, err = cli("solve", d / "nav", "--images", d / "img", "--fov", "15", "--engine", engine, "--json", js)
        assert code == 0 and "3 of 3 frames solved" in out, err
        frames[engine] = json.loads(js.read_text())["frames"]
    for c, p, fr in zip(frames["c"], frames["python"], truth):
        assert c["ids"] == p["ids"]
        R = attitude_matrix(c["ra_deg"], c["dec_deg"], c["roll_deg"])
        # within 2 px of the truth (52.7" a pixel): one frame's blend of a V 5.1 star and a V 6.5 one 7 px off,
        # centroided 1.5 px from the brighter, pulls its roll by 70" with or without the glare
        assert rotation_angle_deg(R, attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg)) * 3600 < 105.0
        assert sum(i > 0 for i in c["ids"]) >= 8
