import math

import numpy as np
import pytest

from starsieve.sky.geometry import radec_to_unit
from starsieve.evaluation.mesh_compare import _field_stats, compare_partitions, field_solid_angle
from starsieve.report.tables import partitions_table
from starsieve.sky.partitions import HTM, HEALPix, InscribedCube, RaDecGrid, SeedMesh, healpix_available

RNG = np.random.default_rng(5)
M = 400_000
XYZ = radec_to_unit(RNG.random(M) * 360, np.degrees(np.arcsin(RNG.random(M) * 2 - 1)))

PARTS = [SeedMesh(4), RaDecGrid(40, 20), InscribedCube(7), HTM(3)]
if healpix_available():
    PARTS.append(HEALPix(4))


@pytest.mark.parametrize("part", PARTS, ids=lambda p: p.name)
def test_areas_sum_to_the_sphere_and_match_where_points_fall(part):
    a = part.areas()
    assert a.shape == (part.n_cells,) and np.all(a > 0)
    assert a.sum() == pytest.approx(4 * np.pi, rel=1e-12)
    ids = part.locate(XYZ)
    assert ids.min() >= 0 and ids.max() < part.n_cells
    # uniform points land in proportion to area: every cell within 5 sigma
    counts = np.bincount(ids, minlength=part.n_cells)
    expect = M * a / (4 * np.pi)
    assert np.all(np.abs(counts - expect) <= 5 * np.sqrt(expect) + 1)


def test_htm_points_lie_in_their_trixel():
    h = HTM(4)
    tri = h._trixels()[h.locate(XYZ[:20000])]
    p = XYZ[:20000]
    for i, j in ((0, 1), (1, 2), (2, 0)):
        assert np.all(np.einsum("ij,ij->i", p, np.cross(tri[:, i], tri[:, j])) >= -1e-12)


def test_known_area_ratios():
    # HTM's trixels differ by about 2x; a gnomonic cube face grid by up to 3^1.5 = 5.2 at its corners
    assert 2.0 < HTM(6).areas().max() / HTM(6).areas().min() < 2.2
    a = InscribedCube(64).areas()
    assert a.max() / a.min() == pytest.approx(3 ** 1.5, rel=0.05)
    g = RaDecGrid(40, 20).areas()  # Dec bands of 9 deg: equator band over polar cap
    assert g.max() / g.min() == pytest.approx(math.sin(math.radians(9)) / (1 - math.cos(math.radians(9))), rel=1e-9)


def test_field_solid_angle():
    assert field_solid_angle(90, 90) == pytest.approx(4 * np.pi / 6)  # a cube face
    assert field_solid_angle(0.1, 0.1) == pytest.approx(math.radians(0.1) ** 2, rel=1e-5)


def test_touched_cells_of_hand_made_fields():
    # level 1 has the 8 octants: a small field inside one touches 1, a field
    # on the north pole touches the 4 northern ones, one on the equator at
    # RA 0 touches 4 (two quadrants, two hemispheres)
    part = SeedMesh(1)
    ra, dec, roll = np.array([45.0, 0.0, 0.0]), np.array([45.0, 90.0, 0.0]), np.array([0.0, 30.0, 10.0])
    (small,) = _field_stats([part], (1.0, 1.0), (ra[:1], dec[:1]), roll[:1])
    assert small["max"] == 1 and small["area_over_field"] == pytest.approx(4 * np.pi / 8 / field_solid_angle(1, 1))
    (s,) = _field_stats([part], (8.0, 8.0), (ra[1:2], dec[1:2]), roll[1:2])
    assert s["max"] == 4
    (e,) = _field_stats([part], (8.0, 8.0), (ra[2:], dec[2:]), roll[2:])
    assert e["max"] == 4 and e["sky_share"] == pytest.approx(0.5)


def test_comparison_reproduces_the_independent_check():
    r = compare_partitions(levels=[3, 4, 5], boresights=1500, seed=1, with_healpix=False)
    seed = {row["partition"]: row for row in r["rows"] if row["family"] == "seed mesh"}
    ratios = [seed[f"seed L{k}"]["area"]["ratio"] for k in (3, 4, 5)]
    assert ratios == pytest.approx([2.31, 3.07, 3.51], abs=0.01)
    assert seed["seed L4"]["8x8"]["max"] >= 7  # more than the paper's 6
    claims = {c["claim"]: c["holds"] for c in r["claims"]}
    assert claims["an 8x8 field touches at most 6 cells at 512 cells (level 4)"] is False
    assert claims["cell areas are roughly equal"] is False
    # finer levels touch more cells but search less sky
    shares = [seed[f"seed L{k}"]["15x15"]["sky_share"] for k in (3, 4, 5)]
    assert shares == sorted(shares, reverse=True)
    assert "| seed L4 | 512 |" in partitions_table(r, "8x8").markdown()
