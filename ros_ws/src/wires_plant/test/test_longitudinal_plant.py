"""The chapter-4 longitudinal plant (step/outputs interface of the plant node)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wires_plant.longitudinal import LongitudinalModel
from wires_plant.longitudinal_plant import LongitudinalPlant
from wires_plant.trim import chapter4_environment, chapter4_trim

ALPHA0 = math.radians(5.0)


def _plant(model, substeps=4, limit=None):
    trim = chapter4_trim(ALPHA0)
    x1 = (trim.airspeed_mps, trim.alpha_rad, 0.0, trim.pitch_rad)
    return LongitudinalPlant(model, x1, 5000.0, chapter4_environment()[2], heading_rad=math.pi / 2,
                             substeps=substeps, surface_limits_rad=limit), trim


def test_the_trim_is_a_steady_glide():
    plant, trim = _plant(LongitudinalModel())
    elevons = (np.array([trim.elevator_rad, trim.elevator_rad, 0.0]), np.zeros(3))
    for _ in range(100):
        plant.step(0.01, elevons)
    out = plant.outputs()
    assert out.airspeed == pytest.approx(trim.airspeed_mps, rel=1e-9)
    assert out.alpha == pytest.approx(ALPHA0, rel=1e-9)
    assert out.euler[1] == pytest.approx(trim.pitch_rad, rel=1e-9)
    sink = trim.airspeed_mps * math.sin(trim.flight_path_rad)          # heading east: north = 0
    assert out.height_m == pytest.approx(5000.0 + sink * 1.0, rel=1e-9)
    assert out.position_ned[1] == pytest.approx(trim.airspeed_mps * math.cos(trim.flight_path_rad), rel=1e-9)
    assert out.velocity_ned[2] == pytest.approx(-sink, rel=1e-9)
    # in the trimmed glide the aerodynamic force balances gravity: |specific force| = g cos 0
    assert np.linalg.norm(out.specific_force_body) == pytest.approx(chapter4_environment()[1], rel=1e-6)


def test_a_step_matches_the_model_integrated_with_the_ramped_elevator():
    model = LongitudinalModel()
    plant, trim = _plant(model, substeps=8)
    position, rate = np.radians(-2.0), np.radians(30.0)                # mean of the elevons
    plant.step(0.05, (np.array([position - 0.1, position + 0.1, 0.3]), np.array([rate, rate, 1.0])))
    x0 = [trim.airspeed_mps, ALPHA0, 0.0, trim.pitch_rad]
    reference = solve_ivp(lambda t, x: model.derivative(x, position + rate * t), (0.0, 0.05), x0,
                          rtol=1e-12, atol=1e-14).y[:, -1]
    # RK4 over the piecewise-linear coefficient table (0.05 deg samples): 1e-8 relative
    assert np.allclose(plant.state[:4], reference, rtol=1e-7, atol=1e-9)
    assert plant.outputs().surfaces[0] == pytest.approx(position - 0.1 + rate * 0.05)


def test_the_surfaces_are_clipped_to_the_travel_limit():
    model = LongitudinalModel()
    free, trim = _plant(model)
    limited, _ = _plant(model, limit=math.radians(1.0))
    state = (np.radians([5.0, 5.0, 0.0]), np.zeros(3))
    free.step(0.1, state)
    limited.step(0.1, state)
    assert limited.outputs().surfaces[0] == pytest.approx(math.radians(1.0))
    # the pitch rate grows with the elevator off its trim (4.2-7-g): (1 - de0) / (5 - de0)
    de0 = math.degrees(trim.elevator_rad)
    assert limited.state[2] == pytest.approx(free.state[2] * (1.0 - de0) / (5.0 - de0), rel=0.05)


def test_bad_input_raises():
    plant, _ = _plant(LongitudinalModel())
    with pytest.raises(ValueError, match="dt"):
        plant.step(0.0, (np.zeros(3), np.zeros(3)))
    with pytest.raises(ValueError, match="surface_state"):
        plant.step(0.01, (np.zeros(2), np.zeros(3)))
    with pytest.raises(ValueError, match="density_kgm3"):
        LongitudinalPlant(LongitudinalModel(), (100.0, 0.1, 0.0, 0.0), 5000.0, 0.0)
