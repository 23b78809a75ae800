"""The conditions of the chapter-4 experiment (table 4.4-1) and the law and elevator servo they
define: the flight software's longitudinal law (wires_control.configure) and the chapter-4
analysis (wires_control.analysis.hdi_longitudinal) are built from the same fields."""
from dataclasses import dataclass
import math

from wires_control.hdi_longitudinal import LongitudinalHDI
from wires_control.pseudo_inputs import PDPseudoInput, PIDPseudoInput
from wires_control.servo import SurfaceConfig

DEG = math.pi / 180.0
ZETA_DEFAULT = 1.0 / math.sqrt(2.0)     # the thesis's damping ratio of every layer (table 4.4-1)


@dataclass(frozen=True)
class Experiment:
    """Conditions of table 4.4-1 (frequencies in Hz = cycles/s; the section 4.4 text swaps
    omega_alpha and omega_de, REFERENCE B.1)."""
    omega_act_hz: float = 4.0
    omega_att_hz: float = 1.0
    zeta_att: float = ZETA_DEFAULT
    zeta_act: float = ZETA_DEFAULT
    pid: bool = False
    alpha_start_deg: float = 5.0
    alpha_end_deg: float = 12.0
    duration_s: float = 10.0
    command_limit_deg: float = math.inf   # table 4.4-1 has none; chapter 5 uses 20 deg
    integrator_limit_rad_s: float = math.inf
    anti_windup: bool = True              # PID back-calculation from the limited command
    output_interval_s: float = 0.001      # response samples (metrics)
    sample_interval_s: float = 0.05       # instants of the eigenvalue analysis

    def __post_init__(self):
        for name in ("omega_act_hz", "omega_att_hz", "zeta_att", "zeta_act", "duration_s",
                     "command_limit_deg", "integrator_limit_rad_s", "output_interval_s",
                     "sample_interval_s"):
            value = getattr(self, name)
            if not value > 0.0:
                raise ValueError(f"{name} must be > 0, got {value}")

    def servo_config(self):
        """The elevator servo (A-83-a); travel and rate limits wide open (the thesis has none)."""
        return SurfaceConfig(name="elevator", order=2, frequency_hz=self.omega_act_hz,
                             damping=self.zeta_act, command_limit_rad=math.pi / 2,
                             travel_limit_rad=math.pi / 2, rate_limit_rps=1e6)

    def law(self, model):
        omega = 2.0 * math.pi * self.omega_att_hz
        pseudo = (PIDPseudoInput(omega, self.zeta_att, integrator_limit=self.integrator_limit_rad_s)
                  if self.pid else PDPseudoInput(omega, self.zeta_att))
        return LongitudinalHDI(model, pseudo, self.command_limit_deg * DEG, self.anti_windup)
