"""Actuators node: the servo bank (wires_control.servo) between surface command and surface state.

Lockstep (docs/DESIGN.md section 4): a command stamped t_k is answered with the surface state at
t_k; the servos then hold that command (zero-order hold) over the next step. The servos are
advanced lazily, from their time to the stamp of the next command, in whole loop steps, so the
same code serves real-time runs where commands can arrive late or be skipped.
"""
import functools
import math

import numpy as np

from wires_control.configure import servo_bank
from wires_msgs.contract import SURFACE_NAMES, decode_named_values, encode_named_values
from wires_msgs.node_base import WiresNode, run_standalone


class ActuatorsNode(WiresNode):
    NODE_NAME = "actuators"
    DIAGNOSTICS_KEY = "diagnostics_actuators"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.servos = servo_bank(self.scenario)
        self._travel = np.array([c.travel_limit_rad for c in self.servos.configs])
        self._command = np.zeros(len(SURFACE_NAMES))
        self._servo_ns = None                # time of the servo state
        self._answered = (None, None)        # (stamp, message) of the last answer
        self._steps = self._at_stop_steps = 0
        self.publisher("surface_state")
        self.subscribe("surface_command",
                       functools.partial(decode_named_values, "surface_command"),
                       self._on_command, on_duplicate=self._resend)

    def _resend(self, command):
        """A retransmitted command: the same answer again (lockstep retry)."""
        if command.stamp_ns == self._answered[0]:
            self.publish("surface_state", self._answered[1])

    def _on_command(self, command):
        stamp = command.stamp_ns
        if self._servo_ns is None:                        # first command: servo clock = stamp
            self._servo_ns = stamp
            self.servos.reset(time=stamp * 1e-9)
        while self._servo_ns < stamp:                     # zero-order hold of the last command
            self.servos.step(self.dt, self._command)
            self._servo_ns += self.step_ns
        state = self.servos.state
        msg = encode_named_values("surface_state", stamp, state.position, state.rate)
        self.publish("surface_state", msg)
        self._answered = (stamp, msg)
        self._command = command.position
        self._steps += 1
        self._at_stop_steps += int(np.any(np.abs(state.position) >= self._travel))
        self.advance(stamp)

    def diagnostic_values(self) -> dict:
        state = self.servos.state
        values = {f"{name}.position_deg": math.degrees(p)
                  for name, p in zip(SURFACE_NAMES, state.position)}
        values["steps"] = self._steps
        values["steps_at_travel_stop"] = self._at_stop_steps
        return values


def main(args=None):
    return run_standalone(ActuatorsNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
