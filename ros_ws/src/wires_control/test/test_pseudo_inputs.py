"""Pseudo-inputs: PD (4.2-23/24), PID (D-47/D-49) gains, discrete and continuous forms, anti-windup."""
import math

import numpy as np
import pytest

from wires_control.pseudo_inputs import (PDPseudoInput, PIDPseudoInput, pid_gains,
                                         ziegler_nichols_gains)

ZETA = 1.0 / math.sqrt(2.0)
OMEGAS = np.array([2 * math.pi * 1.0, 2 * math.pi * 0.8, 2 * math.pi * 0.4])   # alpha, beta, bank


def test_pd_law_vectorised_over_three_axes_and_single_axis():
    law = PDPseudoInput(OMEGAS, ZETA)
    y, y_dot, y_com = np.array([0.1, -0.02, 0.3]), np.array([0.5, 0.1, -0.2]), np.array([0.2, 0.0, 0.0])
    expected = -OMEGAS ** 2 * (y - y_com) - 2 * ZETA * OMEGAS * y_dot          # (4.2-23/24)
    np.testing.assert_allclose(law.step(0.01, y, y_dot, y_com), expected, rtol=1e-15)
    single = PDPseudoInput(OMEGAS[0], ZETA)
    assert single.compute(y[0], y_dot[0], y_com[0]) == pytest.approx(expected[0], rel=1e-15)
    for (n_com, n_fb, den), omega in zip(law.polynomials(), OMEGAS):
        np.testing.assert_allclose(n_fb, [2 * ZETA * omega, omega ** 2])
        np.testing.assert_allclose(n_com, [omega ** 2])


def test_pd_ideal_transfer_has_the_design_poles():
    num, den = PDPseudoInput(OMEGAS[1], ZETA).ideal_transfer()
    poles = np.roots(den)
    np.testing.assert_allclose(np.abs(poles), OMEGAS[1], rtol=1e-12)
    np.testing.assert_allclose(-poles.real / np.abs(poles), ZETA, rtol=1e-12)
    assert np.polyval(num, 0) / np.polyval(den, 0) == pytest.approx(1.0)


def test_pid_gains_place_the_pole_at_0161_omega():
    kp, ki, kd = pid_gains(OMEGAS, ZETA)
    for i, omega in enumerate(OMEGAS):
        poles = np.sort_complex(np.roots([1.0, kd[i], kp[i], ki[i]]))           # (D-48) denominator
        real = poles[np.abs(poles.imag) < 1e-9]
        assert real[0] == pytest.approx(-0.161 * omega, rel=1e-9)               # (D-6): s + T
        pair = poles[np.abs(poles.imag) > 1e-9]
        np.testing.assert_allclose(np.abs(pair), omega, rtol=1e-9)
        np.testing.assert_allclose(-pair.real / np.abs(pair), ZETA, rtol=1e-9)


def test_ziegler_nichols_table_d2_corrected():
    omega = 3.0
    kp, ki, kd = ziegler_nichols_gains(omega)
    period = 2 * math.pi / omega
    assert kp == pytest.approx(0.6 * omega ** 2)
    assert kp / ki == pytest.approx(0.5 * period)                               # T_I = 0.5 T_C
    assert kd / kp == pytest.approx(0.125 * period)                             # T_D = 0.125 T_C


def test_pid_discrete_integrator_clamp_and_continuous_form():
    pid = PIDPseudoInput(OMEGAS, ZETA, integrator_limit=[1.0, 0.05, 1.0])
    error = np.array([0.1, 0.1, -0.2])
    for _ in range(100):
        v = pid.step(0.01, error, 0.0, 0.0)
    np.testing.assert_allclose(pid.integral, [0.1, 0.05, -0.2], rtol=1e-12)    # Euler; clamp on axis 2
    held = np.array([0.099, 0.05, -0.198])                                       # state before the last step
    np.testing.assert_allclose(v, -pid.kp * error - pid.ki * held, rtol=1e-12)
    rate = pid.integral_derivative(error, 0.0, pid.integral)
    np.testing.assert_allclose(rate, [0.1, 0.0, -0.2])                          # no outward motion at the limit
    pid.reset()
    assert np.all(pid.integral == 0.0)


