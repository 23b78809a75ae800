"""Pseudo-inputs v of the dynamic inversion: PD (4.2-23/24, 5.2-19) and PID (appendix D).

Every law is vectorised over its axes: the parameters are scalars (one axis, chapter 4) or arrays
(alpha, beta, bank; chapter 5) and the inputs broadcast against them. Angles in rad, omega in
rad/s (omega = 2 pi f). The derivative acts on the measurement, not on the error (D-47).

    PD:   v = -K_P (y - y_com) - K_D y_dot                      (4.2-23), (5.2-19)
          K_P = omega^2, K_D = 2 zeta omega                      (4.2-24)
    PID:  v = -K_P (y - y_com) - K_D y_dot - K_I z,  z_dot = y - y_com       (D-47, D-51-f)
          K_P = omega^2 + 2 zeta omega T, K_I = omega^2 T, K_D = 2 zeta omega + T,
          T = 0.161 omega (20 % overshoot, table D-3)                         (D-49)

    Model following (two degrees of freedom; command-model dynamic inversion, Enns, Bugajski,
    Hendrick and Stein 1994, "Dynamic inversion: an evolving methodology for flight control
    design"): the PD law's ideal closed loop (4.3-7) as a reference model r, its acceleration fed
    forward, and a PD law of its own frequency on the model error:
          r_ddot = K_P (y_com - r) - K_D r_dot,   v = r_ddot + K_Pe (r - y) + K_De (r_dot - y_dot)
    With perfect actuators y follows (4.3-7) at omega; the servos enter only the error loop
    s^2 + P_servo (K_De s + K_Pe), so the feedback frequency can be set for the servos (rate
    limits, docs/DESIGN.md) while commands are still followed at omega.

    Frequency limit omega_max (optional, per axis): for one step the PD law runs at
    min(omega, omega_max), K_P -> s^2 K_P, K_D -> s K_D with s = min(1, omega_max / omega) (zeta
    kept); model following limits its reference model and its feedback the same way. The
    attitude controller's control-power-aware bandwidth sets it (wires_control.hdi).

The thesis's PID run diverged because the integrator wound up while the surfaces saturated
(end of appendix D); here the integrator is clamped to +-integrator_limit and, when the caller
reports the pseudo-input that the saturated surfaces actually realise, back-calculated towards
it: z_dot = (y - y_com) - (v_achieved - v) / (K_I T_t).
"""
import math

import numpy as np


PID_POLE_RATIO = 0.161  # T / omega for 20 % step overshoot with zeta = 1/sqrt(2) (appendix D)


def _positive(name, value):
    array = np.asarray(value, dtype=float)
    if array.ndim > 1 or not np.all(np.isfinite(array)) or not np.all(array > 0.0):
        raise ValueError(f"{name} must be finite and > 0 (scalar or 1-D), got {value!r}")
    return array


def frequency_scale(kp, omega_max):
    """s = min(1, omega_max / omega) per axis of a law with K_P = omega^2."""
    return np.minimum(1.0, np.asarray(omega_max, dtype=float) / np.sqrt(kp))


def pd_gains(omega, zeta):
    """(K_P, K_D) of (4.2-24)."""
    omega, zeta = _positive("omega", omega), _positive("zeta", zeta)
    return omega ** 2, 2.0 * zeta * omega


def pid_gains(omega, zeta, pole_ratio=PID_POLE_RATIO):
    """(K_P, K_I, K_D) of (D-49): denominator (s^2 + 2 zeta omega s + omega^2)(s + T), T = ratio omega."""
    omega, zeta = _positive("omega", omega), _positive("zeta", zeta)
    pole = _positive("pole_ratio", pole_ratio) * omega
    return omega ** 2 + 2.0 * zeta * omega * pole, omega ** 2 * pole, 2.0 * zeta * omega + pole


def ziegler_nichols_gains(omega):
    """(K_P, K_I, K_D) of table D-2 with K_C = omega^2, T_C = 2 pi / omega, T_I = 0.5 T_C,
    T_D = 0.125 T_C (REFERENCE B.1: the table prints T_I = 0.5 omega, T_D = 0.125 omega)."""
    omega = _positive("omega", omega)
    period = 2.0 * math.pi / omega
    kp = 0.6 * omega ** 2
    return kp, kp / (0.5 * period), kp * 0.125 * period


