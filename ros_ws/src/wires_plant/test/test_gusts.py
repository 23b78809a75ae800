"""1-cosine gust, TM-600 (2.6) / (2.8)."""
import math

import numpy as np
import pytest

from wires_plant.gusts import OneMinusCosineGust

U0, VM, DM = 40.0, 3.7, 55.0      # TM-600 table 1


def test_profile_reproduces_tm600_shape():
    gust = OneMinusCosineGust(VM, DM, start_time_s=1.0)
    assert gust.speed(0.999, U0) == 0.0
    assert gust.speed(1.0, U0) == 0.0
    assert gust.speed(1.0 + 0.5 * DM / U0, U0) == pytest.approx(VM / 2, rel=1e-12)
    assert gust.speed(1.0 + DM / U0, U0) == pytest.approx(VM, rel=1e-12)
    assert gust.speed(50.0, U0) == VM
    x = np.linspace(0.0, DM, 23)
    expected = VM / 2 * (1 - np.cos(np.pi * x / DM))
    assert [gust.profile(xi) for xi in x] == pytest.approx(expected, abs=1e-12)


def test_rate_is_tm600_2_8_and_the_derivative_of_the_speed():
    gust = OneMinusCosineGust(VM, DM)
    t = np.linspace(-0.2, 1.6, 181)
    analytic = np.where((t >= 0) & (t <= DM / U0), math.pi * U0 * VM / (2 * DM) * np.sin(math.pi * U0 * t / DM), 0.0)
    assert [gust.rate(ti, U0) for ti in t] == pytest.approx(analytic, abs=1e-12)
    h = 1e-6
    for ti in (0.3, 0.7, 1.2):
        numeric = (gust.speed(ti + h, U0) - gust.speed(ti - h, U0)) / (2 * h)
        assert numeric == pytest.approx(gust.rate(ti, U0), rel=1e-6)


def test_direction_and_validation():
    gust = OneMinusCosineGust(-2.0, 10.0, direction_ned=(0.0, 3.0, 0.0))
    assert gust.velocity_ned(10.0, 50.0) == pytest.approx([0.0, -2.0, 0.0])
    with pytest.raises(ValueError, match="length_m"):
        OneMinusCosineGust(1.0, 0.0)
    with pytest.raises(ValueError, match="direction_ned"):
        OneMinusCosineGust(1.0, 5.0, direction_ned=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="airspeed"):
        gust.speed(1.0, -1.0)
