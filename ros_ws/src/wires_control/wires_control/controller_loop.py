"""The controller's side of the lockstep loop (no ROS): odometry, air data, accel and attitude
command -> surface command.

    loop = ControllerLoop(scenario)
    loop.prepare(stamp_ns, odometry, air)        # optional: the state's part (hdi, indi)
    surfaces = loop.compute(stamp_ns, odometry, air, accel, command, command_stale)

`odometry` is a wires_msgs.contract.OdometryData, `air` the air-data values in contract order
(AIR_DATA_NAMES), `accel` an AccelData (read by laws `sas` and `indi`: `reads_accel`; None
otherwise will do), `command` the attitude command
(alpha, beta, bank) [rad] or None before any, `command_stale` whether it is older than
simulation.stale_after_s.

Law `hdi`: the three-axis HDI AttitudeController (wires_control.hdi) on the flight software's
model of the vehicle (wires_plant.configure.model_vehicle / model_aero_database); law `indi`
its incremental form (wires_control.incremental: the measured angular acceleration and the
nominal servo model, wires_control.configure.attitude_controller). Law `hdi_longitudinal`: the chapter-4 single-input law (4.2-22) on the alpha command
(wires_control.hdi_longitudinal), delta_e on both elevons. Law `sas`: the TM-600 pitch SAS
u = K_q (q + T_q q_dot) on the elevons (wires_control.sas). The longitudinal laws keep the rudder
and differential elevon at zero. With law `hdi` or `indi` the state's part (x1 of (5.2-1), the air point,
the inversion terms) depends on odometry and air data only: `prepare` computes it while the
attitude command is still on its way, and `compute` uses it when its stamp matches.

Command selection: the attitude command while it is fresh; before any arrives,
control.alpha_command_deg (wings level) when the scenario gives one (a step command for runs
without guidance); otherwise, and whenever the command is stale, the safe command: wings level
at control.safe_alpha_deg (counted in `safe_command_steps`).
"""
import math

import numpy as np

from wires_control.configure import THREE_AXIS_LAWS, attitude_controller, longitudinal_hdi
from wires_control.hdi import limit_surfaces
from wires_control.sas import PitchSAS
from wires_msgs.contract import SURFACE_NAMES
from wires_msgs.timebase import step_ns
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import G0
from wires_plant.frames import quat_to_euler
from wires_plant.surfaces import mix

ACCEL_LAWS = ("sas", "indi")              # control.law values that read the accel topic
# air-data value indices (contract AIR_DATA_NAMES)
AIRSPEED, ALPHA, BETA, MACH, _, DENSITY = range(6)


