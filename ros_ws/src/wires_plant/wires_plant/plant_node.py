"""Plant node: owns simulation time, steps the plant of wires_plant.configure.build_plant
(wires_plant.sixdof, the TM-600 short-period airframe of wires_plant.short_period or the
chapter-4 longitudinal airframe of wires_plant.longitudinal_plant) and publishes
clock, odometry, navsat, accel, air data and wind; consumes the surface state. Navsat and wind
go out every plant.navsat_rate_hz / plant.wind_rate_hz (the steps k that are multiples of their
sample period, and the final step), the others at every step.

Lockstep (docs/DESIGN.md section 4): publish step k stamped t_k, wait for the surface state
stamped t_k, integrate to t_{k+1}, publish step k+1. The first step starts once the graph is
wired (`expected_endpoints`: every contract topic has the publishers and subscribers the
harness expects). A step unanswered for half of simulation.input_timeout_s of wall time is
re-sent once (a message lost at start-up or pushed out of a reader's queue by a flood cannot
stall the run; the nodes answer a repeated stamp with their cached answer); a step left
unanswered for simulation.input_timeout_s ends the run with an error naming the input. Real time: steps on a wall timer at
loop_rate_hz x realtime_factor, with the latest surface state held.

The run ends at simulation.terminal_altitude_m, simulation.duration_s or a plant error; the node
publishes the final state, a final diagnostics (terminated_reason) and sets `finished`
(standalone: the process exits, code 0 for a normal end, 1 for an error).
"""
import math
import time

import numpy as np

from wires_msgs.contract import DECODERS, TOPICS, encode_wire
from wires_msgs.node_base import WiresNode, run_standalone
from wires_plant.plant_loop import OUTPUT_KEYS, PlantLoop

POLL_S = 0.02              # wall period of the start / timeout / retransmit checks
STARTUP_TIMEOUT_S = 30.0   # wall time allowed for the graph to wire up
RESEND = "resend"          # StepRetry's verdict: the step goes out once more


class StepRetry:
    """The lockstep retry of a plant (this node's and the floor's, wires_bringup.floor): a step
    unanswered for half of `timeout_s` of wall time since it went out (`sent_wall`) goes out
    once more, one unanswered for `timeout_s` ends the run with an error."""

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self.sent_wall = time.monotonic()
        self.resent_ns = None               # the step re-sent last
        self.count = 0                      # steps re-sent

    def verdict(self, stamp_ns: int, now: float) -> str:
        """"" (wait on), RESEND (send step `stamp_ns` once more; counted) or the error."""
        waited = now - self.sent_wall
        if waited > self.timeout_s:
            return (f"error: no surface_state stamped {stamp_ns * 1e-9:.6f} s "
                    f"within {self.timeout_s} s")
        if waited > 0.5 * self.timeout_s and self.resent_ns != stamp_ns:
            self.resent_ns = stamp_ns
            self.count += 1
            return RESEND
        return ""


def start_delay(node, start_delay_s) -> float:
    """The start delay [s] of a plant node: the argument, or else its ROS parameter (declared
    here)."""
    node.declare_parameter("start_delay_s", 0.0)
    if start_delay_s is None:
        start_delay_s = node.get_parameter("start_delay_s").value
    return float(start_delay_s)


