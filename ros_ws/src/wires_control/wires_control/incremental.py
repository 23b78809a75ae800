"""Incremental nonlinear dynamic inversion (INDI): the attitude law's moment model replaced by the
measured angular acceleration at the surfaces' present deflection.

Sieberling, Chu and Mulder (2010), "Robust flight control using incremental nonlinear dynamic
inversion and angular acceleration prediction", J. Guidance, Control, and Dynamics 33(6);
Smeur, Chu and de Croon (2016), "Adaptive incremental nonlinear dynamic inversion for attitude
control of micro air vehicles", J. Guidance, Control, and Dynamics 39(3).

In the inversion model the surfaces act through the body-rate equations only (their lift and
drag are neglected, 5.2-6): omega_dot = f_w(x) + G_w(x) delta, delta = [delta_a, delta_e,
delta_r]. The HDI law (5.2-16) asks for omega_dot_des = f_w + G_w delta_HDI. INDI reaches it
from the measured omega_dot at the present deflection delta_0:

    delta = delta_0 + G_w^-1 (omega_dot_des - omega_dot_measured)
          = delta_HDI + [delta_0 - G_w^-1 (omega_dot_measured - f_w)]

the HDI command corrected by the difference between the deflection that is there and the one the
moment model needs for the measured acceleration. With an exact model the bracket is zero (INDI
equals HDI, so the ATF is unchanged); otherwise it is the moment model's error (CG, pitching
moment, damping) in surface units, and an error in G_w only scales the increment, which the loop
removes over the next steps (for 0 < G_true / G_model < 2).

delta_0 is the surface state of the controller's servo model (the nominal servos of the
scenario's `actuators` section, rate and travel limits included, wires_control.configure.
servo_model), advanced under the commands the controller sent. It belongs to the same instant as
the measurement: the plant's angular acceleration at t_k is computed with the surfaces at t_k,
which the servos reached under the command of t_{k-1} (docs/DESIGN.md section 4). The measured
surface state is not used: in lockstep the state at t_k is published only in answer to the
command of t_k.
"""
import numpy as np

from wires_control.hdi import solve_guarded
from wires_plant.surfaces import unmix

RATE_ROWS = slice(3, 6)             # P, Q, R in x1 (wires_plant.airframe.AIRFRAME_STATES)


class IncrementalCorrection:
    """delta_0 - G_w^-1 (omega_dot_measured - f_w) with delta_0 from a servo model."""

    def __init__(self, servo_model, max_condition_number):
        self.servos = servo_model
        self.max_condition_number = float(max_condition_number)
        self.reset()

    def reset(self):
        """Servo model at rest at its initial deflection (as the actuators node starts)."""
        self.servos.reset()

    def deflection(self) -> np.ndarray:
        """delta_0 = [delta_a, delta_e, delta_r] of the servo model now [rad]."""
        return np.array(unmix(self.servos.state.position))

    def correction(self, terms, angular_accel) -> np.ndarray:
        """The bracket above [rad], from the inversion terms (their f(x) and G(x)) and the
        measured body angular acceleration [rad/s^2]."""
        accel = np.asarray(angular_accel, dtype=float)
        if accel.shape != (3,) or not np.isfinite(accel).all():
            raise ValueError(f"angular_accel must be 3 finite values [rad/s^2], got {angular_accel!r}")
        implied, _, _ = solve_guarded(terms.input_matrix[RATE_ROWS],
                                      accel - terms.state_rate[RATE_ROWS],
                                      self.max_condition_number)
        return self.deflection() - implied

    def advance(self, dt, surface_command):
        """The servo model over dt under the physical command [eL, eR, rudder] it was sent."""
        self.servos.step(dt, surface_command)
