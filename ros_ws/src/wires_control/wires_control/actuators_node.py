"""Actuators node: the servo bank (wires_control.servo) between surface command and surface state.

Lockstep (docs/DESIGN.md section 4): a command stamped t_k is answered with the surface state at
t_k; the servos then hold that command (zero-order hold) over the next step. The servos are
advanced lazily, from their time to the stamp of the next command, in whole loop steps, so the
same code serves real-time runs where commands can arrive late or be skipped.

Stale command (real time: the controller stopped): once the last command is older than
simulation.stale_after_s the servos hold the position they had then (the command becomes that
position; counted as `hold_steps`), until a new command arrives. In real time a wall watchdog
(every diagnostics period of sim time at the real-time factor) keeps the diagnostics going while
no command arrives, so the stale input is reported.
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
        self._command_ns = None              # stamp of the command the servos follow
        self._holding = False                # command stale: servos hold their position
        self._servo_ns = None                # time of the servo state
        self._steps = self._at_stop_steps = self._hold_steps = 0
        self.publisher("surface_state")
        self.command = self.subscribe("surface_command",
                                      functools.partial(decode_named_values, "surface_command"),
                                      self._on_command, on_duplicate=self.resend_answer)
        if not self.lockstep:
            sim = self.scenario.simulation
            self._watchdog = self.create_timer(sim.diagnostics_period_s / sim.realtime_factor,
                                               self._watch)

    def _advance_servos(self, stamp):
        """Servos from their time to `stamp` under the held command (ZOH), holding their
        position once the command is older than the stale limit."""
        hold_from = self._command_ns + self.command.stale_after_ns
        while self._servo_ns < stamp:
            if not self._holding and self._servo_ns >= hold_from:
                self._holding = True
                self._command = self.servos.state.position.copy()
            self._hold_steps += int(self._holding)
            self.servos.step(self.dt, self._command)
            self._servo_ns += self.step_ns

    def _on_command(self, command):
        stamp = command.stamp_ns
        if self._servo_ns is None:                        # first command: servo clock = stamp
            self._servo_ns = self._command_ns = stamp
            self.servos.reset(time=stamp * 1e-9)
        self._advance_servos(stamp)
        state = self.servos.state
        msg = encode_named_values("surface_state", stamp, state.position, state.rate)
        self.answer("surface_state", stamp, msg)
        self._command, self._command_ns, self._holding = command.position, stamp, False
        self._steps += 1
        self._at_stop_steps += int(np.any(np.abs(state.position) >= self._travel))
        self.advance(stamp)

    def _watch(self):
        """Real time without commands: report at the sim time estimated from the wall clock."""
        if self._command_ns is None:
            return
        now = self.sim_time_ns()              # runs on with the wall clock (WiresNode)
        if now - self._command_ns > self.command.stale_after_ns:
            self.advance(now)

    def diagnostic_values(self) -> dict:
        state = self.servos.state
        values = {f"{name}.position_deg": math.degrees(p)
                  for name, p in zip(SURFACE_NAMES, state.position)}
        values["steps"] = self._steps
        values["steps_at_travel_stop"] = self._at_stop_steps
        values["hold_steps"] = self._hold_steps
        values["holding"] = self._holding or (
            self.now_ns is not None and self.command.is_stale(self.now_ns))
        return values


def main(args=None):
    return run_standalone(ActuatorsNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
