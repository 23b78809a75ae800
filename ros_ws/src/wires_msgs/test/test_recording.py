"""load_recording: the per-step topics unpacked by their fixed layouts, and the diagnostics read
by contract.diagnostics_of_cdr, give the same recording, bit for bit, as rosbags' own CDR
decoder of every message; a topic with one message outside its layout is decoded by rosbags
whole."""
import math

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from wires_msgs import contract as c
from wires_msgs import recording as recording_module
from wires_msgs.recorder import contract_bag
from wires_msgs.recording import load_recording

STEP_NS = 10_000_000
STEPS = 50


def _per_step(rng, k: int) -> dict:
    """One message of each per-step topic at step k, random values within the ranges."""
    stamp = k * STEP_NS
    half = 0.5 * rng.uniform(-math.pi, math.pi)
    return {
        "clock": c.encode_clock(stamp),
        "odometry": c.encode_odometry(c.OdometryData(
            stamp, rng.normal(size=3) * 1e4, np.array([math.cos(half), 0.0, math.sin(half), 0.0]),
            rng.normal(size=3) * 100, rng.normal(size=3))),
        "navsat": c.encode_navsat(c.NavSatData(stamp, *rng.uniform(-1, 1, 2), 1e4)),
        "accel": c.encode_accel(c.AccelData(stamp, rng.normal(size=3), rng.normal(size=3))),
        "wind": c.encode_wind(stamp, rng.normal(size=3)),
        "air_data": c.encode_named_values("air_data", stamp,
                                          [600.0, 0.1, 0.0, 1.9, 1.8e4, 0.09, 1.4e4, 0.0, 0.0]),
        "attitude_command": c.encode_named_values("attitude_command", stamp,
                                                  rng.uniform(-0.5, 0.5, 3)),
        "surface_command": c.encode_named_values("surface_command", stamp,
                                                 rng.uniform(-0.3, 0.3, 3)),
        "surface_state": c.encode_named_values("surface_state", stamp, rng.uniform(-0.3, 0.3, 3),
                                               rng.uniform(-1, 1, 3)),
    }


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """A contract bag of STEPS steps; one accel message serialized by rclpy in another frame."""
    bag_dir = tmp_path_factory.mktemp("recording") / "bag"
    writer = contract_bag(bag_dir, "seed: 1\n")
    rng = np.random.default_rng(11)
    for k in range(STEPS):
        for key, data in _per_step(rng, k).items():
            if key == "accel" and k == 7:
                msg = c.to_message("accel", data)
                msg.header.frame_id = "elsewhere"
                data = foreign = serialize_message(msg)
            writer.write(c.TOPICS[key].name, data, k * STEP_NS)
        if k % 10 == 0:
            writer.write(c.TOPICS["diagnostics_plant"].name,
                         c.encode_diagnostics(k * STEP_NS, "plant", "ok", "fine", {"k": k}),
                         k * STEP_NS)
    writer.write(c.TOPICS["plan"].name, c.encode_plan(c.PlanData(
        0, np.array([0, 10**9]), np.array([[0.0, 0.0, -1e4], [300.0, 1.0, -9.9e3]]))), 0)
    writer.close()
    return bag_dir, foreign


def test_layouts_read_the_same_recording_as_rosbags_decoder(bag):
    bag, _ = bag
    fast, decoded = load_recording(bag), load_recording(bag, layouts=False)
    assert set(fast.series) == set(decoded.series) == {
        "clock", "odometry", "navsat", "accel", "wind", "air_data", "attitude_command",
        "surface_command", "surface_state"}
    for key, series in decoded.series.items():
        other = fast.series[key]
        assert other.t.tobytes() == series.t.tobytes() and len(series) == STEPS, key
        assert list(other.columns) == list(series.columns), key
        for name, column in series.columns.items():
            assert other[name].dtype == column.dtype and other[name].shape == column.shape
            assert other[name].tobytes() == column.tobytes(), (key, name)
    assert fast.counts == decoded.counts
    assert fast.counts[c.TOPICS["odometry"].name] == STEPS
    assert fast.diagnostics == decoded.diagnostics and len(fast.diagnostics["plant"]) == 5
    assert len(fast.plans) == 1 and np.array_equal(fast.plans[0][2], decoded.plans[0][2])
    assert fast.attachments == decoded.attachments


