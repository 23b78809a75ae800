"""Combined wind environment (steady + 1-cosine gusts + Dryden turbulence)."""
import types

import numpy as np
import pytest

from wires_plant.environment import Environment
from wires_plant.gusts import OneMinusCosineGust
from wires_plant.turbulence import DrydenParameters, DrydenTurbulence
from wires_plant.wind import WindProfile


def test_sum_of_steady_wind_and_gust():
    env = Environment(WindProfile.preset("moderate"), [OneMinusCosineGust(3.7, 55.0, 1.0)], airspeed_mps=40.0)
    position = np.array([0.0, 0.0, -5000.0])
    assert env.wind_ned(0.5, position) == pytest.approx([0.0, 16.0, 0.0], abs=1e-12)
    assert env.wind_ned(10.0, position) == pytest.approx([0.0, 16.0, 3.7], abs=1e-12)
    assert env.wind_rate_ned(1.0 + 0.5 * 55.0 / 40.0, position)[2] == pytest.approx(np.pi * 40 * 3.7 / (2 * 55))


def test_turbulence_independent_of_query_pattern_and_rotated_by_heading():
    params = DrydenParameters((1.0, 2.0, 3.0), (50.0, 50.0, 50.0))
    coarse = Environment(turbulence=DrydenTurbulence(4, params), airspeed_mps=40.0, heading_rad=np.pi / 2)
    fine = Environment(turbulence=DrydenTurbulence(4, params), airspeed_mps=40.0, heading_rad=np.pi / 2)
    raw = DrydenTurbulence(4, params)
    p = np.zeros(3)
    for k in range(1, 50):
        t = 0.01 * k
        for sub in (0.25, 0.5, 0.5, 0.75):                 # RK4-like sub-step queries
            fine.wind_ned(t - 0.01 + sub * 0.01, p)
        u, v, w = raw.step(0.01, 40.0, 0.0)
        assert fine.wind_ned(t, p) == pytest.approx(coarse.wind_ned(t, p), abs=1e-15)
        assert coarse.wind_ned(t, p) == pytest.approx([-v, u, w], abs=1e-12)   # heading east
    with pytest.raises(ValueError, match="before the turbulence buffer"):
        coarse.wind_ned(0.1, p)


def test_from_scenario_section():
    section = types.SimpleNamespace(
        wind=types.SimpleNamespace(profile="strong", direction_from_deg=180.0, scale=0.5),
        gusts=[types.SimpleNamespace(start_s=2.0, amplitude_mps=-3.0, length_m=100.0, axis="east")],
        turbulence=types.SimpleNamespace(enabled=True, intensity="moderate", sigma_scale=0.0,
                                         scale_length_m=533.0, seed=2))
    env = Environment.from_scenario(section, airspeed_mps=100.0)
    wind = env.wind_ned(60.0, np.array([0.0, 0.0, -10_000.0]))
    assert wind == pytest.approx([37.5, -3.0, 0.0], abs=1e-12)         # from south, half of 75 m/s
    section.gusts[0].axis = "body_z"
    with pytest.raises(ValueError, match="axis"):
        Environment.from_scenario(section, airspeed_mps=100.0)
