"""Chapter-4 single-input hierarchical dynamic inversion on the longitudinal model.

    delta_e,com = (v - L_f^2 h) / (L_g L_f h),   h = alpha                  (4.2-22)

with L_f h = f12 = alpha_dot (4.2-14; (4.2-12) prints L_g1 h1 for L_f1 h1, REFERENCE B.1), L_f^2 h = sum_i (d f12/d x_i) f1i (4.2-20) and
L_g L_f h = (d f12/dQ) g13 = g13 (4.2-16); the gradient of f12 is the model's
`alpha_dot_gradient` (row 2 of its Jacobian (4.3-25)). The command is clipped to
+-command_limit (thesis 5.4: 20 deg).
"""
import math

DEG = math.pi / 180.0
SINGULAR_GAIN = 1e-9      # |L_g L_f h| below this [1/s^2 per rad] is treated as a singular inversion


class LongitudinalHDI:
    """The law (4.2-22) for a LongitudinalModel and a pseudo-input (PD or PID, one axis)."""

    def __init__(self, model, pseudo_input, command_limit_rad=20.0 * DEG, anti_windup=True):
        """anti_windup: feed the pseudo-input the v that the limited command achieves (PID)."""
        if not command_limit_rad > 0.0:
            raise ValueError(f"command_limit_rad must be > 0, got {command_limit_rad}")
        self.model = model
        self.pseudo_input = pseudo_input
        self.command_limit = float(command_limit_rad)
        self.anti_windup = bool(anti_windup)

    def lie_derivatives(self, x):
        """(L_f h, L_f^2 h, L_g L_f h) at x1 = [Vc, alpha, Q, Theta] (4.2-14, 4.2-20, 4.2-16)."""
        return self._lie(x, *self.model.drift_and_gain(x))

    def command(self, x, alpha_com, integral=None):
        """(delta_e_com limited, v, v achieved by the limited command) without changing any state."""
        return self.evaluate(x, alpha_com, integral)[:3]

    def evaluate(self, x, alpha_com, integral=None):
        """command's result plus the model's f1(x) and g13(x) (for a caller integrating the loop)."""
        drift, gain = self.model.drift_and_gain(x)
        lf_h, lf2_h, lg_lf_h = self._lie(x, drift, gain)
        v = float(self._pseudo(x[1], lf_h, alpha_com, integral))
        unlimited = self._invert(v, lf2_h, lg_lf_h)
        limited = min(max(unlimited, -self.command_limit), self.command_limit)
        return limited, v, lf2_h + lg_lf_h * limited, drift, gain

    def _lie(self, x, drift, gain):
        grad_f12 = self.model.alpha_dot_gradient(x)
        return float(drift[1]), float(grad_f12 @ drift), float(grad_f12[2] * gain)

    def step(self, dt, x, alpha_com):
        """Discrete loop: the limited command at x; advances the pseudo-input's state over dt."""
        delta_e_com, v, v_achieved = self.command(x, alpha_com)
        if hasattr(self.pseudo_input, "advance"):
            self.pseudo_input.advance(dt, x[1], alpha_com, v, v_achieved if self.anti_windup else None)
        return delta_e_com

    def _pseudo(self, alpha, alpha_dot, alpha_com, integral):
        if integral is None:
            return self.pseudo_input.compute(alpha, alpha_dot, alpha_com)
        return self.pseudo_input.compute(alpha, alpha_dot, alpha_com, integral)

    @staticmethod
    def _invert(v, lf2_h, lg_lf_h):
        if not (math.isfinite(lg_lf_h) and abs(lg_lf_h) > SINGULAR_GAIN):
            raise ValueError(f"L_g L_f h = {lg_lf_h} is singular (|.| <= {SINGULAR_GAIN}); "
                             "airspeed or Cm_de too small for the inversion")
        return (v - lf2_h) / lg_lf_h                                             # (4.2-22)
