"""certify --camera proves the detector itself: the convex polygon it sees whole through its lens, over a
whole turn of roll (a principal point off the centre breaks the half-turn symmetry of a rectangle), and its
memory is bounded whatever the field or the catalog (its cones a chunk at a time)."""

import numpy as np
import pytest

from conftest import sky
from starsieve.camera import Camera
from starsieve.sensor import Sensor
from starsieve.sky.certificate import ProofField, _chunk, certify, fewest_over_roll, on_detector
from starsieve.sky.geometry import radec_to_unit, unit_to_radec

CAMERA = Camera.of_field(10.0, width_px=1024, height_px=1024).replace(cx_px=300.0, cy_px=-40.0, k1=0.05)


def random_directions(n, seed=0):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def test_the_detector_polygon_is_inside_the_detector_and_nearly_all_of_it():
    edges = CAMERA.detector_edges()
    rng = np.random.default_rng(0)  # uniform in the cap of 10 deg about the axis z, which holds the detector
    z, a = rng.uniform(np.cos(np.radians(10.0)), 1.0, 400_000), rng.uniform(0, 2 * np.pi, 400_000)
    d = np.column_stack([np.sqrt(1 - z * z) * np.cos(a), np.sqrt(1 - z * z) * np.sin(a), z])
    inside = (d @ edges.T >= 0.0).all(axis=1)
    on = CAMERA.project(d)[2]
    assert inside.sum() > 10_000 and not (inside & ~on).any()  # every direction of the polygon is on the detector
    assert inside.sum() >= 0.998 * on.sum()  # and the polygon misses a sliver of it at most
    assert np.allclose(np.linalg.norm(edges, axis=1), 1.0)


def test_a_principal_point_at_the_detectors_edge_is_said():
    from starsieve.errors import ParameterError

    with pytest.raises(ParameterError, match="principal_point_px"):
        Camera.of_field(10.0, width_px=1024, height_px=1024).replace(cx_px=512.0).detector_edges()


def test_the_polygons_minimum_over_a_whole_turn_bounds_the_detectors_own():
    """At random boresights: the polygon's fewest over roll is its own count at the roll returned, never above
    the detector's count at any of 720 rolls, and equal to the detector's minimum but for a sliver."""
    xyz = random_directions(6000, seed=1)
    ra, dec = unit_to_radec(xyz)
    cat = sky(ra, dec, np.full(len(ra), 5.0))
    field = ProofField.of(Sensor(), CAMERA)
    b_ra, b_dec = np.array([10.0, 200.0, 123.0, 300.0, 45.0, 250.0]), np.array([-60.0, 5.0, 89.0, 30.0, -5.0, -89.9])
    fewest, roll = fewest_over_roll(cat, Sensor(), b_ra, b_dec, 0.0, field=field)
    assert ((roll >= 0.0) & (roll < 360.0)).all()
    rolls = np.arange(0.0, 360.0, 0.5)
    equal = 0
    for q in range(b_ra.size):
        on_at = [int(on_detector(xyz, CAMERA, b_ra[q], b_dec[q], r).sum()) for r in rolls]
        assert fewest[q] <= min(on_at)
        equal += fewest[q] == min(on_at)
    assert equal >= b_ra.size - 1


def test_certify_camera_finds_the_empty_roll_half_a_turn_from_the_full_one():
    """A sky with a hole of 9 deg about RA 120, Dec 10 but for a wedge to its east from 3 deg: the detector,
    reaching 7.9 deg from its principal axis on one side and 2.1 on the other, holds the wedge's stars with
    its long side east and none half a turn later. A rectangle's half-turn period would test one of the two."""
    xyz = random_directions(40_000, seed=2)
    p = radec_to_unit(np.array([120.0]), np.array([10.0]))[0]
    east = np.array([-np.sin(np.radians(120.0)), np.cos(np.radians(120.0)), 0.0])
    north = np.cross(p, east)
    sep = np.degrees(np.arccos(np.clip(xyz @ p, -1, 1)))
    angle = np.degrees(np.arctan2(xyz @ north, xyz @ east))
    keep = (sep > 9.0) | ((sep > 3.0) & (np.abs(angle) < 25.0))
    ra, dec = unit_to_radec(xyz[keep])
    cat = sky(ra, dec, np.full(len(ra), 5.0))
    cert = certify(cat, Sensor(min_stars=1, stars_per_fov=15), min_stars=1, cell_deg=2.0, camera=CAMERA)
    assert cert["outcome"] == "refuted" and cert["field"]["shape"] == "detector" and cert["field"]["edges"] == 32
    w = cert["witnesses"][0]
    cxyz = cat.unit_vectors()
    assert w["stars"] == 0 and on_detector(cxyz, CAMERA, w["ra_deg"], w["dec_deg"], w["roll_deg"]).sum() == 0
    turned = on_detector(cxyz, CAMERA, w["ra_deg"], w["dec_deg"], (w["roll_deg"] + 180.0) % 360.0).sum()
    assert turned >= 5  # the same attitude turned half a turn: the wedge's stars


def test_a_chunk_of_cones_holds_a_bounded_number_of_stars():
    for n, radius in ((1746, 30.1), (1_000_000, 10.5), (84_230, 7.2), (100, 1.0)):
        per_cone = n * (1 - np.cos(np.radians(radius))) / 2
        assert _chunk(n, radius) * per_cone <= 4_000_000 + 16 * per_cone and _chunk(n, radius) >= 16


def test_certify_out_of_memory_is_undecided_never_bad_input(tmp_path, monkeypatch):
    from conftest import cli
    import starsieve.commands.certify as command

    assert cli("build", "--samples", "2000", "--stats-samples", "200", "--out", tmp_path / "b")[0] == 0

    def exhausted(*a, **k):
        raise MemoryError()

    monkeypatch.setattr(command, "certify", exhausted)
    code, out, err = cli("certify", tmp_path / "b", "--json", tmp_path / "c.json")
    assert code == 3 and out.startswith("undecided: the machine's memory ran out") and not (tmp_path / "c.json").exists()
