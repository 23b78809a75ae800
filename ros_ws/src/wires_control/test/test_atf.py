"""ATF (3.2-22, 4.3-6, D-50): REFERENCE.md B.2 numbers, stability boundary, python-control cross-check."""
import io
import json
import math
from contextlib import redirect_stdout

import control
import numpy as np
import pytest
from scipy import optimize

from wires_control.analysis import cli
from wires_control.analysis.atf import (axis_atfs, chapter4_atf, ideal_pid_step_response, layered_transfer,
                                        marginal_ratio, pole_summary, spectral_abscissa, step_overshoot)
from wires_control.pseudo_inputs import PDPseudoInput, PIDPseudoInput

W = 2 * math.pi          # alpha 1 Hz (Hz = cycles/s, REFERENCE B.1)
ZETA = 1 / math.sqrt(2)


def poles(ratio, pid=False):
    return np.roots(chapter4_atf(W, ratio * W, pid=pid)[1])


def test_ratio_1_unstable_pair():
    p = poles(1.0)
    assert np.max(p.real) == pytest.approx(1.626, abs=1e-3)
    assert not pole_summary(chapter4_atf(W, W)[1])["stable"]


def test_ratio_2_marginal_pair_and_real_double_pole():
    p = poles(2.0)
    imaginary = p[np.abs(p.imag) > 1.0]
    np.testing.assert_allclose(imaginary.real, 0.0, atol=1e-3)
    np.testing.assert_allclose(np.abs(imaginary.imag), 8.886, atol=1e-3)
    np.testing.assert_allclose(p[np.abs(p.imag) < 1.0].real, [-8.886, -8.886], atol=1e-3)
    assert not pole_summary(chapter4_atf(W, 2 * W)[1])["stable"]       # marginal is not stable


def test_ratio_4_double_pair_at_2hz():
    summary = pole_summary(chapter4_atf(W, 4 * W)[1])
    np.testing.assert_allclose(summary["natural_frequency_hz"], 2.0, atol=1e-4)
    np.testing.assert_allclose(summary["damping"], 0.7071, atol=1e-4)
    assert summary["stable"]


def test_ratio_10_two_pairs():
    summary = pole_summary(chapter4_atf(W, 10 * W)[1])
    np.testing.assert_allclose(summary["natural_frequency_hz"], [1.127, 1.127, 8.873, 8.873], atol=1e-3)
    np.testing.assert_allclose(summary["damping"], 0.7071, atol=1e-3)


@pytest.mark.parametrize("zeta_att, zeta_act", [(ZETA, ZETA), (0.5, 0.8), (0.9, 0.4)])
def test_stable_iff_ratio_exceeds_routh_hurwitz_bound(zeta_att, zeta_act):
    bound = zeta_att / zeta_act + zeta_act / zeta_att
    assert marginal_ratio(zeta_att, zeta_act) == pytest.approx(bound, rel=1e-9)
    for ratio, stable in ((bound * 0.99, False), (bound * 1.01, True)):
        den = chapter4_atf(W, ratio * W, zeta_att, zeta_act)[1]
        assert pole_summary(den)["stable"] is stable


def _pid_hurwitz_delta4(ratio, pole_ratio=0.161):
    """Hurwitz minor Delta_4 of the D-50 quintic, coefficients written out from (D-49), omega_att = 1."""
    t = pole_ratio
    kp, ki, kd = 1 + 2 * ZETA * t, t, 2 * ZETA + t
    a0, a1, a2, a3, a4, a5 = 1, 2 * ZETA * ratio, ratio ** 2, ratio ** 2 * kd, ratio ** 2 * kp, ratio ** 2 * ki
    return np.linalg.det([[a1, a3, a5, 0], [a0, a2, a4, 0], [0, a1, a3, a5], [0, a0, a2, a4]])


def test_pid_marginal_ratio():
    ratio = marginal_ratio(pid=True)
    # Independent: Delta_4 = 0 (imaginary-axis pair) of the hand-written (D-49/D-50) quintic: 2.21770.
    assert ratio == pytest.approx(optimize.brentq(_pid_hurwitz_delta4, 1.5, 5.0, xtol=1e-14), rel=1e-9)
    # REFERENCE B.2 "~2.2 (0.01)" is a rounding: with the 20 % +-0.1 % overshoot row (T/omega in
    # 0.1593..0.1626) the D-50 margin is 2.2156..2.2197; 2.2 +-0.01 would need <= 19.63 % overshoot.
    assert ratio == pytest.approx(2.2, abs=0.02)
    grid = np.arange(1.0, 5.01, 0.25)
    first_stable = grid[[spectral_abscissa(chapter4_atf(W, r * W, pid=True)[1]) < 0 for r in grid]][0]
    assert first_stable == 2.25


