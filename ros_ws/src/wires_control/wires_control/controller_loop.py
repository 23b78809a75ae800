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
from numba import njit, typeof

from wires_control.configure import THREE_AXIS_LAWS, attitude_controller, longitudinal_hdi
from wires_control.hdi import (AIR_POINT, DECOUPLING, DRIFT, FEEDTHROUGH, INPUT_MATRIX,
                               STATE_RATE, STATE_SIZE, X1, Y, Y_DOT, _airframe_terms_kernel,
                               limit_surfaces)
from wires_control.sas import PitchSAS
from wires_msgs.contract import SURFACE_NAMES
from wires_msgs.timebase import step_ns
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import G0
from wires_plant.frames import quat_to_euler
from wires_plant.surfaces import mix

_quat_to_euler = njit(cache=True)(quat_to_euler)    # compiled from the one Python source
ACCEL_LAWS = ("sas", "indi")              # control.law values that read the accel topic
# air-data value indices (contract AIR_DATA_NAMES)
AIRSPEED, ALPHA, BETA, MACH, _, DENSITY = range(6)


@njit(cache=True)
def _state_kernel(quaternion, rates, air, gravity, geometry, inertia, inverse, alpha_grid,
                  mach_grid, by_cell, use_cl_de, use_cd_de, use_cl_q, state_scale, step, state,
                  clamps):
    """The state's part of a step in one compiled call: x1 (5.2-1) from the odometry's
    attitude and rates and the air data, the air point and the inversion terms
    (_airframe_terms_kernel) into `state` (wires_control.hdi's prepared-state layout, STATE_SIZE
    floats); returns the kernel's status (table clamps, -1 if the terms are not finite)."""
    roll, pitch, _ = _quat_to_euler(quaternion)
    x1 = state[X1:X1 + 8]
    x1[0], x1[1], x1[2] = air[AIRSPEED], air[ALPHA], air[BETA]
    x1[3], x1[4], x1[5] = rates[0], rates[1], rates[2]
    x1[6], x1[7] = roll, pitch
    speed_of_sound = air[AIRSPEED] / air[MACH] if air[MACH] > 0.0 else 0.0
    state[AIR_POINT], state[AIR_POINT + 1], state[AIR_POINT + 2] = (
        air[DENSITY], speed_of_sound, gravity)
    state[Y], state[Y + 1], state[Y + 2] = x1[1], x1[2], x1[6]
    return _airframe_terms_kernel(
        x1, air[DENSITY], speed_of_sound, gravity, geometry, inertia, inverse, alpha_grid,
        mach_grid, by_cell, use_cl_de, use_cd_de, use_cl_q, state_scale, step,
        state[Y_DOT:Y_DOT + 3], state[DRIFT:DRIFT + 3],
        state[DECOUPLING:DECOUPLING + 9].reshape((3, 3)),
        state[FEEDTHROUGH:FEEDTHROUGH + 9].reshape((3, 3)), state[STATE_RATE:STATE_RATE + 8],
        state[INPUT_MATRIX:INPUT_MATRIX + 24].reshape((8, 3)), clamps)


_STATE_ENTRIES = {}


def _state_entry(arguments):
    """_state_kernel by its machine code for these argument types (compiled or loaded from the
    cache once per process), called without numba's type dispatch."""
    signature = tuple(typeof(a) for a in arguments)
    entry = _STATE_ENTRIES.get(signature)
    if entry is None:
        entry = _STATE_ENTRIES[signature] = _state_kernel.compile(signature)
    return entry


def _float_vector(value):
    """value as a C-ordered float64 array, or None."""
    try:
        return np.ascontiguousarray(value, dtype=float)
    except (TypeError, ValueError):
        return None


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
            self._state_call = None         # (_state_kernel's entry, its model arguments)
        elif self.law == "hdi_longitudinal":
            self.longitudinal = longitudinal_hdi(scenario)
            self._surfaces = np.zeros(len(SURFACE_NAMES))
        else:
            self.sas = PitchSAS(c.sas.gain_kq, c.sas.lead_tq_s)
        self._prepared = (None, None)        # (stamp, prepared state) of hdi, indi (the
                                             # tuple (x1, AirPoint, inversion terms) if Python's)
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
        """x1 (5.2-1), the air point and the inversion terms at the state of `stamp_ns`: the
        prepared state (wires_control.hdi's layout at STATE_SIZE), in one compiled call."""
        if self._prepared[0] == stamp_ns:
            return
        quaternion = _float_vector(odometry.quaternion_wxyz)
        rates = _float_vector(odometry.rates_body)
        values = _float_vector(air)
        if quaternion is None or rates is None or values is None or quaternion.shape != (4,) \
                or rates.shape != (3,) or values.ndim != 1 or values.size <= DENSITY:
            x1, point = self._x1_and_air(odometry, air)     # Python's path (and its messages)
            self._prepared = (stamp_ns, (x1, point, self.controller.inversion_terms(x1, point)))
            return
        controller = self.controller
        if self._state_call is None:
            model = controller.terms_arguments()
            sample = (quaternion, rates, values, G0, *model, np.empty(STATE_SIZE),
                      controller.db._clamps)
            self._state_call = (_state_entry(sample), model)
        entry, model = self._state_call
        state = np.empty(STATE_SIZE)
        db = controller.db
        clamps = db._clamps
        status = entry(quaternion, rates, values, G0, *model, state, clamps)
        if status:
            db.add_clamps(clamps)
        if status < 0:
            raise ValueError("x1: the inversion model is not finite at this state "
                             f"({state[X1:X1 + 8].tolist()})")
        self._prepared = (stamp_ns, state)

    @staticmethod
    def _x1_and_air(odometry, air):
        """x1 and the AirPoint as Python builds them (the generic path and compute's messages)."""
        roll, pitch, _ = quat_to_euler(odometry.quaternion_wxyz)
        x1 = np.array([air[AIRSPEED], air[ALPHA], air[BETA], *odometry.rates_body, roll, pitch])
        speed_of_sound = air[AIRSPEED] / air[MACH] if air[MACH] > 0.0 else 0.0
        return x1, AirPoint(air[DENSITY], speed_of_sound, G0)

    def compute(self, stamp_ns: int, odometry, air, accel, command, command_stale: bool):
        """The surface command [eL, eR, rudder] rad of step `stamp_ns`."""
        if self.law == "hdi_longitudinal":
            surfaces = self._longitudinal_surfaces(odometry, air, command, command_stale)
        elif self.law in THREE_AXIS_LAWS:
            self.prepare(stamp_ns, odometry, air)
            state = self._prepared[1]
            command = self.attitude_command(command, command_stale)
            angular_accel = accel.angular_accel_body if self.law == "indi" else None
            controller = self.controller
            if type(state) is tuple:        # prepared by Python's path
                result = None
                x1, point, terms = state
            else:
                result = controller.step(state, command, self.dt, angular_accel)
            if result is None:              # compute's path: its pseudo-input, or its messages
                if type(state) is not tuple:
                    x1, point = self._x1_and_air(odometry, air)
                    terms = controller.state_terms(state)
                result = controller.compute(x1, point, command, self.dt, terms=terms,
                                            angular_accel=angular_accel)
            surfaces, diag = result
            saturated = diag["saturated"]            # any(): three flags, without a reduction
            self.counts["saturated_steps"] += int(bool(saturated[0] or saturated[1] or saturated[2]))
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