class PlantNode(WiresNode):
    """The ROS shell of wires_plant.plant_loop.PlantLoop (`self.loop`): start-up wiring,
    publishing, the lockstep handshake, retransmits and timeouts, real-time stepping."""
    NODE_NAME = "plant"
    DIAGNOSTICS_KEY = "diagnostics_plant"
    OUTPUT_KEYS = OUTPUT_KEYS
    INPUTS_WAIT_FOR_READERS = False     # the root: its first step waits for the whole graph

    def __init__(self, scenario=None, context=None, expected_endpoints=None, start_delay_s=None,
                 **kwargs):
        super().__init__(scenario, context, expected_endpoints=expected_endpoints, **kwargs)
        self.start_delay_s = start_delay(self, start_delay_s)
        self.ready_check = None                 # optional callable() -> bool (in-process harness)
        self._ready_since = None
        self._startup_timeout = STARTUP_TIMEOUT_S if self.expected else math.inf
        if not self.expected:                   # started by hand: wait for a controller loop
            self.expected = {TOPICS["surface_state"].name: (1, 1),
                             TOPICS["odometry"].name: (1, 1)}
        self.loop = PlantLoop(self.scenario)
        self.finished = False
        self.terminated_reason = ""
        self.started = False
        self.on_progress = None                 # callable(PlantNode) at each diagnostics period
        self.on_finish = None                   # callable(PlantNode) once at the end
        self._surface_hold = (np.zeros(3), np.zeros(3))
        self._retry = StepRetry(self.scenario.simulation.input_timeout_s)
        for key in self.OUTPUT_KEYS:
            self.publisher(key)
        self.surface = self.subscribe("surface_state", DECODERS["surface_state"], self._on_surface)
        self._poll_timer = self.create_timer(POLL_S, self._poll)
        self._step_timer = None

    @property
    def k(self) -> int:
        return self.loop.k

    @property
    def stamp_ns(self) -> int:
        return self.loop.stamp_ns

    # ------------------------------------------------------------ start, timeout, real time

    def start(self):
        """Publish step 0 (lockstep) or start the wall timer (real time)."""
        self.started = True
        self.loop.start()
        self._publish_step()
        if not self.lockstep:
            period = self.dt / self.scenario.simulation.realtime_factor
            self._step_timer = self.create_timer(period, self._realtime_step)

    def _poll(self):
        if self.finished:
            return
        now = time.monotonic()
        if not self.started:
            ready = self.graph_ready() and (self.ready_check is None or self.ready_check())
            if ready:
                self._ready_since = self._ready_since or now
                if now - self._ready_since >= self.start_delay_s:
                    self.start()
            elif now - self._created_wall > self._startup_timeout:
                self.finish(f"error: graph not wired after {STARTUP_TIMEOUT_S} s "
                            f"(expected {self.expected})")
            return
        if not self.lockstep:
            return
        verdict = self._retry.verdict(self.stamp_ns, now)
        if verdict == RESEND:
            self._publish_messages()                    # the timeout counts from the first send
        elif verdict:
            self.finish(verdict)

    def _realtime_step(self):
        if not self.finished:
            self._step(self._surface_hold)

    # ------------------------------------------------------------ lockstep

    def _on_surface(self, value):
        self._surface_hold = (value.position, value.velocity)
        if self.lockstep and self.started and not self.finished \
                and value.stamp_ns == self.stamp_ns:
            self._step(self._surface_hold)

    def _step(self, surface_state):
        self.loop.step(surface_state)
        self._publish_step()

    def _publish_step(self):
        """The loop's step is out: publish it (when it goes out), then finish or go on."""
        loop = self.loop
        if loop.sent:
            self._publish_messages()
            self._retry.sent_wall = time.monotonic()
        if loop.end_reason:
            self.finish(loop.end_reason)
        else:
            self.advance(loop.stamp_ns)

    def _publish_messages(self):
        """The due outputs of step k in OUTPUT_KEYS order, each encoded just before it goes out
        (navsat and wind on their sample steps and at the end)."""
        loop = self.loop
        for key in loop.due_outputs():
            self.publish(key, encode_wire(key, *loop.output_wire(key)))

    def advance(self, now_ns):
        due = self.DIAGNOSTICS_KEY and now_ns >= self._next_diag_ns
        super().advance(now_ns)
        if due and self.on_progress is not None:
            self.on_progress(self)

    # ------------------------------------------------------------ end and diagnostics

    def finish(self, reason: str):
        if self.finished:
            return
        self.finished = True
        self.terminated_reason = reason
        self.loop.stop(reason)
        self.now_ns = self.stamp_ns
        if self._step_timer is not None:
            self._step_timer.cancel()
        self.publish_diagnostics(f"finished: {reason}")
        log = self.get_logger().error if reason.startswith("error") else self.get_logger().info
        log(f"plant finished at t = {self.stamp_ns * 1e-9:.3f} s: {reason}")
        if self.on_finish is not None:
            self.on_finish(self)

    def diagnostic_values(self) -> dict:
        values = {"time_s": self.stamp_ns * 1e-9, "step": self.k, "retransmits": self._retry.count,
                  "finished": self.finished, "terminated_reason": self.terminated_reason}
        values.update(self.loop.diagnostic_values())
        return values

    def result_code(self) -> int:
        return 1 if self.terminated_reason.startswith("error") or self.fault else 0


def main(args=None):
    return run_standalone(PlantNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
