import math

import pytest

from starsieve import ParameterError, Sensor, circumscribed_radius_deg
from starsieve.sensor import parse_fov


def test_circumscribed_radius_matches_paper_eq9():
    # seed 000, eq. 9: 15 x 15 deg -> 10.5468 deg
    assert circumscribed_radius_deg(15, 15) == pytest.approx(10.5468, abs=5e-5)
    assert Sensor().circumscribed_radius_deg == pytest.approx(10.5468, abs=5e-5)


def test_circumscribed_radius_hand_computed():
    # tan^2 eta = tan^2 4 + tan^2 4 for an 8 x 8 field
    t = math.tan(math.radians(4))
    assert circumscribed_radius_deg(8, 8) == pytest.approx(math.degrees(math.atan(t * math.sqrt(2))), rel=1e-12)
    # a 20 x 0+ strip tends to half its long side
    assert circumscribed_radius_deg(20, 1e-9) == pytest.approx(10.0, abs=1e-6)
    # the gnomonic circle is larger than the flat-sky half diagonal
    assert circumscribed_radius_deg(15, 15) > 7.5 * math.sqrt(2) - 0.2


def test_inscribed_and_diagonal():
    s = Sensor(fov_x_deg=10, fov_y_deg=16)
    assert s.inscribed_radius_deg == 5
    assert s.diagonal_deg == pytest.approx(2 * circumscribed_radius_deg(10, 16))


def test_circle_sensor():
    s = Sensor(fov_x_deg=20, fov_y_deg=20, shape="circle")
    assert s.circumscribed_radius_deg == s.inscribed_radius_deg == 10


@pytest.mark.parametrize("kw, text", [
    ({"fov_x_deg": 95}, "fov_x_deg = 95 is out of range (0.0, 90.0]"),
    ({"fov_y_deg": 0}, "fov_y_deg = 0 is out of range"),
    ({"min_sep_deg": -1}, "min_sep_deg = -1"),
    ({"stars_per_fov": 0}, "stars_per_fov = 0"),
    ({"min_stars": 16}, "min_stars = 16 is out of range [1, stars_per_fov = 15]"),
    ({"mag_limit": float("nan")}, "mag_limit = nan"),
    ({"shape": "hexagon"}, "shape = 'hexagon'"),
])
def test_bad_parameters_name_value_and_range(kw, text):
    with pytest.raises(ParameterError, match=text.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")
                       .replace("]", r"\]")):
        Sensor(**kw)


def test_parse_fov():
    assert parse_fov("15x15") == (15, 15, "rectangle")
    assert parse_fov("8X12.5") == (8, 12.5, "rectangle")
    # one number is F x F in every command (a build's square, as an image's width is F across); a circle is
    # said so
    assert parse_fov("20") == (20, 20, "rectangle")
    assert parse_fov("circle:20") == parse_fov(" Circle:20 ") == (20, 20, "circle")
    for bad in ("15by15", "circle:20x20", "circle:", "circle20", "20c"):
        with pytest.raises(ParameterError, match="circle:D"):
            parse_fov(bad)
    assert Sensor(20, 20, "circle").fov_label() == "circle:20" and Sensor(15, 15).fov_label() == "15x15"
