"""Controller node: the ROS shell of wires_control.controller_loop.ControllerLoop (odometry,
air data, accel and attitude command -> surface command; the laws and the command selection are
described there).

Lockstep (docs/DESIGN.md section 4): computes once it holds odometry, air data, accel (law `sas`
only: the other laws do not subscribe to it) and (when a guidance node is in the graph,
`wait_for_guidance`) the attitude command all stamped t_k, and
publishes the surface command stamped t_k; a repeated stamp re-sends the cached command. With
law `hdi` the state's part of the law is prepared as soon as the state inputs are in, while the
attitude command is still on its way (off the loop's path). Real time: computes on every
odometry with the latest inputs.
"""
from wires_control.controller_loop import ControllerLoop
from wires_msgs.contract import DECODERS, encode_named_values
from wires_msgs.node_base import WiresNode, run_standalone

class ControllerNode(WiresNode):
    NODE_NAME = "controller"
    DIAGNOSTICS_KEY = "diagnostics_control"

    def __init__(self, scenario=None, context=None, wait_for_guidance=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.declare_parameter("wait_for_guidance", True)
        if wait_for_guidance is None:
            wait_for_guidance = self.get_parameter("wait_for_guidance").value
        self.wait_for_guidance = bool(wait_for_guidance) and self.lockstep
        self.loop = ControllerLoop(self.scenario)
        self.publisher("surface_command")
        state = ("odometry", "air_data") + (("accel",) if self.loop.reads_accel else ())
        for key in state + ("attitude_command",):
            self.subscribe(key, DECODERS[key], self._on_input, on_duplicate=self.resend_answer)
        self.odometry, self.air_data = self.inputs["odometry"], self.inputs["air_data"]
        self.accel, self.command = self.inputs.get("accel"), self.inputs["attitude_command"]
        self._state_inputs = tuple(self.inputs[key] for key in state)
        self._lockstep_inputs = self._state_inputs + (
            (self.command,) if self.wait_for_guidance else ())

    def waiting_for(self, stamp_ns) -> list:
        """Inputs not yet held at stamp_ns (for lockstep timeout messages)."""
        return [state.key for state in self._lockstep_inputs if state.stamp_ns != stamp_ns]

    def _on_input(self, value):
        stamp = self.odometry.stamp_ns
        if stamp is None or (self.answered_ns is not None and stamp <= self.answered_ns):
            return
        if self.lockstep:
            for state in self._state_inputs:
                if state.stamp_ns != stamp:
                    return
            if self.wait_for_guidance and self.command.stamp_ns != stamp:
                if self.loop.prepares:      # the state's part while the command is on its way
                    self.loop.prepare(stamp, self.odometry.value, self.air_data.value.position)
                return
        elif value is not self.odometry.value or self.air_data.value is None \
                or (self.accel is not None and self.accel.value is None):
            return                                       # real time: compute on odometry
        self._compute(stamp)

    def _compute(self, stamp):
        command = self.command.value
        surfaces = self.loop.compute(
            stamp, self.odometry.value, self.air_data.value.position,
            None if self.accel is None else self.accel.value,
            None if command is None else command.position, self.command.is_stale(stamp))
        msg = encode_named_values("surface_command", stamp, surfaces)
        self.answer("surface_command", stamp, msg)
        self.advance(stamp)

    def diagnostic_values(self) -> dict:
        return self.loop.diagnostic_values()


def main(args=None):
    return run_standalone(ControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