class ControllerLoop:
    """The control law of a scenario's `control` section and its step counters."""

    def __init__(self, scenario):
        c = scenario.control
        self.law = c.law
        self.dt = step_ns(scenario.simulation.loop_rate_hz) * 1e-9
        self.limit = math.radians(c.command_limit_deg)
        self.safe_command = np.array([math.radians(c.safe_alpha_deg), 0.0,
                                      math.radians(c.safe_bank_deg)])
        self.step_command = (None if c.alpha_command_deg is None else np.array(
            [math.radians(c.alpha_command_deg), 0.0, math.radians(c.safe_bank_deg)]))
        if self.law in THREE_AXIS_LAWS:
            self.controller = attitude_controller(scenario)
        elif self.law == "hdi_longitudinal":
            self.longitudinal = longitudinal_hdi(scenario)
            self._surfaces = np.zeros(len(SURFACE_NAMES))
        else:
            self.sas = PitchSAS(c.sas.gain_kq, c.sas.lead_tq_s)
        self._prepared = (None, None)        # (stamp, (x1, AirPoint, inversion terms)) of hdi
        self.counts = {"steps": 0, "safe_command_steps": 0, "saturated_steps": 0,
                       "singular_steps": 0}
        self._last_diag = {}

    @property
    def reads_accel(self) -> bool:
        """The law reads the accel topic (q_dot of the SAS, the body angular acceleration of
        INDI); the others need no subscription."""
        return self.law in ACCEL_LAWS

    @property
    def prepares(self) -> bool:
        """The law has a state's part that `prepare` computes ahead of the command."""
        return self.law in THREE_AXIS_LAWS

    def attitude_command(self, command, stale: bool) -> np.ndarray:
        """The command the law flies: `command` while fresh, else the step or safe command."""
        if command is None and self.step_command is not None:
            return self.step_command
        if command is None or stale:
            self.counts["safe_command_steps"] += 1
            return self.safe_command
        return command

    def prepare(self, stamp_ns: int, odometry, air):
        """x1 (5.2-1), the air point and the inversion terms at the state of `stamp_ns`."""
        if self._prepared[0] == stamp_ns:
            return
        roll, pitch, _ = quat_to_euler(odometry.quaternion_wxyz)
        x1 = np.array([air[AIRSPEED], air[ALPHA], air[BETA], *odometry.rates_body, roll, pitch])
        speed_of_sound = air[AIRSPEED] / air[MACH] if air[MACH] > 0.0 else 0.0
        point = AirPoint(air[DENSITY], speed_of_sound, G0)
        self._prepared = (stamp_ns, (x1, point, self.controller.inversion_terms(x1, point)))

    def compute(self, stamp_ns: int, odometry, air, accel, command, command_stale: bool):
        """The surface command [eL, eR, rudder] rad of step `stamp_ns`."""
        if self.law == "hdi_longitudinal":
            surfaces = self._longitudinal_surfaces(odometry, air, command, command_stale)
        elif self.law in THREE_AXIS_LAWS:
            self.prepare(stamp_ns, odometry, air)
            x1, point, terms = self._prepared[1]
            surfaces, diag = self.controller.compute(
                x1, point, self.attitude_command(command, command_stale), self.dt, terms=terms,
                angular_accel=accel.angular_accel_body if self.law == "indi" else None)
            self.counts["saturated_steps"] += int(diag["saturated"].any())
            self.counts["singular_steps"] += int(diag["fallback_used"])
            self._last_diag = diag
        else:
            q, q_dot = odometry.rates_body[1], accel.angular_accel_body[1]
            surfaces, _, saturated = limit_surfaces((0.0, self.sas.command(q, q_dot), 0.0),
                                                    self.limit)
            self.counts["saturated_steps"] += int(saturated.any())
        self.counts["steps"] += 1
        return surfaces

    def _longitudinal_surfaces(self, odometry, air, command, command_stale) -> np.ndarray:
        """delta_e of (4.2-22) at x1 = [Vc, alpha, Q, Theta] on both elevons; a singular
        inversion holds the previous surfaces (counted in singular_steps)."""
        x1 = (air[AIRSPEED], air[ALPHA], odometry.rates_body[1],
              quat_to_euler(odometry.quaternion_wxyz)[1])
        law = self.longitudinal
        try:
            elevator = law.step(self.dt, x1, self.attitude_command(command, command_stale)[0])
        except ValueError:
            self.counts["singular_steps"] += 1
            return self._surfaces
        self.counts["saturated_steps"] += int(abs(elevator) >= law.command_limit)
        self._surfaces = mix(0.0, elevator, 0.0)
        return self._surfaces

    def diagnostic_values(self) -> dict:
        values = dict(self.counts)
        values["law"] = self.law
        if self._last_diag:
            values["condition_number"] = float(self._last_diag["condition_number"])
            values["fallback_used"] = bool(self._last_diag["fallback_used"])
            raw = self._last_diag["surface_command_raw"]
            values.update({f"{name}.raw_command_deg": math.degrees(v)
                           for name, v in zip(SURFACE_NAMES, raw)})
            if self.law == "indi":           # the moment model's error in surface units
                values.update({f"indi_correction.{name}_deg": math.degrees(v) for name, v in
                               zip(("delta_a", "delta_e", "delta_r"),
                                   self._last_diag["incremental_correction"])})
        return values
