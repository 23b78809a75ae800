"""The MCAP recorder: bag layout read back with independent readers (rosbags, mcap), the
chunk/flush policy, and crash safety of a recorder process killed mid-run.

Every wait polls a condition with a bounded timeout (no sleeps as synchronisation).
"""
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import time
import zlib

import numpy as np
import pytest
import rclpy
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from wires_msgs import contract as c
from wires_msgs.scenario import DEFAULT_SCENARIO, load_scenario
from wires_msgs.cdr import stamp_from_cdr
from wires_msgs.recorder import BagWriter, TopicSpec, read_messages_tolerant, recover
from wires_msgs.recorder_node import RecorderNode

DOMAIN_ID = 120 + os.getpid() % 100          # own graph per test process (0..232 allowed)
SCENARIO_TEXT = "# test scenario\nvehicle: wires015\nloop_rate_hz: 100\nseed: 7\n"
ROUND_STEP_NS = 600_000_000                   # in-process rounds: 0, 0.6, 1.2, 1.8 s
ROUNDS = 4
KILL_STEP_NS = 10_000_000                     # kill test: 100 Hz sim time
KILL_STEPS = 300                              # 3 s of sim time -> chunks [0,1), [1,2) flushed
TIMEOUT_S = 30.0                              # bound of every wait (loaded 2-core machine)
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
PUBLISHED_KEYS = [k for k in c.TOPICS if k != "diagnostics_recorder"]   # that one is its own


@pytest.fixture(scope="module", autouse=True)
def isolated_graph():
    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    yield
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    ctx.try_shutdown()


def spin_until(executor, condition, what, timeout_s=TIMEOUT_S):
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


def make_messages(k: int) -> dict:
    """One known message per published contract topic for round k (values depend on k)."""
    stamp = k * ROUND_STEP_NS
    angle = 0.1 * (k + 1)
    messages = {
        "clock": c.encode_clock(stamp),
        "odometry": c.encode_odometry(c.OdometryData(
            stamp, np.array([100.0 * k, -2.5 * k, -14_000.0 + k]),
            np.array([math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0]),
            np.array([600.0 - k, 0.5, 20.0]), np.array([0.01 * k, -0.02, 0.003]))),
        "navsat": c.encode_navsat(c.NavSatData(stamp, 0.5 + 1e-5 * k, 2.4, 14_000.0 - k)),
        "accel": c.encode_accel(c.AccelData(stamp, np.array([-1.0 * k, 0.2, -9.0]),
                                            np.array([0.1, -0.1 * k, 0.0]))),
        "air_data": c.encode_named_values("air_data", stamp,
                                          [620.0 - k, 0.1, 0.0, 1.9, 1.8e4, 0.09, 1.4e4,
                                           -0.05, 0.01 * k]),
        "wind": c.encode_wind(stamp, [5.0, -k, 0.25]),
        "attitude_command": c.encode_named_values("attitude_command", stamp,
                                                  [0.1, 0.0, -0.1 * k]),
        "plan": c.encode_plan(c.PlanData(stamp, np.array([stamp, stamp + 10**9]),
                                         np.array([[0.0, 0.0, -1.0e4], [300.0, k, -9.9e3]]))),
        "surface_command": c.encode_named_values("surface_command", stamp,
                                                 [0.01 * k, -0.01, 0.0]),
        "surface_state": c.encode_named_values("surface_state", stamp, [0.01 * k, -0.01, 0.0],
                                               [0.5, -0.5, 0.1 * k]),
    }
    for node in ("plant", "control", "actuators", "guidance"):
        messages[f"diagnostics_{node}"] = c.encode_diagnostics(stamp, node, "ok", "fine",
                                                               {"round": k})
    assert sorted(messages) == sorted(PUBLISHED_KEYS)
    return messages


def as_object(key, msg):
    """The ROS message object of what make_messages gives (per-step topics: CDR bytes)."""
    return c.to_message(key, msg) if isinstance(msg, bytes) else msg


