"""Servo models: exact discretization against analytic step responses, limits, failures."""
import math

import numpy as np
import pytest

from wires_control.servo import DEG, ServoBank, SurfaceConfig

FREE = dict(rate_limit_rps=1e6, command_limit_rad=1.0, travel_limit_rad=1.0)


def second_order_step(t, omega, zeta):
    """Unit-step response of omega^2 / (s^2 + 2 zeta omega s + omega^2) and its rate."""
    wd = omega * math.sqrt(1.0 - zeta ** 2)
    decay = np.exp(-zeta * omega * t)
    position = 1.0 - decay * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))
    rate = decay * omega ** 2 / wd * np.sin(wd * t)
    return position, rate


def run(bank, command, steps, dt):
    history = [bank.step(dt, command) for _ in range(steps)]
    return np.array([h[0] for h in history]), np.array([h[1] for h in history])


def test_second_order_exact_discretization_matches_analytic_step():
    config = SurfaceConfig(name="e", frequency_hz=4.0, damping=1 / math.sqrt(2), **FREE)
    bank = ServoBank([config])
    dt, amplitude = 0.013, 2.0 * DEG                      # odd dt: exactness does not need small dt
    position, rate = run(bank, [amplitude], 150, dt)
    t = dt * np.arange(1, 151)
    expected_position, expected_rate = second_order_step(t, config.omega, config.damping)
    np.testing.assert_allclose(position[:, 0], amplitude * expected_position, atol=1e-12)
    np.testing.assert_allclose(rate[:, 0], amplitude * expected_rate, atol=1e-10)


def test_first_order_exact_discretization_matches_analytic_step():
    config = SurfaceConfig(name="f", order=1, time_constant_s=0.2, **FREE)
    bank = ServoBank([config])
    dt, amplitude = 0.05, 3.0 * DEG
    position, rate = run(bank, [amplitude], 40, dt)
    t = dt * np.arange(1, 41)
    np.testing.assert_allclose(position[:, 0], amplitude * (1 - np.exp(-t / 0.2)), atol=1e-13)
    np.testing.assert_allclose(rate[:, 0], amplitude / 0.2 * np.exp(-t / 0.2), atol=1e-12)


def test_rate_limit_gives_ramp_at_the_limit():
    limit = 60.0 * DEG
    bank = ServoBank([SurfaceConfig(name="e", rate_limit_rps=limit)])
    dt = 0.01
    position, rate = run(bank, [15.0 * DEG], 60, dt)
    steps = np.diff(np.r_[0.0, position[:, 0]])
    assert np.all(steps <= limit * dt + 1e-15)
    assert np.all(np.abs(rate) <= limit + 1e-12)
    # a 4 Hz servo commanded 15 deg wants ~200 deg/s: it rides the limit for a while
    np.testing.assert_allclose(steps[5:15], limit * dt, rtol=1e-12)


def test_travel_and_command_limits():
    config = SurfaceConfig(name="e", command_limit_rad=30 * DEG, travel_limit_rad=20 * DEG,
                           rate_limit_rps=1e3)
    bank = ServoBank([config])
    position, rate = run(bank, [50 * DEG], 300, 0.01)
    assert np.max(position) == pytest.approx(20 * DEG, abs=1e-15)
    assert position[-1, 0] == pytest.approx(20 * DEG, abs=1e-15) and rate[-1, 0] == 0.0
    bank = ServoBank([SurfaceConfig(name="e", command_limit_rad=5 * DEG, **{
        k: v for k, v in FREE.items() if k != "command_limit_rad"})])
    position, _ = run(bank, [50 * DEG], 500, 0.01)
    assert position[-1, 0] == pytest.approx(5 * DEG, abs=1e-9)      # clipped command, settled


def test_failures_stuck_hard_over_zero():
    bank = ServoBank.default()
    bank.set_failure("elevon_left", "stuck", start_time_s=0.2)
    bank.set_failure(1, "hard_over", start_time_s=0.0, direction=-1)
    bank.set_failure("rudder", "zero", start_time_s=0.5)
    dt = 0.01
    command = np.array([10.0, 10.0, 10.0]) * DEG
    positions = np.array([bank.step(dt, command)[0] for _ in range(300)])
    frozen = positions[19, 0]                        # step starting at t = 0.19 is the last free one
    assert 5 * DEG < frozen < 11 * DEG
    np.testing.assert_array_equal(positions[20:, 0], frozen)
    assert positions[-1, 1] == pytest.approx(-20 * DEG, abs=1e-6)
    assert positions[49, 2] > 5 * DEG and abs(positions[-1, 2]) < 0.05 * DEG
    bank.set_failure("rudder", None)
    assert bank.state.time == pytest.approx(3.0)


def test_validation_names_the_field():
    with pytest.raises(ValueError, match="frequency_hz"):
        SurfaceConfig(name="e", frequency_hz=-1.0)
    with pytest.raises(ValueError, match="order"):
        SurfaceConfig(name="e", order=3)
    with pytest.raises(ValueError, match="rate_limit_deg_s|unknown field 'rate'"):
        SurfaceConfig.from_mapping("e", {"rate": 60})
    with pytest.raises(ValueError, match="rate_limit_deg_s must be > 0"):
        SurfaceConfig.from_mapping("e", {"rate_limit_deg_s": -5})
    config = SurfaceConfig.from_mapping("e", {"rate_limit_deg_s": 60, "frequency_hz": 6})
    assert config.rate_limit_rps == pytest.approx(60 * DEG) and config.frequency_hz == 6
    bank = ServoBank.default()
    with pytest.raises(ValueError, match="command"):
        bank.step(0.01, [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="dt"):
        bank.step(0.0, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="failure mode"):
        bank.set_failure("rudder", "melted")
    with pytest.raises(ValueError, match="surface"):
        bank.set_failure("aileron", "stuck")


def test_bank_from_scenario_mapping():
    bank = ServoBank.from_mapping(
        {"elevon_left": {"rate_limit_deg_s": 60}, "elevon_right": None, "rudder": {"order": 1}},
        failures=[{"surface": "rudder", "mode": "stuck", "start_time_s": 0.0}])
    assert bank.names == ("elevon_left", "elevon_right", "rudder")
    assert bank.configs[0].rate_limit_rps == pytest.approx(60 * DEG) and bank.configs[2].order == 1
    position, rate = bank.step(0.01, [0.1, 0.1, 0.1])
    assert position[2] == 0.0 and rate[2] == 0.0 and position[1] > 0.0
    with pytest.raises(ValueError, match="failure entry"):
        ServoBank.from_mapping({"rudder": {}}, failures=[{"surface": "rudder", "mode": "zero", "at": 1}])
