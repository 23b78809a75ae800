"""Approximate transfer function (ATF) of hierarchical dynamic inversion, thesis section 3.2.

Layer i (relative degree r_i) inverts its dynamics onto the layer below, whose closed loop is
P_{i+1}(s) = N/D; with the pseudo-input v = (n_com y_com - n_fb y)/d of its law,

    P_i = P_{i+1} n_com / (s^r d + P_{i+1} n_fb) = N n_com / (s^r D d + N n_fb)   (3.2-22, 3.2-51)

(for a PD law d = 1 and n_fb = a_{r-1} s^{r-1} + ... + a_0, exactly (3.2-22)). The lowest layer
sees P_{p+1} = 1. The second-order servo (A-83) is a PD layer of relative degree 2, so the
chapter-4 ATF (4.3-6) is [alpha law, servo] and the PID one (D-50) is [PID alpha law, servo]; the
first-order servo (TM-600 2.4) is a P layer of relative degree 1 (servo_layer).
Polynomials are coefficient arrays in descending powers of s.
"""
import math

import numpy as np

from wires_control.chapter4_experiment import ZETA_DEFAULT
from wires_control.pseudo_inputs import PDPseudoInput, PIDPseudoInput, PID_POLE_RATIO


def layered_transfer(layers):
    """(num, den) of y_1/y_1,com for layers [(law_polynomials, relative_degree), ...] from the top
    (layer 1) down to layer p; law_polynomials = (n_com, n_fb, d) of one axis."""
    if not layers:
        raise ValueError("layers must hold at least one (law_polynomials, relative_degree)")
    num, den = np.array([1.0]), np.array([1.0])
    for (n_com, n_fb, d), degree in reversed(layers):
        if int(degree) != degree or degree < 1:
            raise ValueError(f"relative_degree must be an integer >= 1, got {degree}")
        s_r = np.r_[1.0, np.zeros(int(degree))]
        num, den = (np.polymul(num, n_com),
                    np.polyadd(np.polymul(np.polymul(s_r, den), d), np.polymul(num, n_fb)))
    return np.trim_zeros(num, "f"), np.trim_zeros(den, "f")


def servo_layer(servo):
    """The ATF layer (law_polynomials, relative_degree) of a servo (wires_control.servo.
    SurfaceConfig): second order (A-83-a) delta_ddot = omega^2 (u - delta) - 2 zeta omega
    delta_dot, a PD layer of degree 2; first order (TM-600 2.4) delta_dot = (u - delta) / T_a, a P
    layer of degree 1."""
    if servo.order == 2:
        return PDPseudoInput(servo.omega, servo.damping).polynomials(), 2
    gain = np.array([1.0 / servo.time_constant_s])
    return (gain, gain, np.array([1.0])), 1


def axis_atfs(attitude_law, servo_laws):
    """Per-axis ATFs (3.2-51) of a vectorised attitude law (relative degree 2, e.g. alpha, beta,
    bank of 5.2-19) over per-axis second-order servos (servo_laws: a vectorised PD law)."""
    attitude, servo = attitude_law.polynomials(), servo_laws.polynomials()
    if not (isinstance(attitude, list) and isinstance(servo, list) and len(attitude) == len(servo)):
        raise ValueError("attitude_law and servo_laws must be vectorised over the same number of axes")
    return [layered_transfer([(a, 2), (b, 2)]) for a, b in zip(attitude, servo)]


def chapter4_atf(omega_att, omega_act, zeta_att=ZETA_DEFAULT, zeta_act=ZETA_DEFAULT, pid=False,
                 pole_ratio=PID_POLE_RATIO):
    """alpha/alpha_com of (4.3-6) (PD) or (D-50) (PID); omegas in rad/s."""
    law = (PIDPseudoInput(omega_att, zeta_att, pole_ratio) if pid
           else PDPseudoInput(omega_att, zeta_att))
    servo = PDPseudoInput(omega_act, zeta_act)          # (A-83-a) as a relative-degree-2 layer
    return layered_transfer([(law.polynomials(), 2), (servo.polynomials(), 2)])


