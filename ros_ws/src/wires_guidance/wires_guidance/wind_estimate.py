"""The wind the guidance flies through, estimated from odometry and air data (issue 15 item 3).

Measured wind = ground velocity - air-relative velocity, both NED:
  W = R(q) v_body - R(q) v_air(V, alpha, beta),  v_air = V (cos a cos b, sin b, sin a cos b)
(odometry: attitude q, body ground velocity; air data: airspeed, alpha, beta of (A-9, A-10)), as an
INS and an air-data system give it on a real vehicle, at the loop rate. The difference from the
guidance's modelled profile W_m(h) is low-pass filtered into the bias b (first order, time
constant tau, exact for a difference held over each sample interval: command_filter), and the
prediction flies W_m(h) + b (point_mass.PointMassModel.with_wind_bias).
"""
import math

import numpy as np

from wires_guidance.command_filter import CommandFilter
from wires_plant.frames import quat_to_dcm_rows, velocity_from_air_angles


def measured_wind_ned(quaternion_wxyz, velocity_body, airspeed_mps, alpha_rad, beta_rad):
    """Wind NED [m/s] = ground velocity - air-relative velocity (the module docstring); plain
    floats (the guidance takes one per loop step)."""
    u, v, w = velocity_from_air_angles(airspeed_mps, alpha_rad, beta_rad)
    du, dv, dw = (float(velocity_body[0]) - u, float(velocity_body[1]) - v,
                  float(velocity_body[2]) - w)
    return np.array([r0 * du + r1 * dv + r2 * dw for r0, r1, r2 in quat_to_dcm_rows(quaternion_wxyz)])


class WindEstimator:
    """Filtered difference between the measured wind and the modelled profile.

    profile_wind_ned: callable altitude [m] -> modelled wind NED (3,) [m/s] (the prediction's
    table: point_mass.PointMassModel.steady_wind_ned). The bias starts at the first difference.
    """

    def __init__(self, profile_wind_ned, time_constant_s=5.0):
        tau = float(time_constant_s)
        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(f"time_constant_s must be finite and > 0, got {time_constant_s}")
        self.profile_wind_ned = profile_wind_ned
        self.filter = CommandFilter(tau)
        self.time_s = None
        self.wind_ned = None               # latest measured wind

    @property
    def bias_ned(self) -> np.ndarray:
        """Filtered (measured - modelled) wind NED [m/s]; zeros before the first sample."""
        return np.zeros(3) if self.filter.state is None else self.filter.state.copy()

    def update(self, time_s, quaternion_wxyz, velocity_body, airspeed_mps, alpha_rad, beta_rad,
               altitude_m) -> np.ndarray:
        """Take one odometry + air-data sample (same stamp); returns the bias. A sample not after
        the previous one, or a non-finite one, is rejected (ValueError) and the bias kept."""
        t = float(time_s)
        if not math.isfinite(t) or (self.time_s is not None and t <= self.time_s):
            raise ValueError(f"wind sample time {time_s} s must be finite and after {self.time_s} s")
        wind = measured_wind_ned(quaternion_wxyz, velocity_body, airspeed_mps, alpha_rad, beta_rad)
        difference = wind - np.asarray(self.profile_wind_ned(altitude_m), dtype=float)
        if not np.isfinite(difference).all():
            raise ValueError("wind sample is not finite")
        if self.filter.state is None:
            self.filter.reset(difference)
        else:
            self.filter.update(difference, t - self.time_s)
        self.time_s, self.wind_ned = t, wind
        return self.bias_ned