def _double_integrator_overshoot(anti_windup, v_max, dt=1e-3, duration=15.0):
    """y'' = sat(v): the saturation an inversion sees when the surfaces hit their stops."""
    pid = PIDPseudoInput(OMEGAS[0], ZETA)
    y = y_dot = peak = 0.0
    for _ in range(int(duration / dt)):
        v = pid.compute(y, y_dot, 1.0)
        achieved = float(np.clip(v, -v_max, v_max))
        pid.advance(dt, y, 1.0, v, achieved if anti_windup else None)
        y_dot += dt * achieved
        y += dt * y_dot
        peak = max(peak, y)
    return 100.0 * (peak - 1.0), abs(y - 1.0)


def test_back_calculation_prevents_windup_and_is_inert_without_saturation():
    wound, _ = _double_integrator_overshoot(False, v_max=3.0)
    protected, final_error = _double_integrator_overshoot(True, v_max=3.0)
    assert wound > 80.0                      # measured 93 %: the winding of the thesis's PID run
    assert protected < 10.0 and final_error < 1e-6       # measured 5.9 %
    free = _double_integrator_overshoot(False, v_max=1e3)[0]
    assert _double_integrator_overshoot(True, v_max=1e3)[0] == pytest.approx(free, abs=1e-12)
    assert free == pytest.approx(20.0, abs=0.3)          # the 20 % design (Euler, dt 1 ms)


def test_validation_names_the_argument():
    with pytest.raises(ValueError, match="omega"):
        PDPseudoInput(-1.0, ZETA)
    with pytest.raises(ValueError, match="zeta"):
        PIDPseudoInput(1.0, [0.7, np.nan])
    with pytest.raises(ValueError, match="integrator_limit"):
        PIDPseudoInput(1.0, ZETA, integrator_limit=0.0)
    with pytest.raises(ValueError, match="dt"):
        PIDPseudoInput(1.0, ZETA).advance(0.0, 0.1, 0.0)


def test_model_following_command_response_is_the_reference_model():
    """y/y_com of the model-following law on a double integrator is (4.3-7) at omega whatever
    the feedback frequency (the error loop's polynomial cancels), to 1e-12 on the jw axis."""
    from wires_control.pseudo_inputs import ModelFollowingPseudoInput
    law = ModelFollowingPseudoInput(OMEGAS, ZETA, 0.6 * OMEGAS, 0.8)
    for (num, den), omega in zip(law.ideal_transfer(), OMEGAS):
        for w in omega * np.array([0.1, 1.0, 3.0]):
            s = 1j * w
            ideal = omega ** 2 / (s * s + 2 * ZETA * omega * s + omega ** 2)
            assert abs(np.polyval(num, s) / np.polyval(den, s) - ideal) < 1e-12 * abs(ideal)


def test_model_following_atf_poles_are_the_reference_and_the_feedback_loop():
    """On a second-order servo the ATF's poles are the reference model's (omega, zeta) and the
    chapter-4 ATF (4.3-6) of the PD law at the feedback frequency."""
    from wires_control.analysis.atf import chapter4_atf, layered_transfer
    from wires_control.pseudo_inputs import ModelFollowingPseudoInput
    omega, feedback, servo = 2 * math.pi, 2 * math.pi * 0.6, 2 * math.pi * 4.0
    law = ModelFollowingPseudoInput(omega, ZETA, feedback, ZETA)
    _, den = layered_transfer([(law.polynomials(), 2), (PDPseudoInput(servo, ZETA).polynomials(), 2)])
    expected = np.concatenate([np.roots([1.0, 2 * ZETA * omega, omega ** 2]),
                               np.roots(chapter4_atf(feedback, servo)[1])])
    got = np.roots(den)
    for pole in expected:
        assert np.min(np.abs(got - pole)) < 1e-6 * abs(pole)
    assert got.size == expected.size


def test_model_following_on_a_double_integrator_follows_the_reference_step():
    """Discrete loop on y'' = v (v held over each 1 ms step): the output follows the reference
    model's step response (4.3-7) and the reference within omega dt of the step (the hold lags
    by half a step; at most about 0.16 omega dt at the response's peak rate)."""
    from wires_control.pseudo_inputs import ModelFollowingPseudoInput
    omega, dt = 2 * math.pi, 1e-3
    law = ModelFollowingPseudoInput(omega, ZETA, 0.5 * omega, ZETA)
    y = y_dot = 0.0
    worst = 0.0
    for k in range(3000):
        v = law.compute(y, y_dot, 1.0)
        law.advance(dt, 1.0)
        y, y_dot = y + y_dot * dt + 0.5 * v * dt * dt, y_dot + v * dt
        t = (k + 1) * dt
        wd = omega * math.sqrt(1 - ZETA ** 2)
        ideal = 1 - math.exp(-ZETA * omega * t) * (math.cos(wd * t) + ZETA * omega / wd * math.sin(wd * t))
        assert abs(y - ideal) < omega * dt
        worst = max(worst, abs(float(law.reference[0]) - y))
    assert worst < omega * dt