def test_recursion_matches_python_control_pid_loop():
    """D-50 by the recursion equals the loop y = P_servo/s^2 v, v = PID(alpha_com - alpha) - K_D s alpha."""
    pid = PIDPseudoInput(W, ZETA)
    kp, ki, kd = float(pid.kp), float(pid.ki), float(pid.kd)
    s = control.tf("s")
    servo = (3 * W) ** 2 / (s ** 2 + 2 * ZETA * 3 * W * s + (3 * W) ** 2)
    plant = servo / s ** 2
    loop = control.feedback(plant, kp + ki / s + kd * s) * (kp + ki / s)
    expected = np.sort_complex(control.poles(control.minreal(loop, verbose=False)))
    num, den = chapter4_atf(W, 3 * W, pid=True)
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), expected, atol=1e-7)
    np.testing.assert_allclose(num / den[0], [(3 * W) ** 2 * kp, (3 * W) ** 2 * ki], rtol=1e-12)  # (D-50)


def test_three_layer_recursion_matches_nested_feedback():
    """p = 3: alpha PD (r 2) over a first-order layer (r 1, v = a0 (y_com - y)) over the servo."""
    s = control.tf("s")
    a0, omega_servo = 25.0, 40.0
    outer = PDPseudoInput(W, ZETA)
    middle = (np.array([a0]), np.array([a0]), np.array([1.0]))
    servo_law = PDPseudoInput(omega_servo, 0.6)
    num, den = layered_transfer([(outer.polynomials(), 2), (middle, 1), (servo_law.polynomials(), 2)])
    servo = omega_servo ** 2 / (s ** 2 + 1.2 * omega_servo * s + omega_servo ** 2)
    p2 = control.feedback(a0 * servo / s, 1)
    p1 = control.feedback(p2 / s ** 2, float(outer.kp) + float(outer.kd) * s) * float(outer.kp)
    expected = np.sort_complex(control.poles(control.minreal(p1, verbose=False)))
    np.testing.assert_allclose(np.sort_complex(np.roots(den)), expected, rtol=1e-8)
    with pytest.raises(ValueError, match="relative_degree"):
        layered_transfer([(middle, 0)])


def test_pid_ideal_step_overshoot_20_percent_and_closed_form():
    for omega in (0.4 * W, W):
        num, den = PIDPseudoInput(omega, ZETA).ideal_transfer()           # (D-48), T = 0.161 omega
        assert step_overshoot(num, den) == pytest.approx(20.0, abs=0.1)   # measured 20.003 %
        t = np.linspace(0.0, 30.0 / omega, 400)
        _, numeric = control.step_response(control.tf(num, den), T=t)
        np.testing.assert_allclose(ideal_pid_step_response(t, omega), numeric, atol=1e-9)   # (D-36)
    num, den = PDPseudoInput(W, ZETA).ideal_transfer()
    assert step_overshoot(num, den) == pytest.approx(100 * math.exp(-math.pi), rel=1e-9)   # 4.32 %


def test_cli_json():
    out = io.StringIO()
    with redirect_stdout(out):
        cli.main(["atf", "--omega-att-hz", "1", "--omega-act-hz", "10", "--json"])
    result = json.loads(out.getvalue())
    assert set(result) == {"poles", "natural_frequency_hz", "damping", "stable"}
    assert result["stable"] is True and len(result["poles"]) == 4
    np.testing.assert_allclose(sorted(result["natural_frequency_hz"]), [1.127, 1.127, 8.873, 8.873], atol=1e-3)
    with redirect_stdout(io.StringIO()):
        pid = cli.main(["atf", "--omega-att-hz", "1", "--omega-act-hz", "2", "--pid", "--json"])
    assert pid == 0
    with pytest.raises(ValueError, match="omega"):
        cli.main(["atf", "--omega-att-hz", "0", "--omega-act-hz", "2"])


def test_axis_atfs_equal_the_single_axis_atf_per_axis():
    omegas = 2 * math.pi * np.array([1.0, 0.8, 0.4])              # alpha, beta, bank (chapter 5)
    servo = 2 * math.pi * np.array([4.0, 4.0, 4.0])
    atfs = axis_atfs(PDPseudoInput(omegas, ZETA), PDPseudoInput(servo, ZETA))
    for (num, den), omega, omega_servo in zip(atfs, omegas, servo):
        expected_num, expected_den = chapter4_atf(omega, omega_servo)
        np.testing.assert_allclose(den, expected_den, rtol=1e-14)
        np.testing.assert_allclose(num, expected_num, rtol=1e-14)
    with pytest.raises(ValueError, match="axes"):
        axis_atfs(PDPseudoInput(omegas, ZETA), PDPseudoInput(4.0, ZETA))