def assert_same(ros_msg, bag_msg, path="msg"):
    """Field-by-field equality of an rclpy message and a rosbags-deserialized one."""
    for field in ros_msg.get_fields_and_field_types():
        expected, actual = getattr(ros_msg, field), getattr(bag_msg, field)
        where = f"{path}.{field}"
        if hasattr(expected, "get_fields_and_field_types"):
            assert_same(expected, actual, where)
        elif isinstance(expected, list) and expected and hasattr(expected[0],
                                                                 "get_fields_and_field_types"):
            assert len(expected) == len(actual), where
            for i, (e, a) in enumerate(zip(expected, actual)):
                assert_same(e, a, f"{where}[{i}]")
        elif isinstance(expected, bytes):                # byte fields: rclpy bytes, rosbags int
            assert list(expected) == [int(v) for v in np.atleast_1d(actual)], where
        elif isinstance(expected, str) or np.isscalar(expected):
            assert expected == actual, where
        else:
            np.testing.assert_array_equal(np.asarray(expected), np.asarray(actual), where)


# ---------------------------------------------------------------- in-process recording

@pytest.fixture
def recorded_bag(context, tmp_path):
    """Record ROUNDS rounds of every contract topic through a RecorderNode in-process."""
    bag_dir = tmp_path / "bag"
    recorder = RecorderNode(output_dir=str(bag_dir), scenario_text=SCENARIO_TEXT,
                            scenario_file="return_flight.yaml", context=context,
                            diagnostics_period_s=0.2)
    source = rclpy.create_node("test_source", context=context)
    publishers = {k: source.create_publisher(c.TOPICS[k].msg_type, c.TOPICS[k].name,
                                             c.qos_profile(c.TOPICS[k])) for k in PUBLISHED_KEYS}
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(source)
    subscriptions = recorder.recorder_subscriptions
    spin_until(executor, lambda: all(
        publishers[k].get_subscription_count() >= 1
        and subscriptions[c.TOPICS[k].name].get_publisher_count() >= 1
        for k in PUBLISHED_KEYS), "publisher/recorder matching")
    sent = []
    for k in range(ROUNDS):
        messages = make_messages(k)
        for key in PUBLISHED_KEYS:
            publishers[key].publish(messages[key])       # the encoders' bytes as they are
        sent.append({key: as_object(key, msg) for key, msg in messages.items()})
        spin_until(executor, lambda: all(
            recorder.message_counts[c.TOPICS[key].name] == k + 1 for key in PUBLISHED_KEYS),
            f"round {k} recorded")
    own = c.TOPICS["diagnostics_recorder"].name     # one published after every round
    before = recorder.message_counts[own]
    spin_until(executor, lambda: recorder.message_counts[own] > before, "own diagnostics recorded")
    counts = recorder.message_counts
    recorder.close()
    executor.shutdown()
    recorder.destroy_node()
    source.destroy_node()
    return bag_dir, sent, counts


def test_recording_reads_back_with_rosbags(recorded_bag):
    bag_dir, sent, counts = recorded_bag
    with Reader(bag_dir) as reader:
        connections = {conn.topic: conn for conn in reader.connections}
        assert set(connections) == {topic.name for topic in c.TOPICS.values()}
        received = {name: [] for name in connections}
        for conn, timestamp, raw in reader.messages():
            received[conn.topic].append((timestamp, bytes(raw), conn))
    for key in PUBLISHED_KEYS:
        topic = c.TOPICS[key]
        conn = connections[topic.name]
        assert conn.msgtype == topic.type_name
        assert conn.digest == TYPESTORE.hash_rihs01(topic.type_name)
        qos = conn.ext.offered_qos_profiles[0]
        assert (qos.depth, qos.reliability.name, qos.durability.name) == (
            topic.depth, "RELIABLE", "VOLATILE")
        records = received[topic.name]
        assert [t for t, _, _ in records] == [k * ROUND_STEP_NS for k in range(ROUNDS)]
        for k, (_, raw, _) in enumerate(records):
            expected = sent[k][key]
            # (bytes may differ in CDR padding, which is unspecified: compare the values;
            # rosbags' reader also checks that the size is exact)
            assert deserialize_message(raw, topic.msg_type) == expected
            assert_same(expected, TYPESTORE.deserialize_cdr(raw, conn.msgtype), topic.name)
    own = received[c.TOPICS["diagnostics_recorder"].name]
    assert len(own) == counts[c.TOPICS["diagnostics_recorder"].name] >= 1
    status = c.decode_diagnostics(deserialize_message(own[-1][1], c.TOPICS[
        "diagnostics_recorder"].msg_type))["wires/recorder"]
    assert int(status["messages"]) >= ROUNDS * len(PUBLISHED_KEYS)


