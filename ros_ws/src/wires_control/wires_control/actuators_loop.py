"""The actuators' side of the lockstep loop (no ROS): the real servo bank
(`configure.servo_bank`) between surface command and surface state.

    loop = ActuatorsLoop(scenario)
    state = loop.answer(stamp_ns, command)     # ServoState at stamp_ns, then hold `command`

A command stamped t_k is answered with the surface state at t_k; the servos then hold that
command (zero-order hold) over the next step (docs/DESIGN.md section 4). The servos are advanced
lazily, from their time to the stamp of the next command, in whole loop steps, so the same code
serves real-time runs where commands arrive late or not at all: once the last command is older
than simulation.stale_after_s the servos hold the position they had then (the command becomes
that position; counted as `hold_steps`) until a new command arrives. The actuators node
(wires_control.actuators_node) and the bare loop (wires_bringup.bare) both drive this class.
"""
import math
import operator

import numpy as np

from wires_control.configure import servo_bank
from wires_msgs.contract import SURFACE_NAMES
from wires_msgs.timebase import seconds_to_ns, step_ns


class ActuatorsLoop:
    """Servo bank, its clock and the held command."""

    def __init__(self, scenario):
        self.servos = servo_bank(scenario)
        self.step_ns = step_ns(scenario.simulation.loop_rate_hz)
        self.dt = self.step_ns * 1e-9
        self.stale_after_ns = seconds_to_ns(scenario.simulation.stale_after_s)
        self._travel = [c.travel_limit_rad for c in self.servos.configs]
        self._command = np.zeros(len(SURFACE_NAMES))
        self.command_ns = None               # stamp of the command the servos follow
        self.holding = False                 # command stale: servos hold their position
        self._servo_ns = None                # time of the servo state
        self.steps = self.at_stop_steps = self.hold_steps = 0

    def advance_servos(self, stamp_ns: int):
        """Servos from their time to `stamp_ns` under the held command (ZOH), holding their
        position once the command is older than the stale limit."""
        hold_from = self.command_ns + self.stale_after_ns
        while self._servo_ns < stamp_ns:
            if not self.holding and self._servo_ns >= hold_from:
                self.holding = True
                self._command = self.servos.state.position.copy()
            self.hold_steps += int(self.holding)
            self.servos.advance(self.dt, self._command)
            self._servo_ns += self.step_ns

    def answer(self, stamp_ns: int, command):
        """The servo state (ServoState) at `stamp_ns`; the servos then follow `command` [rad]
        (wire order) from there. The first command sets the servo clock to its stamp."""
        if self._servo_ns is None:
            self._servo_ns = self.command_ns = stamp_ns
            self.servos.reset(time=stamp_ns * 1e-9)
        self.advance_servos(stamp_ns)
        state = self.servos.state
        self._command, self.command_ns, self.holding = command, stamp_ns, False
        self.steps += 1
        self.at_stop_steps += any(map(operator.le, self._travel, map(abs, state.position.tolist())))
        return state

    def diagnostic_values(self) -> dict:
        state = self.servos.state
        values = {f"{name}.position_deg": math.degrees(p)
                  for name, p in zip(SURFACE_NAMES, state.position)}
        values["steps"] = self.steps
        values["steps_at_travel_stop"] = self.at_stop_steps
        values["hold_steps"] = self.hold_steps
        values["holding"] = self.holding
        return values