def test_model_following_needs_pd_and_positive_feedback():
    from wires_control.hdi import AttitudeControllerConfig
    with pytest.raises(ValueError, match="feedback_omega_hz"):
        AttitudeControllerConfig.from_mapping({"pseudo_input": {"law": "pid", "feedback_omega_hz": 0.5}})
    with pytest.raises(ValueError, match="feedback_omega_hz"):
        AttitudeControllerConfig.from_mapping({"pseudo_input": {"feedback_omega_hz": -1.0}})
    config = AttitudeControllerConfig.from_mapping({"pseudo_input": {"feedback_omega_hz": 0.6}})
    np.testing.assert_allclose(config.feedback_omega, 2 * math.pi * 0.6)
    assert type(config.make_pseudo_input()).__name__ == "ModelFollowingPseudoInput"


def _second_order_step(omega, t):
    """Step response of omega^2 / (s^2 + 2 zeta omega s + omega^2) (4.3-7), zeta = ZETA."""
    wd = omega * math.sqrt(1 - ZETA ** 2)
    return 1 - math.exp(-ZETA * omega * t) * (math.cos(wd * t) + ZETA * omega / wd * math.sin(wd * t))


def test_frequency_limit_runs_the_laws_at_the_lower_frequency():
    """omega_max (the control-power-aware bandwidth) at or above omega changes no bit; below it,
    the PD law is the law of omega_max, and model following's loop on y'' = v follows the
    reference model's step response at omega_max (within omega dt, as above)."""
    from wires_control.pseudo_inputs import ModelFollowingPseudoInput
    y, y_dot, command = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.1, -0.4]), np.zeros(3)
    law = PDPseudoInput(OMEGAS, ZETA)
    assert np.array_equal(law.compute(y, y_dot, command, omega_max=OMEGAS * 1.5),
                          law.compute(y, y_dot, command))
    slow = 0.3 * OMEGAS
    assert np.allclose(law.compute(y, y_dot, command, omega_max=slow),
                       PDPseudoInput(slow, ZETA).compute(y, y_dot, command), rtol=1e-14)
    omega, dt = 2 * math.pi, 1e-3
    free, limited = (ModelFollowingPseudoInput(omega, ZETA, 0.5 * omega, ZETA) for _ in range(2))
    states = {"free": (0.0, 0.0), "limited": (0.0, 0.0)}
    for k in range(3000):
        for name, law, limit in (("free", free, None), ("limited", limited, 0.25 * omega)):
            y, y_dot = states[name]
            v = law.compute(y, y_dot, 1.0, omega_max=limit)
            law.advance(dt, 1.0)
            states[name] = (y + y_dot * dt + 0.5 * v * dt * dt, y_dot + v * dt)
        t = (k + 1) * dt
        assert abs(states["limited"][0] - _second_order_step(0.25 * omega, t)) < omega * dt
        assert abs(states["free"][0] - _second_order_step(omega, t)) < omega * dt
    unlimited = ModelFollowingPseudoInput(omega, ZETA, 0.5 * omega, ZETA)
    above = ModelFollowingPseudoInput(omega, ZETA, 0.5 * omega, ZETA)
    for _ in range(50):
        assert unlimited.compute(0.2, 0.1, 1.0) == above.compute(0.2, 0.1, 1.0, omega_max=4 * omega)
        unlimited.advance(dt, 1.0)
        above.advance(dt, 1.0)


@pytest.mark.parametrize("kp, kd", [(39.48, 8.886), (1.0, 3.0), (4.0, 4.0), (0.01, 0.1414)])
def test_slowed_reference_transition_is_the_matrix_exponential(kp, kd):
    """The closed form a slowed reference axis uses = scipy's expm (under, over, critically
    damped) to 1e-15."""
    from wires_control.pseudo_inputs import _reference_transition
    from wires_control.servo import exact_discretization
    phi, gamma = _reference_transition(kp, kd, 0.01)
    phi_ref, gamma_ref = exact_discretization(np.array([[0.0, 1.0], [-kp, -kd]]),
                                              np.array([0.0, kp]), 0.01)
    assert np.allclose(phi, phi_ref, rtol=0, atol=1e-15)
    assert np.allclose(gamma, gamma_ref, rtol=0, atol=1e-15)