def test_schemas_are_full_definitions(recorded_bag):
    bag_dir, _, _ = recorded_bag
    with Reader(bag_dir) as reader:
        definitions = {conn.msgtype: conn.msgdef for conn in reader.connections}
    odometry = definitions["nav_msgs/msg/Odometry"].data
    for dependency in ("std_msgs/Header", "builtin_interfaces/Time",
                       "geometry_msgs/PoseWithCovariance", "geometry_msgs/Quaternion"):
        assert f"\n{'=' * 80}\nMSG: {dependency}\n" in odometry
    for type_name, definition in definitions.items():
        assert definition.format.name == "MSG"
        # parsed independently, every type (root and dependencies) matches Jazzy's definition
        parsed = get_types_from_msg(definition.data, type_name)
        assert type_name in parsed
        for name, fields in parsed.items():
            assert fields == TYPESTORE.fielddefs[name], name


def test_metadata_and_mcap_summary(recorded_bag):
    bag_dir, _, counts = recorded_bag
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap" and info["version"] == 9
    assert info["message_count"] == sum(counts.values())
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]} == counts
    mcap_path = bag_dir / info["relative_file_paths"][0]
    assert mcap_path.is_file() and len(info["relative_file_paths"]) == 1
    data = mcap_path.read_bytes()
    # footer: opcode, length, summary_start, summary_offset_start, summary_crc, then the magic
    footer = data[-8 - 29:-8]
    _, _, summary_start, _, summary_crc = struct.unpack("<BQQQI", footer)
    assert summary_crc == zlib.crc32(footer[:-4], zlib.crc32(data[summary_start:-8 - 29]))
    with open(mcap_path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)        # chunk CRCs checked on read
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == info["message_count"]
        assert {ci.compression for ci in summary.chunk_indexes} == {"zstd"}
        assert len(summary.chunk_indexes) >= 2              # 1.8 s of sim time, 1 s chunks
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["reliability"] \
                == "reliable"
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg"
        times = [(m.log_time, m.publish_time) for _, _, m in reader.iter_messages()]
        assert all(log == publish for log, publish in times)
        assert info["starting_time"]["nanoseconds_since_epoch"] == min(t for t, _ in times)
        assert info["duration"]["nanoseconds"] == max(t for t, _ in times) - min(
            t for t, _ in times)
        attachments = list(reader.iter_attachments())
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    assert [(a.name, a.data.decode()) for a in attachments] == [
        ("return_flight.yaml", SCENARIO_TEXT)]
    assert "wires-msgs" in records["wires"]["software_version"]
    assert yaml.safe_load(records["rosbag2"]["serialized_metadata"])["message_count"] \
        == info["message_count"]


def test_every_contract_type_carries_its_stamp_at_byte_4():
    for key, message in make_messages(3).items():
        assert stamp_from_cdr(serialize_message(as_object(key, message))) == 3 * ROUND_STEP_NS, key
    big_endian = b"\x00\x00\x00\x00" + struct.pack(">iI", 3, 5)     # CDR_BE encapsulation
    assert stamp_from_cdr(big_endian) == 3_000_000_005
    with pytest.raises(ValueError, match="at least 12"):
        stamp_from_cdr(b"\x00\x01\x00\x00\x01")


# ---------------------------------------------------------------- chunk / flush policy

