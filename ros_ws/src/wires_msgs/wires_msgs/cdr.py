"""CDR, the wire form of every ROS 2 message (OMG XCDR1 as rmw_fastrtps writes it), for the
contract's per-step messages: written and read with `struct`, so a node publishes and takes
serialized bytes and never builds the nested ROS message objects (about 100 us per odometry
message each way between processes here). The bytes are those rmw_fastrtps puts on the wire for
the same message, except the padding, which Fast CDR leaves uninitialised and this writer
zeroes (test_contract reads them back with rosbags, whose reader checks the exact size, and
decodes rclpy's serialization of the same message).

Layout: a 4-byte encapsulation header (0x0001 little-endian, 0x0000 big-endian), then the
fields in declaration order, each aligned to its own size counted from the end of the header;
strings are uint32 length (with the NUL), the bytes and a NUL; sequences are a uint32 count
and the elements (an empty sequence has no padding after its count).
"""
import struct

from wires_msgs.timebase import NS_PER_S

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
_HEADER_SIZE = 4
_STAMP_END = _HEADER_SIZE + 8           # every contract message starts with its stamp
_STAMP = struct.Struct("<iI")


class CdrError(ValueError):
    """Bytes that are not a CDR message of the expected type (truncated, bad counts)."""


class CdrWriter:
    """Appends fields to a little-endian CDR message; `data()` gives the bytes. `start` is the
    message so far (a head() of constant fields), else a new message; `format()` is the struct
    format of what this writer appended (pads as 'x'), for reading such a layout back; `runs`
    the (item index, length, byte offset) of each float64 run (CdrLayout)."""
    __slots__ = ("_buffer", "_format", "_items", "runs")

    def __init__(self, start: bytes = ENCAPSULATION_LE):
        self._buffer = bytearray(start)
        self._format = []
        self._items = 0
        self.runs = []

    def _align(self, size: int):
        pad = -(len(self._buffer) - _HEADER_SIZE) % size
        if pad:
            self._buffer += bytes(pad)
            self._format.append(f"{pad}x")

    def _append(self, fmt: str, *values):
        self._buffer += struct.pack("<" + fmt, *values)
        self._format.append(fmt)
        self._items += len(values)

    def time(self, stamp_ns: int) -> "CdrWriter":
        """builtin_interfaces/Time: int32 sec, uint32 nanosec."""
        self._align(4)
        self._append("iI", *divmod(int(stamp_ns), NS_PER_S))
        return self

    def string(self, text: str) -> "CdrWriter":
        encoded = text.encode("utf-8") + b"\x00"
        self._align(4)
        self._append(f"I{len(encoded)}s", len(encoded), encoded)
        return self

    def strings(self, texts) -> "CdrWriter":
        """sequence<string>."""
        self.uint32(len(texts))
        for text in texts:
            self.string(text)
        return self

    def uint32(self, value: int) -> "CdrWriter":
        self._align(4)
        self._append("I", value)
        return self

    def uint16(self, value: int) -> "CdrWriter":
        self._align(2)
        self._append("H", value)
        return self

    def int8(self, value: int) -> "CdrWriter":
        self._append("b", value)
        return self

    def uint8(self, value: int) -> "CdrWriter":
        self._append("B", value)
        return self

    def doubles(self, values) -> "CdrWriter":
        """A fixed run of float64 (fields or an array)."""
        if len(values):
            self._align(8)
            self.runs.append((self._items, len(values), len(self._buffer)))
            self._append(f"{len(values)}d", *values)
        return self

    def zeros(self, count: int) -> "CdrWriter":
        """`count` float64 zeros (an unused covariance)."""
        if count:
            self._align(8)
            self._append(f"{8 * count}x")
        return self

    def double_sequence(self, values) -> "CdrWriter":
        """sequence<float64>."""
        self.uint32(len(values))
        return self.doubles(values)

    def data(self) -> bytes:
        return bytes(self._buffer)

    def format(self) -> str:
        return "<" + "".join(self._format)