def pole_summary(den, tolerance=1e-9):
    """Poles (sorted by frequency), natural frequencies [Hz], damping ratios and stability
    (every real part below -tolerance * largest |pole|, so marginal poles count as unstable)."""
    poles = np.roots(den)
    poles = poles[np.lexsort((poles.imag, np.abs(poles)))]
    magnitude = np.abs(poles)
    damping = -poles.real / np.where(magnitude > 0.0, magnitude, 1.0)      # 0 for a pole at the origin
    return {
        "poles": [[float(p.real), float(p.imag)] for p in poles],
        "natural_frequency_hz": [float(w / (2.0 * math.pi)) for w in magnitude],
        "damping": [float(z) for z in damping],
        "stable": bool(np.all(poles.real < -tolerance * np.max(magnitude))),
    }


def spectral_abscissa(den):
    """Largest real part of the poles."""
    return float(np.max(np.roots(den).real))


def marginal_ratio(zeta_att=ZETA_DEFAULT, zeta_act=ZETA_DEFAULT, pid=False, omega_att=2.0 * math.pi,
                   bracket=(1.05, 20.0)):
    """Actuator/attitude frequency ratio at which the ATF is marginally stable (PD: the
    Routh-Hurwitz value zeta_att/zeta_act + zeta_act/zeta_att)."""
    def abscissa(ratio):
        return spectral_abscissa(chapter4_atf(omega_att, ratio * omega_att, zeta_att, zeta_act, pid)[1])
    from scipy import optimize   # on use: the preflight of every flight needs none of it
    return float(optimize.brentq(abscissa, *bracket, xtol=1e-12))


def step_overshoot(num, den, horizon_s=None):
    """Peak overshoot of the unit-step response above its final value, in percent."""
    from scipy import linalg, optimize, signal   # on use: the preflight needs none of these
    a, b, c, d = signal.tf2ss(num, den)
    final = float(np.polyval(num, 0.0) / np.polyval(den, 0.0))
    slowest = np.min(np.abs(np.roots(den)))
    horizon = 20.0 / slowest if horizon_s is None else horizon_s
    size = a.shape[0]
    augmented = np.zeros((size + 1, size + 1))           # step response x(t) = [I 0] exp(M t) [0; 1]
    augmented[:size, :size], augmented[:size, size] = a, b[:, 0]

    def response(t):
        state = linalg.expm(augmented * t)[:size, size]
        return float(c[0] @ state + d[0, 0])

    grid = np.linspace(0.0, horizon, 2001)
    step = grid[1] - grid[0]
    values = signal.step((num, den), T=grid)[1]
    peak = int(np.argmax(values))
    refined = optimize.minimize_scalar(lambda t: -response(t), bounds=(max(grid[peak] - step, 0.0),
                                       grid[peak] + step), method="bounded", options={"xatol": 1e-12})
    return 100.0 * (-refined.fun - final) / final


def ideal_pid_step_response(t, omega, zeta=ZETA_DEFAULT, pole_ratio=PID_POLE_RATIO):
    """Closed-form step response (D-36) of (D-9) with T = pole_ratio omega (D-26 sign corrected)."""
    t = np.asarray(t, dtype=float)
    pole = pole_ratio * omega
    r = omega ** 2 - 2.0 * zeta * omega * pole + pole ** 2
    root = math.sqrt(1.0 - zeta ** 2)
    phase = math.atan2((omega ** 2 + pole ** 2) * root, (omega ** 2 - pole ** 2) * zeta)   # (D-29-b)
    amplitude = math.sqrt((omega ** 2 + pole ** 2) ** 2 - 4.0 * omega ** 2 * pole ** 2 * zeta ** 2)
    return (1.0 + 2.0 * zeta * omega * pole / r * np.exp(-pole * t)
            - amplitude / (r * root) * np.exp(-zeta * omega * t) * np.sin(root * omega * t + phase))