def _write_clock(writer, steps, step_ns=KILL_STEP_NS):
    for k in range(steps):
        writer.write("/clock", c.encode_clock(k * step_ns), k * step_ns)


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_chunks_span_at_most_the_chunk_duration(tmp_path, compression):
    with BagWriter(tmp_path / "bag", [TopicSpec("/clock", "rosgraph_msgs/msg/Clock")],
                   compression=compression) as writer:
        _write_clock(writer, 350)                       # 0 .. 3.49 s
        # chunks close when a stamp reaches 1 s past the chunk start: [0,1), [1,2), [2,3)
        assert (writer.chunk_count, writer.flushed_count) == (3, 300)
    with open(writer.mcap_path, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    spans = [(ci.message_start_time, ci.message_end_time) for ci in chunks]
    assert spans == [(s * 10**9, s * 10**9 + 990_000_000) for s in range(3)] + [
        (3 * 10**9, 3_490_000_000)]
    assert {ci.compression for ci in chunks} == {compression}
    with Reader(writer.bag_dir) as reader:
        assert [t for _, t, _ in reader.messages()] == [k * KILL_STEP_NS for k in range(350)]


def test_chunks_close_on_size(tmp_path):
    payload = len(c.encode_clock(0))
    with BagWriter(tmp_path / "bag", [TopicSpec("/clock", "rosgraph_msgs/msg/Clock")],
                   chunk_bytes=10 * payload) as writer:
        _write_clock(writer, 95, step_ns=1000)          # 95 us of sim time: size decides
    with open(writer.mcap_path, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert len(chunks) == 10                            # 9 chunks of 10 messages + 5


def test_a_batch_writes_the_bag_of_one_message_at_a_time(tmp_path):
    """write_many (the recorder's batches) against write per message: the same MCAP file byte
    for byte across chunk boundaries of both kinds (duration and size), and a batch holding a
    message that cannot be written refused before any of it is written."""
    topics = [TopicSpec("/clock", "rosgraph_msgs/msg/Clock"),
              TopicSpec("/wires/guidance/attitude_command", "sensor_msgs/msg/JointState")]
    messages = []
    for k in range(260):                                 # 2.6 s at 100 Hz, two topics
        stamp = k * KILL_STEP_NS
        messages.append(("/clock", c.encode_clock(stamp), stamp))
        messages.append((topics[1].name, c.encode_named_values(
            "attitude_command", stamp, (0.1, 0.0, 0.001 * k)), stamp))
    for chunk_bytes, chunks in ((5_000, 6), (1 << 20, 2)):     # closed on size, on duration
        files = []
        for name, batches in (("single", [[m] for m in messages]),
                              ("batches", [messages[i:i + 97]
                                           for i in range(0, len(messages), 97)])):
            with BagWriter(tmp_path / f"{name}_{chunk_bytes}" / "bag", topics, version="test",
                           chunk_bytes=chunk_bytes) as writer:
                for batch in batches:
                    writer.write_many(batch)
                assert writer.chunk_count >= chunks
            files.append(writer.mcap_path.read_bytes())
        assert files[0] == files[1]
    with BagWriter(tmp_path / "refused", topics, version="test") as writer:
        with pytest.raises(ValueError, match="not registered"):
            writer.write_many(messages[:5] + [("/other", messages[0][1], 0)])
        with pytest.raises(ValueError, match=">= 0"):
            writer.write_many([("/clock", messages[0][1], -1)] + messages[:5])
        assert writer.message_count == 0
        assert [stamp_from_cdr(m) for _, m, _ in messages[:4]] == [0, 0, KILL_STEP_NS,
                                                                   KILL_STEP_NS]


def test_open_file_yields_every_flushed_message_and_recovers(tmp_path):
    writer = BagWriter(tmp_path / "bag", [TopicSpec("/clock", "rosgraph_msgs/msg/Clock")],
                       scenario_text=SCENARIO_TEXT)
    _write_clock(writer, 250)                           # flushed: stamps < 2 s
    flushed = writer.flushed_count
    crashed = tmp_path / "crashed"
    crashed.mkdir()
    shutil.copy(writer.mcap_path, crashed / "crashed_0.mcap")   # the file as a kill leaves it
    writer.close()
    _, _, messages, attachments, _ = read_messages_tolerant(crashed / "crashed_0.mcap")
    assert len(messages) == flushed == 200
    assert [m.log_time for m in messages] == [k * KILL_STEP_NS for k in range(200)]
    assert attachments[0].data.decode() == SCENARIO_TEXT
    # a file cut inside its second chunk still yields the complete first chunk
    with open(writer.mcap_path, "rb") as stream:        # the copy is a prefix of this file
        second = make_reader(stream).get_summary().chunk_indexes[1]
    data = (crashed / "crashed_0.mcap").read_bytes()
    (crashed / "crashed_0.mcap").write_bytes(
        data[:second.chunk_start_offset + second.chunk_length // 2])
    _, _, cut, _, _ = read_messages_tolerant(crashed / "crashed_0.mcap")
    assert [m.log_time for m in cut] == [k * KILL_STEP_NS for k in range(100)]
    recovered = recover(crashed)
    with Reader(recovered) as reader:
        assert reader.message_count == 100
        assert [t for _, t, _ in reader.messages()] == [m.log_time for m in cut]


def test_writer_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="chunk_duration_ns"):
        BagWriter(tmp_path / "a", [], chunk_duration_ns=0)
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "b", [], compression="gzip")
    with pytest.raises(ValueError, match="type_name"):
        BagWriter(tmp_path / "c", [TopicSpec("/x", "no_such_msgs/msg/Thing")])
    with BagWriter(tmp_path / "d", [TopicSpec("/clock", "rosgraph_msgs/msg/Clock")]) as writer:
        with pytest.raises(ValueError, match="not registered"):
            writer.write("/other", b"\x00\x01\x00\x00" + bytes(8), 0)
    with pytest.raises(ValueError, match="not empty"):
        BagWriter(tmp_path / "d", [])


# ---------------------------------------------------------------- separate recorder process

class RecorderProcess:
    """The recorder console entry point in its own process, watched through its diagnostics."""

    def __init__(self, context, bag_dir, scenario_file):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "wires_msgs.recorder_node", "--ros-args",
             "-p", f"output_dir:={bag_dir}", "-p", f"scenario_file:={scenario_file}",
             "-p", "diagnostics_period_s:=0.1"],
            env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.node = rclpy.create_node("test_kill_source", context=context)
        self.status = None
        diagnostics = c.TOPICS["diagnostics_recorder"]
        self.node.create_subscription(diagnostics.msg_type, diagnostics.name, self._on_status, 10)
        clock = c.TOPICS["clock"]
        # deep publisher history: the burst below must not overwrite unacknowledged samples
        self.publisher = self.node.create_publisher(clock.msg_type, clock.name, 1000)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def _on_status(self, msg):
        self.status = c.decode_diagnostics(msg)["wires/recorder"]

    def count(self, key):
        return -1 if self.status is None else int(self.status[key])

    def wait(self, condition, what):
        def check():
            if self.process.poll() is not None:
                raise AssertionError(f"recorder exited early: {self.process.stdout.read()!r}")
            return condition()
        spin_until(self.executor, check, what)

    def publish_clock(self, steps):
        self.wait(lambda: self.status is not None and self.publisher.get_subscription_count(),
                  "recorder process up and matched")
        for k in range(steps):
            self.publisher.publish(c.encode_clock(k * KILL_STEP_NS))
        self.wait(lambda: self.count("/clock") == steps, f"{steps} clock messages recorded")

    def close(self):
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(timeout=TIMEOUT_S)
        self.process.stdout.close()
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def scenario_file(tmp_path):
    """A scenario of the recorder process: the default one with a field changed."""
    path = tmp_path / "kill_scenario.yaml"
    path.write_text(f"extends: {DEFAULT_SCENARIO}\nsimulation:\n  duration_s: 5.0\n")
    return path


@pytest.mark.serial                # recorder process
def test_killed_recorder_leaves_every_flushed_message(context, tmp_path, scenario_file):
    bag_dir = tmp_path / "killed"
    recorder = RecorderProcess(context, bag_dir, scenario_file)
    try:
        recorder.publish_clock(KILL_STEPS)
        # stamps 0 .. 2.99 s: the chunks [0,1) and [1,2) are closed and flushed
        recorder.wait(lambda: recorder.count("flushed_messages") >= 200, "two chunks flushed")
        reported_flushed = recorder.count("flushed_messages")
        recorder.process.send_signal(signal.SIGKILL)
        assert recorder.process.wait(timeout=TIMEOUT_S) == -signal.SIGKILL
    finally:
        recorder.close()
    assert not (bag_dir / "metadata.yaml").exists()         # never closed
    mcap_path = bag_dir / "killed_0.mcap"
    with open(mcap_path, "rb") as stream, pytest.raises(McapError):
        make_reader(stream).get_summary()                   # no footer: seeking readers fail
    _, channels, messages, attachments, _ = read_messages_tolerant(mcap_path)
    clock = [m for m in messages if channels[m.channel_id].topic == "/clock"]
    assert len(messages) >= reported_flushed
    assert len(clock) >= 200                                # every message before the last flush
    assert [c.decode_clock(m.data)
            for m in clock] == [k * KILL_STEP_NS for k in range(len(clock))]   # in order
    assert attachments[0].name == "kill_scenario.yaml"             # stored resolved
    assert yaml.safe_load(attachments[0].data) == load_scenario(scenario_file).to_dict()
    with Reader(recover(bag_dir)) as reader:                # made whole again for rosbags
        assert reader.message_count == len(messages)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.serial                # recorder process
def test_signal_closes_the_bag(context, tmp_path, scenario_file, signum):
    bag_dir = tmp_path / f"signal_{signum}"
    recorder = RecorderProcess(context, bag_dir, scenario_file)
    try:
        recorder.publish_clock(50)
        recorder.process.send_signal(signum)
        assert recorder.process.wait(timeout=TIMEOUT_S) == 0, recorder.process.stdout.read()
    finally:
        recorder.close()
    with Reader(bag_dir) as reader:
        counts = {conn.topic: conn.msgcount for conn in reader.connections}
    assert counts["/clock"] == 50
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == sum(counts.values())
