import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from starsieve.sky.geometry import (angular_separation_deg, in_rectangle, radec_to_unit, random_boresights,
                                sensor_axes, unit_to_radec)


def test_random_boresights_are_uniform_on_the_sphere():
    rng = np.random.default_rng(1)
    ra, dec = random_boresights(rng, 200_000)
    z = np.sin(np.radians(dec))
    # uniform on the sphere <=> z uniform on [-1, 1]: mean 0, var 1/3; RA uniform
    assert abs(z.mean()) < 0.005
    assert z.var() == pytest.approx(1 / 3, abs=0.003)
    assert abs(ra.mean() - 180) < 1.0
    # share of the sky within 30 deg of the north pole = (1 - cos 30)/2
    assert np.mean(dec > 60) == pytest.approx((1 - np.cos(np.radians(30))) / 2, abs=0.003)


def test_random_boresights_reproducible():
    a = random_boresights(np.random.default_rng(7), 10)
    b = random_boresights(np.random.default_rng(7), 10)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@settings(max_examples=200, derandomize=True)
@given(st.floats(0, 359.999), st.floats(-90, 90))
def test_unit_roundtrip(ra, dec):
    r, d = unit_to_radec(radec_to_unit(ra, dec))
    assert d == pytest.approx(dec, abs=1e-9)
    if abs(dec) < 89.9999:
        assert angular_separation_deg(r, d, ra, dec) < 1e-9


def test_separation_hand_values():
    assert angular_separation_deg(0, 0, 90, 0) == pytest.approx(90)
    assert angular_separation_deg(10, 89, 190, 89) == pytest.approx(2)
    assert angular_separation_deg(359.5, 0, 0.5, 0) == pytest.approx(1)


def test_sensor_axes_orthonormal_and_roll():
    b, u, v = sensor_axes(np.array([30.0]), np.array([45.0]), np.array([0.0]))
    for a in (b, u, v):
        assert np.linalg.norm(a) == pytest.approx(1)
    assert abs(np.dot(b[0], u[0])) < 1e-12 and abs(np.dot(u[0], v[0])) < 1e-12
    assert u[0][2] == pytest.approx(0)  # east has no z at roll 0
    _, u90, v90 = sensor_axes(np.array([30.0]), np.array([45.0]), np.array([90.0]))
    assert np.allclose(v90, u) and np.allclose(u90, -v)  # roll 90 (the PA of y, north through east): y points east


def test_one_roll_convention_for_the_sensor_and_the_camera():
    """sensor_axes and attitude_matrix are one convention: R's rows are (u, v, b) at the same roll."""
    from starsieve.identify.attitude import attitude_matrix, boresight_roll

    rng = np.random.default_rng(3)
    ra, dec, roll = rng.uniform(0, 360, 50), rng.uniform(-89, 89, 50), rng.uniform(0, 360, 50)
    b, u, v = sensor_axes(ra, dec, roll)
    R = attitude_matrix(ra, dec, roll)
    assert np.allclose(R[:, 0], u) and np.allclose(R[:, 1], v) and np.allclose(R[:, 2], b)
    assert np.allclose(boresight_roll(R)[2], roll)


def test_in_rectangle_edges():
    # boresight (0, 0), roll 0: x is east (RA), y is north (Dec). A 10 x 4 field.
    b, u, v = sensor_axes(np.zeros(4), np.zeros(4), np.zeros(4))
    stars = radec_to_unit(np.array([4.9, 5.1, 0.0, 0.0]), np.array([0.0, 0.0, 1.9, 2.1]))
    assert in_rectangle(stars, b, u, v, 5.0, 2.0).tolist() == [True, False, True, False]
    # the same field rolled by 90 deg swaps the axes
    b, u, v = sensor_axes(np.zeros(4), np.zeros(4), np.full(4, 90.0))
    assert in_rectangle(stars, b, u, v, 5.0, 2.0).tolist() == [False, False, True, True]


def test_in_rectangle_corner_is_the_circumscribed_radius():
    # the field's corner lies exactly eta from the boresight (eq. 7-9)
    from starsieve.sensor import circumscribed_radius_deg
    t = np.tan(np.radians(7.5))
    corner = np.array([[1.0, t, t]]) / np.linalg.norm([1.0, t, t])
    ra, dec = unit_to_radec(corner)
    assert angular_separation_deg(0, 0, ra[0], dec[0]) == pytest.approx(circumscribed_radius_deg(15, 15))
    b, u, v = sensor_axes(np.zeros(1), np.zeros(1), np.zeros(1))
    inside = radec_to_unit(ra * 0.999, dec * 0.999)
    assert in_rectangle(inside, b, u, v, 7.5, 7.5)[0]
    # behind the sensor is never inside, even if the ratios fit
    assert not in_rectangle(-b, b, u, v, 7.5, 7.5)[0]
