"""Base class of the WIRES nodes: contract publishers/subscriptions, safe decoding, staleness,
sim-time diagnostics and the scenario parameter.

A subscription created with `subscribe(key, decode, callback)` takes the serialized message (raw
CDR bytes, decoded by `decode`, see wires_msgs.contract) and never lets an exception out of the
callback: a ContractError, a negative stamp, a stamp older than the last accepted one, or a stamp
more than FUTURE_TOLERANCE_S beyond the node's sim time (`sim_time_ns`: the last `advance`, in
real time plus the wall time since then at the real-time factor, else the newest stamp it
accepted on any input) is counted per input with the last reason (diagnostics
`<input>.rejected`, `<input>.last_reject_reason`), and the input keeps its last good value. A
fresh node (a restart mid-flight) has no sim time yet and takes the stamp of its first message. A message with the same stamp as the last accepted one is a retransmission (lockstep
retry): counted as a duplicate and passed to `on_duplicate`; `resend_answer` there re-sends the
node's last `answer` once per step (the plant re-sends a step once, with all its outputs).
An exception raised by the node's own callback is a fault: logged, reported as an error in the
diagnostics and kept in `fault`.

Start-up of a node process (`expected_endpoints` given: {topic: (publishers, subscribers)} of the
whole graph, the harness's readers included): a node other than the plant subscribes to its
inputs only once each of its own publishers has matched (as the writer sees it) the subscribers
expected on its topic (at most WIRING_TIMEOUT_S). The plant, whose first step waits for every
expected subscriber, so starts only once every node's writers have matched every reader: a
participant that missed another's first discovery announcements finds it at the next periodic
one, seconds later, and a volatile reader drops what was written before. The processes of a run
create their DDS participants one at a time and end with their harness (wires_msgs.node_process).

Time is the simulation time of the stamps (integer ns): `advance(now_ns)` tells the base the
node's current step, which drives staleness and the periodic diagnostics (no wall timers, so
diagnostics are identical run to run in lockstep).
"""
from __future__ import annotations

import functools
import gc
import signal
import threading
import time
import traceback

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.parameter import Parameter

from wires_msgs.contract import DECODERS, TOPICS, ContractError, encode_diagnostics, qos_profile
from wires_msgs.node_process import exit_with_harness, participant_start
from wires_msgs.scenario import Scenario, load_scenario
from wires_msgs.timebase import seconds_to_ns, step_ns

# A stamp more than this beyond the node's sim time is rejected as "in the future".
FUTURE_TOLERANCE_S = 1.0
SPIN_SLICE_S = 0.1        # standalone: wall period of the stop checks
FINAL_FLUSH_S = 0.2       # standalone: wall time for the last diagnostics to go out
REJECT_LOG_PERIOD_S = 5.0  # wall period of the (throttled) rejection warnings in the log
WIRING_POLL_S = 0.02      # wall period of a node's check that its outputs reach their readers
# wall time a node's inputs wait for its outputs' readers at most, from its construction
# (shorter than the plant's start-up timeout from its own, plant_node.STARTUP_TIMEOUT_S: a node
# built within seconds of the plant warns, naming the topics, before the plant gives up)
WIRING_TIMEOUT_S = 20.0
# Lockstep reader-side history of an input: deep, so that a burst (e.g. a flood of bad messages
# on a keyless topic) queues instead of pushing the step's own message out of a depth-10 queue.
# Real time keeps the contract depth: a starved node should drop old samples, not work through
# a backlog of stale ones.
INPUT_DEPTH = 100
# The last message decoded on each topic in this process: (bytes, decoder, stamp, value); in one
# process every subscriber of a topic gets the same bytes, and all but the first take the value
# (shared: a node never changes a decoded value in place).
_DECODED = {}
_NEVER_STALE = 1 << 62                    # [ns] (a node without inputs)


def parse_endpoints(entries) -> dict:
    """['/topic:publishers:subscribers', ...] -> {topic: (publishers, subscribers)}."""
    result = {}
    for entry in entries:
        name, pubs, subs = entry.rsplit(":", 2)
        result[name] = (int(pubs), int(subs))
    return result