class PDPseudoInput:
    """v = -K_P (y - y_com) - K_D y_dot (4.2-23); stateless."""

    def __init__(self, omega, zeta):
        self.kp, self.kd = pd_gains(omega, zeta)

    def compute(self, y, y_dot, y_com, omega_max=None):
        """v of (4.2-23), at min(omega, omega_max) when omega_max is given."""
        if omega_max is None:
            return -self.kp * (np.asarray(y) - y_com) - self.kd * np.asarray(y_dot)
        s = frequency_scale(self.kp, omega_max)
        return -s * s * self.kp * (np.asarray(y) - y_com) - s * self.kd * np.asarray(y_dot)

    def step(self, dt, y, y_dot, y_com, v_achieved=None):
        """Discrete loop: same as compute (no state); dt and v_achieved accepted for symmetry."""
        return self.compute(y, y_dot, y_com)

    def reset(self):
        """No state."""

    def polynomials(self):
        """(n_com, n_fb, d) per axis, descending powers: v = (n_com y_com - n_fb y) / d."""
        return _per_axis([self.kp], [self.kd, self.kp], [1.0], self.kp)

    def ideal_transfer(self):
        """Closed loop with perfect actuators, y/y_com = K_P / (s^2 + K_D s + K_P) (4.3-5/7)."""
        return _ideal(self.polynomials(), 2)


class PIDPseudoInput:
    """PID pseudo-input (D-47/D-49) with a clamped, back-calculated integrator state z [rad s]."""

    def __init__(self, omega, zeta, pole_ratio=PID_POLE_RATIO, integrator_limit=math.inf,
                 tracking_time=None, gains=None):
        """gains = (K_P, K_I, K_D) overrides (D-49) (e.g. ziegler_nichols_gains); tracking_time
        T_t of the back-calculation defaults to sqrt(T_I T_D) = sqrt(K_D / K_I)."""
        if gains is None:
            gains = pid_gains(omega, zeta, pole_ratio)
        self.kp, self.ki, self.kd = (_positive(n, g) for n, g in zip(("K_P", "K_I", "K_D"), gains))
        self.integrator_limit = np.asarray(integrator_limit, dtype=float)
        if self.integrator_limit.ndim > 1 or not np.all(self.integrator_limit > 0.0):
            raise ValueError(f"integrator_limit must be > 0 [rad s] (inf allowed), got {integrator_limit!r}")
        self.tracking_time = (np.sqrt(self.kd / self.ki) if tracking_time is None
                              else _positive("tracking_time", tracking_time))
        shape = np.broadcast_shapes(self.kp.shape, self.integrator_limit.shape)
        self.integral = np.zeros(shape)

    def compute(self, y, y_dot, y_com, integral=None):
        """v at the current (or the given) integrator state (D-47)."""
        z = self.integral if integral is None else integral
        return -self.kp * (np.asarray(y) - y_com) - self.kd * np.asarray(y_dot) - self.ki * z

    def integral_derivative(self, y, y_com, integral, v=None, v_achieved=None):
        """Continuous form: z_dot with back-calculation and the clamp (no outward motion at the limit)."""
        rate = np.asarray(y, dtype=float) - y_com
        if v_achieved is not None:
            rate = rate - (np.asarray(v_achieved) - v) / (self.ki * self.tracking_time)
        at_upper = (integral >= self.integrator_limit) & (rate > 0.0)
        at_lower = (integral <= -self.integrator_limit) & (rate < 0.0)
        return np.where(at_upper | at_lower, 0.0, rate)

    def advance(self, dt, y, y_com, v=None, v_achieved=None):
        """Discrete loop: integrate z over dt (forward Euler) with back-calculation and clamp."""
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        rate = self.integral_derivative(y, y_com, self.integral, v, v_achieved)
        self.integral = np.clip(self.integral + dt * rate, -self.integrator_limit, self.integrator_limit)

    def step(self, dt, y, y_dot, y_com, v_achieved=None):
        """Discrete loop: v from the held state, then advance z. v_achieved is what the limited
        command realises for this v (None: no back-calculation); a controller that learns it only
        after the inversion calls compute(), inverts, then advance(dt, y, y_com, v, v_achieved)."""
        v = self.compute(y, y_dot, y_com)
        self.advance(dt, y, y_com, v, v_achieved)
        return v

    def reset(self, integral=0.0):
        self.integral = np.zeros_like(self.integral) + integral

    def polynomials(self):
        """(n_com, n_fb, d) per axis, descending powers: v = (n_com y_com - n_fb y) / d, d = s."""
        return _per_axis([self.kp, self.ki], [self.kd, self.kp, self.ki], [1.0, 0.0], self.kp)

    def ideal_transfer(self):
        """(K_P s + K_I) / (s^3 + K_D s^2 + K_P s + K_I) (D-48)."""
        return _ideal(self.polynomials(), 2)


