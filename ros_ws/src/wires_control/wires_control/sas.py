"""TM-600 pitch SAS: rate plus pitch-acceleration feedback, TM-600 (4.1), (4.2).

    u = K_q q + K_qdot q_dot = K_q (q + T_q q_dot),   T_q = K_qdot / K_q
u is the servo (elevator) command, positive trailing-edge down; with M'_de < 0 a positive K_q
damps the short period. With the airframe Delta q = N_de^q de the loop is
L(s) = -K_q (1 + T_q s) N_de^q / [Delta (1 + T_a s)], closed loop 1 + L = 0 (TM-600 (3.12), (4.3)).
"""
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PitchSAS:
    gain_q: float             # K_q [rad of elevator per rad/s of pitch rate]
    lead_time_s: float = 0.0  # T_q [s], zero -1/T_q of the loop; 0 = rate feedback only

    def __post_init__(self):
        if not math.isfinite(self.gain_q):
            raise ValueError("PitchSAS.gain_q must be finite")
        if not (math.isfinite(self.lead_time_s) and self.lead_time_s >= 0.0):
            raise ValueError("PitchSAS.lead_time_s must be finite and >= 0 s")

    def command(self, q, q_dot):
        """u = K_q (q + T_q q_dot) [rad] from pitch rate [rad/s] and pitch acceleration [rad/s^2]."""
        if not (math.isfinite(q) and math.isfinite(q_dot)):
            raise ValueError("q and q_dot must be finite")
        return self.gain_q * (q + self.lead_time_s * q_dot)

    def feedback_polynomial(self):
        """u(s)/q(s) = K_q (T_q s + 1), descending powers (TM-600 4.2)."""
        return self.gain_q * np.array([self.lead_time_s, 1.0])
