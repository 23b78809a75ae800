"""rclpy's floor for the WIRES message pattern: what the node graph would cost if our own code
did nothing but answer (the reference of `./scripts/bench fly`'s glue_ratio).

The floor nodes have the WIRES nodes' names, topics, QoS, depths, raw subscriptions and
publishing order (wires_bringup.graph.wiring), the plant's start-up wait and poll timer, the
same diagnostics period, plans at the re-plan times and the recorder's subscriptions; they run
under the same harness (`run_graph(..., floor=True)`: one EventsExecutor in one process, or
one process each with the same start order and the recorder's 10 ms batches). Their callbacks
read the stamp and, once every input of a step is in, publish a pre-encoded message of the
real size with that stamp: no decoding, no validation, no model. The plant steps for the
scenario's duration.
"""
import struct
import sys
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from wires_msgs.cdr import stamp_from_cdr
from wires_msgs.contract import (TOPICS, AccelData, NamedValues, NavSatData, OdometryData,
                                 PlanData, encode, encode_plan)
from wires_msgs.node_base import WiresNode, run_standalone
from wires_msgs.node_process import participant_start
from wires_msgs.recorder_node import (DIAGNOSTICS_PERIOD_S, RecorderNode, recorder_qos,
                                      run_batches, take_all)
from wires_msgs.scenario import sample_steps
from wires_msgs.timebase import NS_PER_S, seconds_to_ns
from wires_plant.plant_loop import OUTPUT_KEYS
from wires_plant.plant_node import (POLL_S, RESEND, STARTUP_TIMEOUT_S, StepRetry,
                                    start_delay)

PLAN_POSES = 56   # predicted points of the default flight's first plan (6 s steps)


def message_templates() -> dict:
    """A message of each data topic with representative values (the real wire size)."""
    zeros, unit = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    values = {
        "odometry": OdometryData(0, zeros, unit, zeros, zeros),
        "air_data": NamedValues(0, np.arange(9.0)), "navsat": NavSatData(0, 0.6, -2.0, 1.0e4),
        "wind": (0, zeros), "accel": AccelData(0, zeros, zeros), "clock": 0,
        "attitude_command": NamedValues(0, zeros), "surface_command": NamedValues(0, zeros),
        "surface_state": NamedValues(0, zeros, zeros)}
    templates = {key: bytearray(encode(key, value)) for key, value in values.items()}
    templates["plan"] = bytearray(encode_plan(PlanData(
        0, np.arange(PLAN_POSES) * 6 * NS_PER_S, np.zeros((PLAN_POSES, 3)))))
    return templates


class FloorNode(WiresNode):
    """A floor node: WiresNode's parameters, publishers and diagnostics; inputs are raw
    subscriptions whose callback gets the stamp only (`listen`). It publishes through rclpy's
    own Publisher.publish (the WIRES nodes skip its destruction guard on per-step topics: our
    code, not rclpy's cost)."""
    STANDARD_PUBLISH = True

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.templates = message_templates()
        self.held = {}                      # input key -> stamp of its last message
        self.answered = -1                  # stamp of the last answer
        self._answer = None                 # its topic key, and whether it was sent again
        self._resent = False

    def listen(self, keys, callback):
        for key in keys:
            topic = TOPICS[key]

            def receive(data, key=key):
                stamp = stamp_from_cdr(data)
                if stamp == self.held.get(key):     # a repeat of this input (a step re-sent)
                    if stamp == self.answered:
                        self.resend_answer()
                    return
                self.held[key] = stamp
                callback()
            self.add_input(topic, receive)

    def send(self, key: str, stamp_ns: int):
        """Publish the template of `key` stamped `stamp_ns`."""
        data = self.templates[key]
        struct.pack_into("<iI", data, 4, *divmod(stamp_ns, NS_PER_S))
        self.publish(key, bytes(data))

    def answer_once(self, key: str, stamp_ns: int):
        """Answer step `stamp_ns` (once) and advance the node's time (diagnostics)."""
        self.send(key, stamp_ns)
        self.answered, self._answer, self._resent = stamp_ns, key, False
        self.advance(stamp_ns)

    def resend_answer(self):
        """A repeated input of the step answered last (the plant's lockstep retry) gets that
        answer again, once, as a WIRES node's (WiresNode.resend_answer)."""
        if self._answer is not None and not self._resent:
            self._resent = True
            self.send(self._answer, self.answered)