class ModelFollowingPseudoInput:
    """Reference model (omega, zeta) fed forward plus the PD law (feedback_omega, feedback_zeta)
    on the model error; the reference starts at the measured output and rate."""

    def __init__(self, omega, zeta, feedback_omega, feedback_zeta):
        self.kp, self.kd = pd_gains(omega, zeta)
        self.feedback = PDPseudoInput(feedback_omega, feedback_zeta)
        if self.kp.shape != self.feedback.kp.shape:
            raise ValueError("omega and feedback_omega must have the same number of axes")
        self._discrete = {}
        self.reset()

    def reset(self):
        """Forget the reference model; it restarts at the next measured output."""
        self.reference = None               # (r, r_dot) per axis
        self._scale = None                  # s of the reference in the last compute (or None)
        self._rows = None                   # [r, r_dot] per axis (C order) of the reference
                                            # that advance made (the tuple in _rows_of)
        self._rows_of = None

    def compute(self, y, y_dot, y_com, omega_max=None):
        """v = r_ddot + K_Pe (r - y) + K_De (r_dot - y_dot) at the held reference state; with
        omega_max, the reference and the feedback at min(their omega, omega_max) (advance then
        moves the reference at that frequency)."""
        y, y_dot = np.asarray(y, dtype=float), np.asarray(y_dot, dtype=float)
        if self.reference is None:
            self.reference = (np.broadcast_to(y, self.kp.shape).copy(),
                              np.broadcast_to(y_dot, self.kp.shape).copy())
        r, r_dot = self.reference
        self._scale = None if omega_max is None else frequency_scale(self.kp, omega_max)
        if self._scale is None:
            r_ddot = self.kp * (np.asarray(y_com) - r) - self.kd * r_dot
        else:
            s = self._scale
            r_ddot = s * s * self.kp * (np.asarray(y_com) - r) - s * self.kd * r_dot
        return r_ddot + self.feedback.compute(y, y_dot - r_dot, r, omega_max)

    def advance(self, dt, y_com):
        """The reference model over dt under the held command (exact for a zero-order hold)."""
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0 s, got {dt}")
        if self.reference is None:
            raise ValueError("advance before compute: the reference model starts at a measurement")
        product, gammas = self.transition_products(dt)
        y_com = np.asarray(y_com, dtype=float)
        if y_com.shape != (product.shape[0],):
            y_com = np.broadcast_to(y_com, (product.shape[0],))
        self.set_reference_rows(product + gammas * y_com[:, None])

    def transition_products(self, dt):
        """(Phi @ [r, r_dot], Gamma) per axis [axes, 2] of the held reference over dt (at the
        last compute's frequency): advance's new rows are Phi @ [r, r_dot] + Gamma y_com. The
        stacked matmul makes numpy's matrix-vector product of each axis, the same BLAS call
        as phi @ (r, r_dot)."""
        phis, gammas = self._transition(dt)
        return np.matmul(phis, self.reference_rows()[:, :, None])[:, :, 0], gammas

    def set_reference_rows(self, rows):
        """Hold the reference [r, r_dot] per axis (an array [axes, 2], C order)."""
        self.reference = (rows[:, 0].reshape(self.kp.shape), rows[:, 1].reshape(self.kp.shape))
        self._rows, self._rows_of = rows, self.reference

    def reference_rows(self):
        """The reference as [r, r_dot] per axis (an array of shape (axes, 2), C order)."""
        if self._rows_of is not self.reference:
            r, r_dot = (np.atleast_1d(np.asarray(a, dtype=float)) for a in self.reference)
            self._rows = np.ascontiguousarray(np.column_stack((r, r_dot)))
            self._rows_of = self.reference
        return self._rows

    def _transition(self, dt):
        """(Phi per axis [axes, 2, 2], Gamma per axis [axes, 2]) of [r, r_dot] over dt: cached
        per dt at the nominal frequency, computed afresh for an axis the last compute slowed
        down."""
        key = round(dt * 1e12)
        if key not in self._discrete:
            nominal = [_reference_transition(kp, kd, dt) for kp, kd in
                       zip(np.atleast_1d(self.kp), np.atleast_1d(self.kd))]
            self._discrete[key] = (nominal, *_stacked(nominal))
        nominal, phis, gammas = self._discrete[key]
        if self._scale is None:
            return phis, gammas
        return _stacked([axis if s == 1.0 else _reference_transition(s * s * kp, s * kd, dt)
                         for axis, s, kp, kd in zip(nominal, np.atleast_1d(self._scale),
                                                    np.atleast_1d(self.kp), np.atleast_1d(self.kd))])

    def polynomials(self):
        """(n_com, n_fb, d) per axis: n_com = K_P (s^2 + K_De s + K_Pe), n_fb = (K_De s + K_Pe) d,
        d = s^2 + K_D s + K_P (the reference model's denominator)."""
        feedback = self.feedback.polynomials()
        feedback = [feedback] if self.kp.ndim == 0 else feedback
        axes = []
        for kp, kd, (_, n_fb, _) in zip(np.atleast_1d(self.kp), np.atleast_1d(self.kd), feedback):
            d = np.array([1.0, kd, kp])
            axes.append((kp * np.polyadd([1.0, 0.0, 0.0], n_fb), np.polymul(n_fb, d), d))
        return axes[0] if self.kp.ndim == 0 else axes

    def ideal_transfer(self):
        """y/y_com with perfect actuators: the reference model K_P / (s^2 + K_D s + K_P) (4.3-7)
        (times the error loop's polynomial over itself)."""
        return _ideal(self.polynomials(), 2)


