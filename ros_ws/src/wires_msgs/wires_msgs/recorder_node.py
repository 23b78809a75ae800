"""The `recorder` node: every contract topic into a rosbag2-style MCAP bag (wires_msgs.recorder).

Subscriptions are raw (serialized CDR bytes, nothing is deserialized); each message is logged at
its own simulation stamp (header stamp, or the clock message's time for /clock). Publishes its
message counts on TOPICS['diagnostics_recorder'] every `diagnostics_period_s` of steady time.

Parameters: output_dir (bag directory; default `recording_<UTC date-time>`), scenario_file and
overrides (the resolved scenario is stored in the bag), diagnostics_period_s, chunk_duration_s
(sim time per chunk), and use_sim_time (accepted; the recording's times come from the messages
either way).
The bag is closed (summary + metadata.yaml) by close(), destroy_node(), the context's shutdown,
SIGINT or SIGTERM. Messages are taken as they come and written in batches, in the order taken
(the same bag: each message at its own stamp, the same chunks), so that the writer's code runs
once per batch instead of between every two steps of the loop: as a process, each subscription
callback appends its message and every `drain` (run_batches: every BATCH_S) writes them; in one
process (`subscribe=False`) the other nodes hand it each message they publish
(`tap((topic, data))`, a list append, no Python call per message), written at each of its
diagnostics. Reading its counts or closing it writes what is waiting first.
"""
from datetime import datetime, timezone
import functools
from pathlib import Path
import signal
import threading
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from wires_msgs.cdr import stamp_from_cdr
from wires_msgs.contract import TOPICS, encode_diagnostics, qos_profile
from wires_msgs.node_process import exit_with_harness, participant_start
from wires_msgs.recorder import contract_bag, stamped_records
from wires_msgs.scenario import Scenario, load_scenario, scenario_text as resolved_scenario_text
from wires_msgs.timebase import seconds_to_ns

NODE_NAME = "recorder"
# Reader-side history: deep, so a momentarily slow recorder queues instead of dropping.
RECORDER_DEPTH = 1000
DIAGNOSTICS_PERIOD_S = 1.0  # [s] default steady period of the diagnostics (and, in one process,
                           # of the tapped batches)
BATCH_S = 0.01             # [s] wall period of the batches (one wake-up per batch, not per message)
# First field of each contract type that carries the stamp (checked at start-up).
_STAMP_FIELDS = {("header", "std_msgs/Header"), ("clock", "builtin_interfaces/Time")}


def recorder_qos() -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _stamped_first(msg_type) -> bool:
    """True when the CDR stamp sits at byte 4 (first field is a header or a Time)."""
    first = next(iter(msg_type.get_fields_and_field_types().items()))
    return first in _STAMP_FIELDS


