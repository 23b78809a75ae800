"""Actuators node: the ROS shell of wires_control.actuators_loop.ActuatorsLoop (the real servo
bank between surface command and surface state; lockstep, lazy servo advance and stale hold are
described there).

A command stamped t_k is answered with the surface state at t_k (docs/DESIGN.md section 4); a
repeated stamp re-sends the cached answer. In real time a wall watchdog (every diagnostics
period of sim time at the real-time factor) keeps the diagnostics going while no command
arrives, so the stale input is reported.
"""
from wires_control.actuators_loop import ActuatorsLoop
from wires_msgs.contract import DECODERS, encode_named_values
from wires_msgs.node_base import WiresNode, run_standalone


class ActuatorsNode(WiresNode):
    NODE_NAME = "actuators"
    DIAGNOSTICS_KEY = "diagnostics_actuators"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.loop = ActuatorsLoop(self.scenario)
        self.publisher("surface_state")
        self.command = self.subscribe("surface_command", DECODERS["surface_command"],
                                      self._on_command, on_duplicate=self.resend_answer)
        if not self.lockstep:
            sim = self.scenario.simulation
            self._watchdog = self.create_timer(sim.diagnostics_period_s / sim.realtime_factor,
                                               self._watch)

    def _on_command(self, command):
        stamp = command.stamp_ns
        state = self.loop.answer(stamp, command.position)
        msg = encode_named_values("surface_state", stamp, state.position, state.rate)
        self.answer("surface_state", stamp, msg)
        self.advance(stamp)

    def _watch(self):
        """Real time without commands: report at the sim time estimated from the wall clock."""
        if self.loop.command_ns is None:
            return
        now = self.sim_time_ns()              # runs on with the wall clock (WiresNode)
        if now - self.loop.command_ns > self.command.stale_after_ns:
            self.advance(now)

    def diagnostic_values(self) -> dict:
        values = self.loop.diagnostic_values()
        values["holding"] = values["holding"] or (
            self.now_ns is not None and self.command.is_stale(self.now_ns))
        return values


def main(args=None):
    return run_standalone(ActuatorsNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