def stamp_of(data) -> int:
    """Stamp [ns] of a decoded contract value (dataclass, (stamp, value) tuple or clock int)."""
    if isinstance(data, int):
        return data
    if isinstance(data, tuple):
        return data[0]
    return data.stamp_ns


def _decode_stamped(decode, msg) -> tuple:
    """(stamp_ns, value) of a decoder without a `stamped` form."""
    value = decode(msg)
    return stamp_of(value), value


class InputState:
    """The last good value of one input and its health counters."""
    __slots__ = ("key", "value", "stamp_ns", "received", "rejected", "duplicates",
                 "stale_steps", "last_reason", "stale_after_ns")

    def __init__(self, key: str, stale_after_ns: int):
        self.key = key
        self.value = None
        self.stamp_ns = None
        self.received = self.rejected = self.duplicates = self.stale_steps = 0
        self.last_reason = ""
        self.stale_after_ns = stale_after_ns

    def has(self, stamp_ns: int) -> bool:
        """True when the held value is stamped exactly `stamp_ns`."""
        return self.stamp_ns == stamp_ns

    def is_stale(self, now_ns: int) -> bool:
        return self.stamp_ns is None or now_ns - self.stamp_ns > self.stale_after_ns

    def reject(self, reason: str):
        self.rejected += 1
        self.last_reason = reason