def test_only_the_topic_outside_its_layout_goes_through_rosbags_decoder(bag, monkeypatch):
    bag, _ = bag
    decoded, deserialize = [], recording_module._TYPESTORE.deserialize_cdr
    monkeypatch.setattr(recording_module._TYPESTORE, "deserialize_cdr",
                        lambda raw, msgtype: decoded.append(msgtype) or deserialize(raw, msgtype))
    load_recording(bag)
    # (the diagnostics by contract.diagnostics_of_cdr, the plan by rosbags)
    assert sorted(set(decoded)) == ["geometry_msgs/msg/AccelStamped", "nav_msgs/msg/Path"]
    assert decoded.count("geometry_msgs/msg/AccelStamped") == STEPS


def test_diagnostics_reader_equals_rosbags_and_refuses_what_it_cannot_read():
    values = {"k": 3, "altitude_m": 1234.5678901234, "reason": "é ok", "": ""}
    data = c.encode_diagnostics(12 * STEP_NS + 7, "plant", "warn", "inputs", values)
    stamp, ((name, level, message, pairs),) = c.diagnostics_of_cdr(data)
    msg = recording_module._TYPESTORE.deserialize_cdr(data, c.TOPICS["diagnostics_plant"].type_name)
    status = msg.status[0]
    assert stamp == 12 * STEP_NS + 7 == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    assert (name, level, message) == (status.name, status.level, status.message)
    assert pairs == [(kv.key, kv.value) for kv in status.values]
    assert dict(pairs)["altitude_m"] == repr(1234.5678901234)
    assert c.diagnostics_of_cdr(data[:-3]) is None                   # truncated
    assert c.diagnostics_of_cdr(data + bytes(4)) is None               # bytes left over
    assert c.diagnostics_of_cdr(b"\x00\x00" + data[2:]) is None        # big-endian
    empty = c.encode_diagnostics(0, "plant", "ok", "", {})
    assert c.diagnostics_of_cdr(empty) == (0, [("wires/plant", 0, "", [])])


def test_a_topic_outside_its_layout_is_read_whole_by_rosbags(bag):
    bag, foreign = bag
    assert c.wires_of_cdr("accel", [foreign]) is None                # another frame id
    assert c.wires_of_cdr("odometry", [foreign]) is None             # another topic's layout
    accel = load_recording(bag).series["accel"]
    sent = c.to_message("accel", foreign).accel
    assert accel["specific_force_body"][7].tolist() == [sent.linear.x, sent.linear.y,
                                                        sent.linear.z]
    assert accel["angular_accel_body"][7].tolist() == [sent.angular.x, sent.angular.y,
                                                       sent.angular.z]
    assert accel.t[7] == 7 * STEP_NS * 1e-9


def test_builder_samples_become_the_topic_series_and_a_bad_message_is_refused_whole():
    builder = recording_module.RecordingBuilder()
    with pytest.raises(TypeError):                      # a refused first message keeps no topic
        builder.sample("accel", 0, (1.0, 2.0, "x", 4.0, 5.0))
    sent = [(k * STEP_NS, tuple(0.1 * k + j for j in range(6))) for k in range(5)]
    for stamp, floats in sent[:3]:
        builder.sample("accel", stamp, floats)
    with pytest.raises(ValueError, match="accel: 5 wire floats after messages of 6"):
        builder.sample("accel", 5 * STEP_NS, (1.0,) * 5)
    with pytest.raises(TypeError):
        builder.sample("accel", 5 * STEP_NS, (1.0, 2.0, "x", 4.0, 5.0, 6.0))
    with pytest.raises(OverflowError):
        builder.sample("accel", 5 * STEP_NS, (1.0, 10**400, 3.0, 4.0, 5.0, 6.0))
    with pytest.raises(OverflowError):                   # a bad stamp: its floats go too
        builder.sample("accel", 2**63, (1.0,) * 6)
    for _ in range(3):
        builder.sample("clock", 7, ())
    first = builder.build()
    for stamp, floats in sent[3:]:                      # building leaves the builder usable
        builder.sample("accel", stamp, floats)
    accel = builder.build().series["accel"]
    assert first.series["accel"].t.size == 3 and first.series["clock"].t.tolist() == [7 * 1e-9] * 3
    assert accel.t.tolist() == [stamp * 1e-9 for stamp, _ in sent]
    assert accel["specific_force_body"].tolist() == [list(f[:3]) for _, f in sent]
    assert accel["angular_accel_body"].tolist() == [list(f[3:]) for _, f in sent]
