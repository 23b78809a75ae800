"""The CDR writer and reader (wires_msgs.cdr) against rclpy's serialization and themselves."""
import struct

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from wires_msgs.cdr import CdrError, CdrLayout, CdrReader, CdrWriter


def _joint_state(writer: CdrWriter, position, velocity) -> bytes:
    return (writer.string("base_link_frd").strings(["a", "bb", "ccc"])
            .double_sequence(position).double_sequence(velocity).double_sequence(()).data())


def test_writer_matches_rclpy_for_a_joint_state():
    """Same values and the same wire size as rclpy's message (rclpy reads our bytes)."""
    data = _joint_state(CdrWriter().time(7_000_000_123), (1.0, -2.5, 3.25), (0.5,))
    msg = deserialize_message(data, JointState)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 123)
    assert msg.header.frame_id == "base_link_frd" and list(msg.name) == ["a", "bb", "ccc"]
    assert list(msg.position) == [1.0, -2.5, 3.25] and list(msg.velocity) == [0.5]
    assert list(msg.effort) == []
    reader = CdrReader(serialize_message(msg))                  # and we read rclpy's bytes
    assert reader.time() == 7_000_000_123
    assert (reader.string(), reader.strings()) == ("base_link_frd", ["a", "bb", "ccc"])
    assert reader.double_sequence() == (1.0, -2.5, 3.25)
    assert reader.double_sequence() == (0.5,)


def test_format_reads_back_what_the_writer_wrote():
    writer = CdrWriter().time(3).string("xy").uint16(9).doubles((1.5, 2.5)).zeros(2).uint8(4)
    data = writer.data()
    values = struct.unpack_from(writer.format(), data, 4)
    assert values == (0, 3, 3, b"xy\x00", 9, 1.5, 2.5, 4)
    assert struct.calcsize(writer.format()) == len(data) - 4


def test_layout_writes_what_the_writer_writes_and_reads_only_its_own_layout():
    def joint_state(writer, position, velocity):
        return (writer.string("base_link_frd").strings(["a", "bb"]).uint32(len(position))
                .doubles(position).uint32(len(velocity)).doubles(velocity).uint32(0))

    layout = CdrLayout(lambda w: joint_state(w, (0.0, 0.0), (0.0,)))
    data = layout.pack(12_000_000_005, (1.5, -2.5, 4.0))          # the floats in wire order
    assert data == joint_state(CdrWriter().time(12_000_000_005), (1.5, -2.5), (4.0,)).data()
    assert layout.size == len(data) and layout.count == 3
    assert layout.unpack(data) == (12_000_000_005, (1.5, -2.5, 4.0))
    count = data.index(b"\x01\x00\x00\x00", 40)                  # the velocity count
    for foreign in (joint_state(CdrWriter().time(1), (1.5, -2.5, 3.0), ()).data(),  # sizes
                    data.replace(b"bb", b"bc"), b"\x00\x00" + data[2:],       # names, order
                    data[:count] + b"\x02" + data[count + 1:]):                 # a count
        assert layout.unpack(foreign) is None
    msg = deserialize_message(data, JointState)                   # rclpy reads the layout
    assert list(msg.position) == [1.5, -2.5] and list(msg.velocity) == [4.0]


def test_layout_reads_past_its_zero_runs():
    """A zero run (an unused covariance) is not compared: any bytes there read the same."""
    layout = CdrLayout(lambda w: w.string("map").doubles((0.0,) * 2).zeros(4).doubles((0.0,)))
    data = layout.pack(5, (1.0, 2.0, 3.0))
    assert data == CdrWriter().time(5).string("map").doubles((1.0, 2.0)).zeros(4).doubles(
        (3.0,)).data()
    start = data.index(struct.pack("<d", 2.0)) + 8
    noisy = data[:start] + bytes(range(1, 33)) + data[start + 32:]
    assert layout.unpack(noisy) == layout.unpack(data) == (5, (1.0, 2.0, 3.0))


def test_unpack_many_is_unpack_of_each_message_or_none():
    """N messages at once: the stamps and floats `unpack` gives each (zero runs skipped);
    one message of another size or another constant makes it None."""
    layout = CdrLayout(lambda w: w.string("map").doubles((0.0,) * 2).zeros(4).doubles((0.0,)))
    messages = [layout.pack(k * 10_000_000 + 2**31 * 10**9 // 7, (k * 0.5, -k, 1e300 / (k + 1)))
                for k in range(5)]
    stamps, floats = layout.unpack_many(messages)
    each = [layout.unpack(m) for m in messages]
    assert stamps.dtype == np.int64 and stamps.tolist() == [stamp for stamp, _ in each]
    assert floats.shape == (5, 3) and floats.tolist() == [list(f) for _, f in each]
    other = CdrLayout(lambda w: w.string("mop").doubles((0.0,) * 2).zeros(4).doubles((0.0,)))
    assert layout.unpack_many(messages + [other.pack(0, (1.0, 2.0, 3.0))]) is None
    assert layout.unpack_many(messages + [messages[0][:-1]]) is None
    assert layout.unpack_many([]) is None
    stamps, floats = CdrLayout(lambda w: None).unpack_many(                 # a clock: no floats
        [CdrWriter().time(3).data(), CdrWriter().time(4).data()])
    assert stamps.tolist() == [3, 4] and floats.shape == (2, 0)


@pytest.mark.parametrize("data, words", [
    (b"\x00\x01\x00", "encapsulation"),
    (b"\x01\x01\x00\x00" + bytes(8), "encapsulation"),
    (b"\x00\x01\x00\x00" + struct.pack("<iI", 1, 2) + struct.pack("<I", 50) + b"abc",
     "bad string"),
    (b"\x00\x01\x00\x00" + struct.pack("<iI", 1, 2) + struct.pack("<I", 10**6), "sequence"),
])
def test_malformed_bytes_raise_cdr_errors(data, words):
    with pytest.raises(CdrError, match=words):
        reader = CdrReader(data)
        reader.time()
        reader.string() if words == "bad string" else reader.double_sequence()


def test_reader_takes_only_bytes():
    with pytest.raises(CdrError, match="expected CDR bytes"):
        CdrReader("text")