class CdrLayout:
    """A message whose fields all have fixed places, as `write(writer)` writes them after the
    stamp: constant fields (frame ids, names, sequence counts, flags, zero covariances) and
    float64 runs of fixed lengths. `pack(stamp_ns, runs)` writes it with one struct call (runs:
    one sequence of floats per `doubles` call, in order); `unpack(data)` gives (stamp_ns, runs as
    tuples) after one comparison per constant stretch of bytes, or None when the bytes are not
    this layout (another size or byte order, other constant fields, or padding that is not zero
    as Fast CDR may leave it): the caller then parses them field by field."""
    __slots__ = ("_struct", "_items", "_slices", "_runs", "_constants", "size")

    def __init__(self, write):
        writer = CdrWriter().time(0)
        write(writer)
        data = writer.data()
        self._struct = struct.Struct(writer.format())
        self.size = len(data)
        self._items = list(self._struct.unpack_from(data, _HEADER_SIZE))
        self._slices = [slice(item, item + count) for item, count, _ in writer.runs]
        self._runs = [(struct.Struct(f"<{count}d"), offset) for _, count, offset in writer.runs]
        edges = [_STAMP_END] + [edge for _, count, offset in writer.runs
                                for edge in (offset, offset + 8 * count)] + [len(data)]
        self._constants = [(start, end, data[start:end])
                           for start, end in zip(edges[::2], edges[1::2]) if end > start]

    def pack(self, stamp_ns: int, runs) -> bytes:
        items = self._items.copy()
        items[0], items[1] = divmod(stamp_ns, NS_PER_S)
        for part, values in zip(self._slices, runs):
            items[part] = values
        return ENCAPSULATION_LE + self._struct.pack(*items)

    def unpack(self, data):
        if len(data) != self.size or data[:_HEADER_SIZE] != ENCAPSULATION_LE:
            return None
        for start, end, constant in self._constants:
            if data[start:end] != constant:
                return None
        sec, nanosec = _STAMP.unpack_from(data, _HEADER_SIZE)
        return sec * NS_PER_S + nanosec, tuple(run.unpack_from(data, offset)
                                                for run, offset in self._runs)


class CdrReader:
    """Reads fields in order from a CDR message (either byte order); raises CdrError."""
    __slots__ = ("_data", "_offset", "_endian")

    def __init__(self, data):
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise CdrError(f"expected CDR bytes, got {type(data).__name__}")
        if len(data) < _HEADER_SIZE or data[0] != 0 or data[1] > 1:
            raise CdrError("not a CDR message (encapsulation header)")
        self._data = bytes(data)
        self._offset = _HEADER_SIZE
        self._endian = "<" if data[1] == 1 else ">"

    def _take(self, fmt: str, size: int, align: int) -> tuple:
        self._offset += -(self._offset - _HEADER_SIZE) % align
        try:
            values = struct.unpack_from(self._endian + fmt, self._data, self._offset)
        except struct.error:
            raise CdrError(f"truncated: {len(self._data)} bytes") from None
        self._offset += size
        return values

    def time(self) -> int:
        """builtin_interfaces/Time as integer nanoseconds."""
        sec, nanosec = self._take("iI", 8, 4)
        return sec * NS_PER_S + nanosec

    def uint32(self) -> int:
        return self._take("I", 4, 4)[0]

    def uint16(self) -> int:
        return self._take("H", 2, 2)[0]

    def int8(self) -> int:
        return self._take("b", 1, 1)[0]

    def string(self) -> str:
        size = self.uint32()
        start, end = self._offset, self._offset + size
        if size == 0 or end > len(self._data) or self._data[end - 1] != 0:
            raise CdrError(f"bad string of length {size}")
        self._offset = end
        try:
            return self._data[start:end - 1].decode("utf-8")
        except UnicodeDecodeError as error:
            raise CdrError(f"string not UTF-8: {error}") from None

    def strings(self) -> list:
        count = self._count(5)
        return [self.string() for _ in range(count)]

    def doubles(self, count: int) -> tuple:
        if count == 0:
            return ()
        return self._take(f"{count}d", 8 * count, 8)

    def double_sequence(self) -> tuple:
        return self.doubles(self._count(8))

    def _count(self, element_size: int) -> int:
        """A sequence count that fits in the bytes left (elements at least element_size)."""
        count = self.uint32()
        if count * element_size > len(self._data) - self._offset:
            raise CdrError(f"sequence of {count} elements in {len(self._data)} bytes")
        return count


def stamp_from_cdr(data) -> int:
    """Stamp [ns] of a CDR message whose first field is a builtin_interfaces/Time
    (std_msgs/Header.stamp or rosgraph_msgs/Clock.clock): int32 sec, uint32 nanosec at byte 4."""
    if len(data) < 12:
        raise CdrError(f"data: {len(data)} bytes, a stamped CDR message has at least 12")
    endian = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(endian + "iI", data, 4)
    return sec * NS_PER_S + nanosec
