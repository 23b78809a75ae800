"""Pre-flight check (wires_control.analysis.preflight): the ATF of the scenario's law on its
servo (4.3-6; first order as a relative-degree-1 layer), the rate limit's describing function,
the warnings naming the fields, the CLI."""
import json
import math

import numpy as np
import pytest

from wires_control.analysis.atf import chapter4_atf
from wires_control.analysis.cli import main as analyze
from wires_control.analysis.preflight import preflight_check, servo_describing_function
from wires_control.servo import SurfaceConfig
from wires_msgs.scenario import load_scenario

ZETA = 1.0 / math.sqrt(2.0)
OMEGA = 2.0 * math.pi                                  # the default 1 Hz law


def check(*overrides):
    return preflight_check(load_scenario(overrides=list(overrides)))


def test_default_flight_is_ok_with_the_chapter4_poles():
    """4 Hz servo under the 1 Hz law: ratio 4, the double pair at 2 Hz damped 0.707 (4.3-6)."""
    result = check()
    assert result["status"] == "ok" and result["warnings"] == []
    expected = np.sort_complex(np.roots(chapter4_atf(OMEGA, 4.0 * OMEGA)[1]))
    for axis in ("alpha", "beta", "bank"):
        atf = result["axes"][axis]
        poles = np.sort_complex(np.array([complex(*p) for p in atf["poles"]]))
        np.testing.assert_allclose(poles, expected, rtol=1e-9)
        assert atf["servo_ratio"] == pytest.approx(4.0)
        assert atf["min_damping"] == pytest.approx(ZETA, rel=1e-6)
    assert result["rate_limit"]["alpha"]["gain_margin_db"] >= 6.0


def test_first_order_servo_of_the_issue_is_marginal_with_its_exact_poles():
    """T_a = 0.1 s under 1 Hz (bandwidth ratio 1/(2 pi 0.1 s) / 1 Hz = 1.59): the ATF
    T_a s^3 + s^2 + K_D s + K_P is stable but damped 0.244 (< 0.35): marginal, the warning names
    the fields and gives the poles."""
    result = check("actuators.model=first_order")
    assert result["status"] == "marginal"
    expected = np.roots([0.1, 1.0, 2.0 * ZETA * OMEGA, OMEGA ** 2])
    poles = np.array([complex(*p) for p in result["axes"]["alpha"]["poles"]])
    for pole in expected:
        assert np.min(np.abs(poles - pole)) < 1e-9 * abs(pole)
    assert result["axes"]["alpha"]["servo_ratio"] == pytest.approx(1.0 / (0.1 * OMEGA))
    assert result["axes"]["alpha"]["min_damping"] == pytest.approx(0.244, abs=1e-3)
    (warning,) = result["warnings"]
    for text in ("actuators.time_constant_s 0.1", "control.omega_hz 1", "ratio 1.59", "-1.96"):
        assert text in warning


def test_second_order_servo_at_twice_the_law_is_unstable():
    """Ratio 2 with both dampings 1/sqrt(2): the Routh-Hurwitz limit, poles on the jw axis."""
    result = check("actuators.omega_hz=2.0")
    assert result["status"] == "unstable"
    assert not result["axes"]["bank"]["stable"]
    assert any("actuators.omega_hz 2" in w and "unstable" in w for w in result["warnings"])


def test_rate_limit_limit_cycle_and_the_feedback_that_holds_it():
    """60 deg/s under the 1 Hz law: a limit cycle is predicted (gain margin < 0 dB at full
    command amplitude); the 0.6 Hz model-following feedback keeps the 6 dB margin."""
    result = check("actuators.rate_limit_dps=60")
    assert result["status"] == "unstable"
    margin = result["rate_limit"]["alpha"]
    assert margin["gain_margin_db"] < 0.0 and margin["rate_limited"]
    assert margin["amplitude_deg"] == pytest.approx(20.0)
    assert any("actuators.rate_limit_dps 60" in w and "limit cycle" in w
               for w in result["warnings"])
    held = check("actuators.rate_limit_dps=60", "control.feedback_omega_hz=0.6")
    assert held["status"] == "ok" and held["rate_limit"]["alpha"]["gain_margin_db"] > 6.0


def test_servo_describing_function_linear_and_rate_saturated():
    """Small amplitude: the transfer function (A-83-a); far beyond the rate limit R a (nearly
    lag-free) servo gives a triangle wave of amplitude a = pi R / (2 omega) turning where the
    input crosses it: first harmonic 4 R / (pi omega A), lagging 90 deg - asin(a / A) (the rate
    limiter's describing function), to 2 % and one sample (3 deg: 120 per cycle)."""
    servo = SurfaceConfig(name="e")
    omega = 9.0
    num, den = servo.transfer()
    linear = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
    assert servo_describing_function(servo, math.radians(1.0), omega) == pytest.approx(linear)
    fast = SurfaceConfig(name="e", order=1, time_constant_s=1e-4, rate_limit_rps=0.05,
                         command_limit_rad=1.0, travel_limit_rad=1.0)
    amplitude, omega = 1.0, 5.0
    value = servo_describing_function(fast, amplitude, omega)
    assert abs(value) == pytest.approx(4.0 * 0.05 / (math.pi * omega * amplitude), rel=0.02)
    lag = 90.0 - math.degrees(math.asin(math.pi * 0.05 / (2.0 * omega) / amplitude))
    assert math.degrees(np.angle(value)) == pytest.approx(-lag, abs=3.0)


def test_non_inversion_law_is_not_applicable():
    assert check("control.law=sas")["status"] == "not_applicable"


def test_cli_json_and_bad_scenario(capsys):
    assert analyze(["preflight", "--set", "actuators.model=first_order", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "marginal"
    with pytest.raises(SystemExit) as error:
        analyze(["preflight", "--set", "actuators.rate_limit_dps=-1"])
    assert error.value.code == 2
    assert "actuators.rate_limit_dps" in capsys.readouterr().err