class WiresNode(Node):
    """A WIRES node. Subclasses set NODE_NAME and DIAGNOSTICS_KEY (a contract topic key);
    STANDARD_PUBLISH: every message through rclpy's Publisher.publish (see `publisher`);
    INPUTS_WAIT_FOR_READERS: with expected endpoints, inputs only once the outputs reach their
    readers (`add_input`; False for the plant: its start waits for the whole graph)."""
    NODE_NAME = "wires_node"
    DIAGNOSTICS_KEY = ""
    STANDARD_PUBLISH = False
    INPUTS_WAIT_FOR_READERS = True

    def __init__(self, scenario: Scenario | None = None, context=None, parameter_overrides=None,
                 node_name: str | None = None, expected_endpoints=None):
        with participant_start():
            super().__init__(node_name or self.NODE_NAME, context=context,
                             parameter_overrides=parameter_overrides)
        self.declare_parameter("scenario_file", "")
        self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("expected_endpoints", [""])
        if expected_endpoints is None:
            expected_endpoints = [e for e in self.get_parameter("expected_endpoints").value if e]
        # {topic name: (publishers, subscribers)} of the graph (none: a node started by hand)
        self.expected = (dict(expected_endpoints) if isinstance(expected_endpoints, dict)
                         else parse_endpoints(expected_endpoints))
        self._created_wall = time.monotonic()
        # the subscriptions waiting for this node's outputs to reach their readers (add_input)
        self._waiting_inputs = [] if self.expected and self.INPUTS_WAIT_FOR_READERS else None
        self._wiring_timer = None
        if scenario is None:
            path = self.get_parameter("scenario_file").value or None
            try:
                overrides = self.get_parameter("overrides").value or ()
            except ParameterUninitializedException:          # not given
                overrides = ()
            scenario = load_scenario(path, list(overrides))
        self.scenario = scenario
        self.step_ns = step_ns(scenario.simulation.loop_rate_hz)
        self.dt = self.step_ns * 1e-9
        self.lockstep = scenario.simulation.mode == "lockstep"
        self.now_ns = None                       # the node's sim time (last advance)
        self.fault = ""
        self.inputs: dict[str, InputState] = {}
        self._input_states = ()                  # self.inputs' values (advance counts them)
        self._fresh_until_ns = -1                # no input is stale up to this sim time
        self._contract_publishers = {}           # key -> (publisher, topic name, publish_raw)
        self._last_answer = None                 # [key, stamp, message, re-sent] of the last step
        self.answered_ns = None                  # stamp of the step answered last
        self.published: dict[str, int] = {}      # messages published per topic key
        self._diag_period_ns = seconds_to_ns(scenario.simulation.diagnostics_period_s)
        self._next_diag_ns = 0
        self._stale_after_ns = seconds_to_ns(scenario.simulation.stale_after_s)
        self._future_ns = seconds_to_ns(FUTURE_TOLERANCE_S)
        self._newest_ns = None                   # newest stamp accepted on any input
        self._advanced_wall = None               # wall time [s] of the last advance
        # real time: sim time runs on with the wall clock between advances
        self._wall_rate = 0.0 if self.lockstep else scenario.simulation.realtime_factor
        self.halted = False                      # halt(): inputs ignored, timers gone
        self.tap = None                          # callable((topic name, data)) of each message sent
        if self.DIAGNOSTICS_KEY:
            self.publisher(self.DIAGNOSTICS_KEY)

    # ------------------------------------------------------------ topics

    def publisher(self, key: str):
        """The (single) publisher of contract topic `key`."""
        if key not in self._contract_publishers:
            topic = TOPICS[key]
            publisher = self.create_publisher(topic.msg_type, topic.name, qos_profile(topic))
            # a per-step topic's CDR bytes go straight to the rcl publisher: rclpy's
            # Publisher.publish adds a guard against destruction from another thread (a fifth
            # of a publish's time), and these are published from the executor's thread only
            # (a destroyed publisher raises RCLError); plans (a real-time re-plan's thread) and
            # diagnostics keep the guard
            direct = key in DECODERS and not self.STANDARD_PUBLISH
            send = publisher.handle.publish_raw if direct else publisher.publish
            self._contract_publishers[key] = (publisher, topic.name, send)
            self.published[key] = 0
        return self._contract_publishers[key][0]

    def graph_ready(self) -> bool:
        """Every expected endpoint is discovered and this node's own publishers are matched."""
        for name, (pubs, subs) in self.expected.items():
            if self.count_publishers(name) < pubs or self.count_subscribers(name) < subs:
                return False
        return self.publishers_matched(self.expected)

    def publishers_matched(self, endpoints: dict) -> bool:
        """Each of this node's contract publishers reaches the subscribers `endpoints`
        ({topic name: (publishers, subscribers)}) expects on its topic."""
        return not self.unmatched_publishers(endpoints)

    def unmatched_publishers(self, endpoints: dict) -> list:
        """The topics of this node's contract publishers short of their expected subscribers."""
        return [name for publisher, name, _ in self._contract_publishers.values()
                if publisher.get_subscription_count() < endpoints.get(name, (0, 0))[1]]

    def publish(self, key: str, msg):
        entry = self._contract_publishers.get(key)
        if entry is None:
            self.publisher(key)
            entry = self._contract_publishers[key]
        if type(msg) is bytes:
            entry[2](msg)
        else:
            entry[0].publish(msg)
        self.published[key] += 1
        if self.tap is not None:              # one process: the recorder takes its copy here
            self.tap((entry[1], msg))

    def answer(self, key: str, stamp_ns: int, msg):
        """Publish this node's answer to step `stamp_ns` and keep it for one re-send."""
        self.publish(key, msg)
        self._last_answer = [key, stamp_ns, msg, False]
        self.answered_ns = stamp_ns

    def resend_answer(self, value):
        """on_duplicate of a lockstep node: a repeated input of the step answered last gets that
        answer again, once (the repeats of the step's other inputs need no further copy)."""
        last = self._last_answer
        if last is not None and stamp_of(value) == last[1] and not last[3]:
            last[3] = True
            self.publish(last[0], last[2])

    def subscribe(self, key: str, decode, callback=None, stale_after_s=None,
                  on_duplicate=None) -> InputState:
        """Subscribe to contract topic `key`; `decode(msg)` -> value; `callback(value)` for a
        new stamp, `on_duplicate(value)` for a repeat of the last accepted stamp."""
        topic = TOPICS[key]
        stale_ns = self._stale_after_ns if stale_after_s is None else seconds_to_ns(stale_after_s)
        state = InputState(key, stale_ns)
        self.inputs[key] = state
        self._input_states = tuple(self.inputs.values())
        self._fresh_until_ns = -1

        stamped = getattr(decode, "stamped", None) or functools.partial(_decode_stamped, decode)

        def receive(msg):
            if self.halted:
                return
            last = _DECODED.get(key)
            if last is not None and last[1] is decode and last[0] == msg:
                stamp, value = last[2], last[3]
            else:
                try:
                    stamp, value = stamped(msg)
                except (ContractError, ValueError, TypeError, AttributeError) as error:
                    self._reject(state, str(error))
                    return
                if type(msg) is bytes:
                    _DECODED[key] = (msg, decode, stamp, value)
            held = state.stamp_ns
            # lockstep's every message: the next stamp, within the tolerance of the sim time
            if not (held is not None and held < stamp and self.lockstep
                    and self.now_ns is not None and stamp <= self.now_ns + self._future_ns):
                if not self._accepted(state, stamp, value, on_duplicate):
                    return
            state.received += 1
            state.value, state.stamp_ns = value, stamp
            if self._newest_ns is None or stamp > self._newest_ns:
                self._newest_ns = stamp
            if callback is not None:
                try:
                    callback(value)
                except Exception:                   # a core failure must not kill the executor
                    self._fault()

        self.add_input(topic, receive)
        return state

    def add_input(self, topic, receive):
        """Subscribe `receive` to the raw messages of contract topic `topic` at the input QoS:
        at once, or (a node process of a multi-process run, INPUTS_WAIT_FOR_READERS) once
        every publisher of this node has matched its expected subscribers."""
        args = (topic.msg_type, topic.name, receive, self.input_qos(topic))
        if self._waiting_inputs is None:
            self.create_subscription(*args, raw=True)
            return
        self._waiting_inputs.append(args)
        if self._wiring_timer is None:
            self._wiring_timer = self.create_timer(WIRING_POLL_S, self._subscribe_when_wired,
                                                   clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _subscribe_when_wired(self):
        """The wiring timer: the waiting inputs are subscribed once the outputs reach their
        readers, or after WIRING_TIMEOUT_S with a warning naming the topics short of them."""
        waited = time.monotonic() - self._created_wall
        unmatched = self.unmatched_publishers(self.expected)
        if unmatched and waited < WIRING_TIMEOUT_S:
            return
        if unmatched:
            self.get_logger().warning(f"{unmatched} short of their expected subscribers after "
                                      f"{waited:.1f} s: inputs subscribed anyway")
        else:
            self.get_logger().info(f"outputs matched by their readers after {waited:.2f} s: "
                                   "inputs subscribed")
        self.destroy_timer(self._wiring_timer)
        for args in self._waiting_inputs:
            self.create_subscription(*args, raw=True)
        self._waiting_inputs = None

    def _accepted(self, state: InputState, stamp: int, value, on_duplicate) -> bool:
        """Whether a decoded input is new (else it is rejected or counted as a duplicate)."""
        if stamp < 0:
            self._reject(state, f"stamp {stamp} ns before the simulation start")
            return False
        if state.stamp_ns is not None and stamp < state.stamp_ns:
            self._reject(state, f"stamp {stamp} ns older than the last accepted "
                                f"{state.stamp_ns}")
            return False
        reference = self.now_ns if self.lockstep else self.sim_time_ns()
        if reference is None:
            reference = self._newest_ns
        if reference is not None and stamp > reference + self._future_ns:
            self._reject(state, f"stamp {stamp} ns more than {FUTURE_TOLERANCE_S} s beyond "
                                f"the sim time {reference}")
            return False
        if stamp == state.stamp_ns:
            state.duplicates += 1
            if on_duplicate is not None:
                self._guarded(on_duplicate, value)
            return False
        return True

    def input_qos(self, topic):
        """QoS of an input: the contract's, deeper in lockstep (INPUT_DEPTH)."""
        qos = qos_profile(topic)
        if self.lockstep:
            qos.depth = max(qos.depth, INPUT_DEPTH)
        return qos

    def halt(self):
        """Stop working (the end of a standalone run): ignore every input and cancel every timer,
        so the last diagnostics describe the node's final state."""
        self.halted = True
        for timer in list(self.timers):
            self.destroy_timer(timer)

    def _reject(self, state: InputState, reason: str):
        state.reject(reason)
        self.get_logger().warning(f"{state.key} rejected: {reason}",
                                  throttle_duration_sec=REJECT_LOG_PERIOD_S)

    def _guarded(self, function, *args):
        try:
            function(*args)
        except Exception:                       # a core failure must not kill the executor
            self._fault()

    def _fault(self):
        """Keep (and log) the exception being handled as the node's fault."""
        if not self.fault:
            self.fault = traceback.format_exc(limit=4).strip().splitlines()[-1]
            self.get_logger().error(f"{self.get_name()} fault: {traceback.format_exc()}")

    # ------------------------------------------------------------ time and diagnostics

    def advance(self, now_ns: int):
        """The node reached sim time `now_ns`: count stale inputs, publish due diagnostics."""
        self.now_ns = now_ns
        if self._wall_rate:
            self._advanced_wall = time.monotonic()
        if now_ns > self._fresh_until_ns:
            self._count_stale(now_ns)
        if self.DIAGNOSTICS_KEY and now_ns >= self._next_diag_ns:
            self._next_diag_ns = (now_ns // self._diag_period_ns + 1) * self._diag_period_ns
            self.publish_diagnostics()

    def _count_stale(self, now_ns: int):
        """Count the inputs stale at `now_ns` (InputState.is_stale), and keep the sim time up to
        which none can be: the earliest stamp + stale_after_ns of them (an input's stamp only
        grows), so that a step with every input fresh costs one comparison."""
        fresh_until = _NEVER_STALE
        for state in self._input_states:
            if state.stamp_ns is None:
                state.stale_steps += 1
                fresh_until = -1
                continue
            until = state.stamp_ns + state.stale_after_ns
            if now_ns > until:
                state.stale_steps += 1
            if until < fresh_until:
                fresh_until = until
        self._fresh_until_ns = fresh_until

    def sim_time_ns(self):
        """The node's sim time: the last advance (real time: plus the wall time since then at
        the real-time factor, so a node starved for a while accepts the stamps that went on
        meanwhile), else the newest stamp accepted; None before any."""
        if self.now_ns is None:
            return self._newest_ns
        if not self._wall_rate:
            return self.now_ns
        waited = time.monotonic() - self._advanced_wall
        return self.now_ns + seconds_to_ns(waited * self._wall_rate)

    def diagnostic_values(self) -> dict:
        """Node-specific key/values for the diagnostics (override)."""
        return {}

    def health(self) -> dict:
        """Counters of every input plus the node's own values."""
        values = {}
        for key, state in self.inputs.items():
            values[f"{key}.received"] = state.received
            values[f"{key}.rejected"] = state.rejected
            values[f"{key}.duplicates"] = state.duplicates
            values[f"{key}.stale_steps"] = state.stale_steps
            if state.last_reason:
                values[f"{key}.last_reject_reason"] = state.last_reason
        values.update({f"published.{k}": n for k, n in self.published.items()})
        values.update(self.diagnostic_values())
        if self.fault:
            values["fault"] = self.fault
        return values

    def result_code(self) -> int:
        """Exit code of a standalone run: 1 after a fault."""
        return 1 if self.fault else 0

    def publish_diagnostics(self, message: str = ""):
        stamp = self.now_ns or 0
        values = self.health()
        problems = [k for k in self.inputs if self.inputs[k].rejected
                    or self.inputs[k].is_stale(stamp)]
        level = "error" if self.fault else ("warn" if problems else "ok")
        text = message or self.fault or (f"inputs with problems: {problems}" if problems else "ok")
        self.publish(self.DIAGNOSTICS_KEY,
                     encode_diagnostics(stamp, self.get_name(), level, text, values))


def run_standalone(node_class, args=None):
    """`main()` of a node: spin (EventsExecutor) until SIGINT/SIGTERM or `node.finished`, then
    halt it, publish a last diagnostics (final state and counters: nothing changes them while
    it goes out) and clean up; returns the exit code."""
    from rclpy.experimental import EventsExecutor
    exit_with_harness()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    node = None
    try:
        node = node_class()
        executor = EventsExecutor(context=node.context)
        executor.add_node(node)
        gc.freeze()     # the set-up's objects are never scanned again by the cyclic collector
        never = Future()
        while not stop.is_set() and not getattr(node, "finished", False):
            executor.spin_until_future_complete(never, timeout_sec=SPIN_SLICE_S)
        node.halt()
        if node.DIAGNOSTICS_KEY:
            node.publish_diagnostics("stopped")
            executor.spin_until_future_complete(never, timeout_sec=FINAL_FLUSH_S)
        return node.result_code()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