def _stacked(transitions):
    """(Phi [axes, 2, 2], Gamma [axes, 2]) of a list of per-axis (Phi, Gamma)."""
    return (np.array([phi for phi, _ in transitions]),
            np.array([gamma for _, gamma in transitions]))


def _reference_transition(kp, kd, dt):
    """(Phi, Gamma) of r_ddot = K_P (y_com - r) - K_D r_dot over dt, zero-order-held y_com: the
    closed form of the 2x2 matrix exponential, exp(A t) = e^(mu t) [c I + s (A - mu I)] with
    mu = -K_D / 2, d^2 = mu^2 - K_P, c = cos(d t) or cosh(d t), s = sin(d t) / d or sinh(d t) / d
    (a per-step slowed axis: scipy's expm costs ~1000x more), Gamma = A^-1 (Phi - I) B."""
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    mu, square = -0.5 * kd, 0.25 * kd * kd - kp
    if square < 0.0:
        d = math.sqrt(-square)
        c, s = math.cos(d * dt), math.sin(d * dt) / d
    elif square > 0.0:
        d = math.sqrt(square)
        c, s = math.cosh(d * dt), math.sinh(d * dt) / d
    else:
        c, s = 1.0, dt
    phi = math.exp(mu * dt) * (c * np.eye(2) + s * (a - mu * np.eye(2)))
    inverse = np.array([[-kd, -1.0], [kp, 0.0]]) / kp
    return phi, inverse @ ((phi - np.eye(2)) @ np.array([0.0, kp]))


def _per_axis(n_com, n_fb, den, reference):
    """Polynomials of one axis, or a list of them for a vectorised law."""
    if np.ndim(reference) == 0:
        return (np.array(n_com, dtype=float), np.array(n_fb, dtype=float), np.array(den, dtype=float))
    return [(np.array([c[i] for c in n_com], dtype=float), np.array([c[i] for c in n_fb], dtype=float),
             np.array(den, dtype=float)) for i in range(len(reference))]


def _ideal(polys, relative_degree):
    """y/y_com = n_com / (s^r d + n_fb) of a law on a pure r-fold integrator."""
    def one(n_com, n_fb, den):
        return n_com, np.polyadd(np.polymul(den, [1.0] + [0.0] * relative_degree), n_fb)
    return one(*polys) if isinstance(polys, tuple) else [one(*p) for p in polys]