class FloorPlant(FloorNode):
    NODE_NAME = "plant"
    DIAGNOSTICS_KEY = "diagnostics_plant"
    INPUTS_WAIT_FOR_READERS = False

    def __init__(self, scenario=None, context=None, expected_endpoints=None, start_delay_s=None,
                 **kwargs):
        super().__init__(scenario, context, expected_endpoints=expected_endpoints, **kwargs)
        self.start_delay_s = start_delay(self, start_delay_s)
        self.ready_check = self.on_progress = self.on_finish = None
        self._ready_since = None
        self.k, self.stamp_ns, self.started, self.finished = 0, 0, False, False
        self.retry = StepRetry(self.scenario.simulation.input_timeout_s)
        self.terminated_reason = ""
        self.loop = self                    # graph.run_graph sets loop.end_ns for `until`
        self.end_ns = seconds_to_ns(self.scenario.simulation.duration_s)
        self.sample_every = sample_steps(self.scenario)
        for key in OUTPUT_KEYS:
            self.publisher(key)
        self.listen(("surface_state",), self._on_surface)
        self.create_timer(POLL_S, self._poll)

    def _poll(self):
        if self.finished:
            return
        now = time.monotonic()
        if self.started:        # the plant's lockstep retry and timeout
            verdict = self.retry.verdict(self.stamp_ns, now)
            if verdict == RESEND:
                self._send_outputs(final=False)
            elif verdict:
                self.finish(verdict)
            return
        if self.graph_ready() and (self.ready_check is None or self.ready_check()):
            self._ready_since = self._ready_since or now
            if now - self._ready_since >= self.start_delay_s:
                self.started = True
                self._publish_step()
        elif now - self._created_wall > STARTUP_TIMEOUT_S:
            self.finish("error: floor graph not wired")

    def _on_surface(self):
        if self.started and not self.finished and self.held["surface_state"] == self.stamp_ns:
            self.k += 1
            self.stamp_ns = self.k * self.step_ns
            self._publish_step()

    def _publish_step(self):
        final = self.stamp_ns >= self.end_ns
        self._send_outputs(final)
        self.retry.sent_wall = time.monotonic()
        if final:
            self.finish("duration")
        else:
            due = self.stamp_ns >= self._next_diag_ns
            self.advance(self.stamp_ns)
            if due and self.on_progress is not None:
                self.on_progress(self)

    def finish(self, reason):
        if self.finished:
            return
        self.finished, self.terminated_reason, self.now_ns = True, reason, self.stamp_ns
        self.publish_diagnostics(f"finished: {reason}")
        if self.on_finish is not None:
            self.on_finish(self)

    def _send_outputs(self, final: bool):
        for key in OUTPUT_KEYS:
            every = self.sample_every.get(key)
            if every is None or final or self.k % every == 0:
                self.send(key, self.stamp_ns)

    def diagnostic_values(self) -> dict:
        return {"time_s": self.stamp_ns * 1e-9, "step": self.k, "retransmits": self.retry.count,
                "finished": self.finished, "terminated_reason": self.terminated_reason}

    def result_code(self) -> int:
        return 1 if self.terminated_reason.startswith("error") else 0


class FloorGuidance(FloorNode):
    NODE_NAME = "guidance"
    DIAGNOSTICS_KEY = "diagnostics_guidance"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        from wires_bringup.graph import wiring
        needs = wiring(self.scenario, in_process=False)["guidance"][1]
        self.sample_ns = {key: every * self.step_ns
                          for key, every in sample_steps(self.scenario).items()}
        self.every_step = tuple(key for key in needs if key not in self.sample_ns)
        self.replan_ns = seconds_to_ns(self.scenario.guidance.replan_period_s)
        self.publisher("attitude_command")
        self.publisher("plan")
        self.listen(needs, self._on_input)

    def _on_input(self):
        held, stamp = self.held, self.held.get("odometry")
        if stamp is None or stamp <= self.answered:
            return
        for key in self.every_step:
            if held.get(key) != stamp:
                return
        for key, period in self.sample_ns.items():
            if held.get(key, -1) < stamp // period * period:
                return
        if stamp % self.replan_ns == 0:
            self.send("plan", stamp)
        self.answer_once("attitude_command", stamp)


class FloorController(FloorNode):
    NODE_NAME = "controller"
    DIAGNOSTICS_KEY = "diagnostics_control"

    def __init__(self, scenario=None, context=None, wait_for_guidance=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        from wires_bringup.graph import wiring
        self.declare_parameter("wait_for_guidance", True)
        self.needs = wiring(self.scenario, in_process=False)["controller"][1]
        self.publisher("surface_command")
        self.listen(self.needs, self._on_input)

    def _on_input(self):
        stamp = self.held.get("odometry")
        if stamp is None or stamp <= self.answered:
            return
        if all(self.held.get(key) == stamp for key in self.needs):
            self.answer_once("surface_command", stamp)


class FloorActuators(FloorNode):
    NODE_NAME = "actuators"
    DIAGNOSTICS_KEY = "diagnostics_actuators"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.publisher("surface_state")
        self.listen(("surface_command",), self._on_command)

    def _on_command(self):
        self.answer_once("surface_state", self.held["surface_command"])


class FloorRecorder(Node):
    """Every contract topic, raw, at the recorder's depth (or, in one process, from the others'
    taps into a list, taken in a batch at each diagnostics period, as the recorder); each
    message only counted."""

    def __init__(self, context=None, subscribe=True, **_ignored):
        with participant_start():
            super().__init__("recorder", context=context)
        self.count = 0
        self._tapped = []
        self.tap = self._tapped.append
        if subscribe:
            for topic in TOPICS.values():
                self.create_subscription(topic.msg_type, topic.name, self._take,
                                         recorder_qos(), raw=True)
        else:
            self.create_timer(DIAGNOSTICS_PERIOD_S, self.write_tapped,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _take(self, _data):
        self.count += 1

    def write_tapped(self):
        self.count += len(take_all(self._tapped))

    def handled(self) -> int:
        return self.count + len(self._tapped)

    drain = RecorderNode.drain               # the recorder's batch: until two idle rounds


NODES = {"plant": FloorPlant, "guidance": FloorGuidance, "controller": FloorController,
         "actuators": FloorActuators, "recorder": FloorRecorder}


def main(argv=None):
    """`python -m wires_bringup.floor NODE --ros-args ...`: one floor node as a process."""
    argv = sys.argv[1:] if argv is None else argv
    name, args = argv[0], ["floor"] + argv[1:]
    if name == "recorder":
        run_batches(FloorRecorder, args)
        return 0
    return run_standalone(NODES[name], args)


if __name__ == "__main__":
    raise SystemExit(main())
