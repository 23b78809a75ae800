"""Steady wind profile (AERO.md 5.2 presets)."""
import math

import numpy as np
import pytest

from wires_plant.wind import PRESETS, WindProfile


def test_moderate_preset_interpolates_table_from_west():
    profile = WindProfile.preset("moderate")
    assert profile.wind_ned(0.0) == pytest.approx([0.0, 3.0, 0.0], abs=1e-12)        # from 270 -> blows east
    assert profile.wind_ned(5000.0) == pytest.approx([0.0, 16.0, 0.0], abs=1e-12)     # between 14 and 18
    assert profile.wind_ned(250.0)[1] == pytest.approx(4.5)
    assert profile.wind_ned(100_000.0)[1] == pytest.approx(15.0)                       # held beyond the table


def test_presets_and_direction_override():
    assert np.all(WindProfile.preset("calm").wind_ned(8000.0) == 0.0)
    strong = WindProfile.preset("strong", from_deg=0.0)                                # from north
    assert strong.wind_ned(10_000.0) == pytest.approx([-75.0, 0.0, 0.0], abs=1e-12)
    assert set(PRESETS) == {"calm", "moderate", "strong"}


def test_direction_interpolates_the_short_way_round():
    profile = WindProfile([0.0, 1000.0], [10.0, 10.0], [math.radians(350.0), math.radians(10.0)])
    wind = profile.wind_ned(500.0)                                                      # from north
    assert wind == pytest.approx([-10.0, 0.0, 0.0], abs=1e-9)


def test_validation():
    with pytest.raises(ValueError, match="wind preset"):
        WindProfile.preset("hurricane")
    with pytest.raises(ValueError, match="strictly increasing"):
        WindProfile([0.0, 0.0], [1.0, 2.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="speed_mps"):
        WindProfile([0.0], [-1.0], [0.0])
    with pytest.raises(ValueError, match="altitude_m"):
        WindProfile.constant(5.0, 90.0).wind_ned(float("nan"))