class RecorderNode(Node):
    """Records every topic of the contract. Keyword arguments override the ROS parameters.
    The scenario (`scenario`, or scenario_file with its `overrides`) is stored resolved in the
    bag and gives recording.compression and recording.chunk_size_bytes; `scenario_text` (not a
    parameter) is stored as given instead, with the default compression and chunk size."""

    def __init__(self, output_dir: str = None, scenario_text: str = None,
                 scenario_file: str = None, context=None, use_sim_time: bool = None,
                 diagnostics_period_s: float = None, chunk_duration_s: float = None,
                 scenario: Scenario = None, subscribe: bool = True):
        overrides = {"output_dir": _text(output_dir), "scenario_file": _text(scenario_file),
                     "use_sim_time": use_sim_time, "diagnostics_period_s": diagnostics_period_s,
                     "chunk_duration_s": chunk_duration_s}
        with participant_start():
            super().__init__(NODE_NAME, context=context, parameter_overrides=[
                Parameter(name, value=value) for name, value in overrides.items()
                if value is not None])
        self.declare_parameter("output_dir", "")
        self.declare_parameter("scenario_file", "")
        self.declare_parameter("overrides", Parameter.Type.STRING_ARRAY)
        self.declare_parameter("diagnostics_period_s", DIAGNOSTICS_PERIOD_S)
        self.declare_parameter("chunk_duration_s", 1.0)
        bag_dir = self.get_parameter("output_dir").value or (
            "recording_" + datetime.now(timezone.utc).strftime("%Y_%m_%d-%H_%M_%S"))
        scenario_path = self.get_parameter("scenario_file").value
        if scenario is None and scenario_text is None and scenario_path:
            try:
                scenario_overrides = self.get_parameter("overrides").value or ()
            except ParameterUninitializedException:          # not given
                scenario_overrides = ()
            scenario = load_scenario(scenario_path, list(scenario_overrides))
        bag_options = {}
        if scenario is not None:
            scenario_path = str(scenario.source)
            scenario_text = resolved_scenario_text(scenario)
            bag_options = {"compression": scenario.recording.compression,
                           "chunk_bytes": scenario.recording.chunk_size_bytes}
        period_s = float(self.get_parameter("diagnostics_period_s").value)
        if not period_s > 0:
            raise ValueError(f"diagnostics_period_s must be > 0, got {period_s}")
        chunk_duration_s = float(self.get_parameter("chunk_duration_s").value)
        if not chunk_duration_s > 0:
            raise ValueError(f"chunk_duration_s must be > 0, got {chunk_duration_s}")

        for topic in TOPICS.values():
            if not _stamped_first(topic.msg_type):
                raise ValueError(f"topic {topic.name}: {topic.type_name} does not start with a "
                                 "header or a Time, the recorder cannot read its stamp")
        self._lock = threading.RLock()
        self._tapped = []                 # (topic, data) taken, not yet written
        self._handled = 0                 # messages taken and written (or refused)
        self.tap = self._tapped.append
        self.dropped_after_close = 0
        self.rejected = 0                 # messages too short to hold a stamp
        self.writer = contract_bag(
            bag_dir, scenario_text or "",
            Path(scenario_path).name if scenario_path else "scenario.yaml",
            seconds_to_ns(chunk_duration_s), **bag_options)
        self.context.on_shutdown(self.close)
        diagnostics = TOPICS["diagnostics_recorder"]
        self._diagnostics = self.create_publisher(diagnostics.msg_type, diagnostics.name,
                                                  qos_profile(diagnostics))
        self.subscribed = subscribe
        self.recorder_subscriptions = {
            topic.name: self.create_subscription(
                topic.msg_type, topic.name, functools.partial(self.record, topic.name),
                recorder_qos(), raw=True)
            for topic in TOPICS.values()} if subscribe else {}
        self._diagnostics_timer = self.create_timer(
            period_s, self.publish_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"recording {len(TOPICS)} topics into {self.writer.bag_dir}")

    def write_tapped(self):
        """Write the messages taken by `tap` so far (one batch; a batch holding a message that
        cannot be written is written one by one, each refusal counted with its reason)."""
        with self._lock:
            batch = take_all(self._tapped)
            if not batch:
                return
            self._handled += len(batch)
            try:
                self.writer.write_many(stamped_records(batch))
            except ValueError:
                for name, data in batch:
                    self._write(name, data)

    def record(self, name: str, data: bytes):
        """Take one message of topic `name` (its subscription's callback), written with the
        next batch (`drain`) at its own stamp."""
        self._tapped.append((name, data))

    def _write(self, name: str, data: bytes):
        try:
            self.writer.write(name, data, stamp_from_cdr(data))
        except ValueError as error:
            if self.writer.closed:
                self.dropped_after_close += 1
                return
            self.rejected += 1
            self.get_logger().warning(f"{name}: not recorded ({error})",
                                      throttle_duration_sec=5.0)

    @property
    def message_counts(self) -> dict:
        """{topic: messages recorded}."""
        self.write_tapped()
        return dict(self.writer.message_counts)

    def handled(self) -> int:
        """Messages taken so far (recorded, rejected, dropped or waiting for their batch)."""
        return self._handled + len(self._tapped)

    def drain(self, executor):
        """Run the executor's queued events until two calls in a row take no message, then
        write what they took (one batch)."""
        idle = 0
        while idle < 2:
            before = self.handled()
            executor.spin_once(timeout_sec=0.0)
            idle = idle + 1 if self.handled() == before else 0
        self.write_tapped()

    def publish_diagnostics(self):
        """Publish the message counts (total, flushed to disk, per topic)."""
        with self._lock:
            self.write_tapped()
            values = {"messages": self.writer.message_count,
                      "flushed_messages": self.writer.flushed_count,
                      "chunks": self.writer.chunk_count,
                      "dropped_after_close": self.dropped_after_close,
                      "rejected": self.rejected,
                      "bag": str(self.writer.bag_dir)}
            values.update(self.writer.message_counts)
            stamp_ns = self.writer.end_ns or 0
            level = "warn" if self.writer.closed else "ok"
        message = encode_diagnostics(stamp_ns, NODE_NAME, level,
                                     "closed" if level == "warn" else "recording", values)
        self._diagnostics.publish(message)
        if not self.subscribed:
            self.tap((TOPICS["diagnostics_recorder"].name, message))

    def close(self):
        """Close the bag (idempotent): summary, metadata record and metadata.yaml written."""
        with self._lock:
            if self.writer.closed:
                return
            self.write_tapped()
            self.writer.close()
        if self.context.ok():        # after shutdown the rosout log publisher is gone
            self.get_logger().info(
                f"closed {self.writer.bag_dir}: {self.writer.message_count} messages")

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def take_all(items: list) -> list:
    """The items of a list that others append to, removed from it (an append from another
    thread meanwhile stays for the next take)."""
    count = len(items)
    taken = items[:count]
    del items[:count]
    return taken


def _text(path):
    """A path argument as the string parameter it overrides (None stays None)."""
    return None if path is None else str(path)


def run_batches(node_class, args=None):
    """The recorder process's loop (also the floor's recorder, wires_bringup.floor): every
    BATCH_S of wall time it runs what the executor queued (the recorder is off the lockstep
    loop; a wake-up per message would take CPU from the loop's processes). SIGINT/SIGTERM stop
    the loop between batches (own handlers, not rclpy's, whose shutdown can race the executor's
    wait set); the last batch is taken, then the node destroyed. `node_class()` has `drain`."""
    exit_with_harness()
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = node_class()
        executor = EventsExecutor(context=node.context)   # the cheapest wake-up per message
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            time.sleep(BATCH_S)
            node.drain(executor)
        if rclpy.ok():
            node.drain(executor)             # what queued during the last sleep
    finally:
        if node is not None:
            node.destroy_node()              # (the recorder: closes the bag)
        rclpy.try_shutdown()


def main(args=None):
    """Console script `recorder_node`: --ros-args -p output_dir:=... -p scenario_file:=...;
    records in batches (run_batches), then closes the bag."""
    run_batches(RecorderNode, args)


if __name__ == "__main__":
    main()
