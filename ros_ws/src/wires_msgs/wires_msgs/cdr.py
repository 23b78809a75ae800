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
import operator
import struct

import numpy as np

from wires_msgs.timebase import NS_PER_S

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
_HEADER_SIZE = 4
_STAMP_END = _HEADER_SIZE + 8           # every contract message starts with its stamp
_STAMP = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")
_PADS = tuple(bytes(n) for n in range(8))


class CdrError(ValueError):
    """Bytes that are not a CDR message of the expected type (truncated, bad counts)."""


class CdrWriter:
    """Appends fields to a little-endian CDR message; `data()` gives the bytes. `start` is the
    message so far (a head() of constant fields), else a new message; `format()` is the struct
    format of what this writer appended (pads as 'x'), for reading such a layout back; `runs`
    the (byte offset, length) of each float64 run and `zero_runs` those of each `zeros` call
    (CdrLayout)."""
    __slots__ = ("_buffer", "_format", "runs", "zero_runs")

    def __init__(self, start: bytes = ENCAPSULATION_LE):
        self._buffer = bytearray(start)
        self._format = []
        self.runs = []
        self.zero_runs = []

    def _align(self, size: int):
        pad = -(len(self._buffer) - _HEADER_SIZE) % size
        if pad:
            self._buffer += bytes(pad)
            self._format.append(f"{pad}x")

    def _append(self, fmt: str, *values):
        self._buffer += struct.pack("<" + fmt, *values)
        self._format.append(fmt)

    def time(self, stamp_ns: int) -> "CdrWriter":
        """builtin_interfaces/Time: int32 sec, uint32 nanosec."""
        self._align(4)
        self._append("iI", *divmod(int(stamp_ns), NS_PER_S))
        return self

    def string(self, text: str) -> "CdrWriter":
        return self.string_run((text,))

    def string_run(self, texts) -> "CdrWriter":
        """Strings one after another (each aligned: a sequence's elements, key/value pairs)."""
        formats, parts = self._format, []
        length = len(self._buffer) - _HEADER_SIZE
        for text in texts:          # (the parts joined once: a diagnostics message has ~70)
            encoded = text.encode("utf-8")
            pad = -length % 4
            if pad:
                parts.append(_PADS[pad])
                formats.append(f"{pad}x")
            size = len(encoded) + 1
            parts += (_UINT32.pack(size), encoded, b"\x00")
            formats.append(f"I{size}s")
            length += pad + 4 + size
        self._buffer += b"".join(parts)
        return self

    def strings(self, texts) -> "CdrWriter":
        """sequence<string>."""
        return self.uint32(len(texts)).string_run(texts)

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
            self.runs.append((len(self._buffer), len(values)))
            self._append(f"{len(values)}d", *values)
        return self

    def zeros(self, count: int) -> "CdrWriter":
        """`count` float64 zeros (an unused covariance)."""
        if count:
            self._align(8)
            self.zero_runs.append((len(self._buffer), count))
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


def _floats(_stamp_ns, floats):
    return floats


def _no_layout(_data):
    return None


class CdrLayout:
    """A message whose fields all have fixed places, as `write(writer)` writes them after the
    stamp: constant fields (frame ids, names, sequence counts, flags), zero runs (unused
    covariances) and float64 runs of fixed lengths; `count` floats in all, in wire order.

    `pack(stamp_ns, floats)` writes it with one struct call. `unpack(data)` gives (stamp_ns,
    floats) with one struct call after one comparison per stretch of constant bytes, or None
    when the bytes are not this layout (another size or byte order, other constant fields, or
    padding that is not zero as Fast CDR may leave it): the caller then parses them field by
    field. A zero run is not compared: no reader interprets it (a covariance is never read),
    so any bytes there decode to the same value."""
    __slots__ = ("_pack", "_read", "_checks", "_ends", "_constants", "_arrange", "_runs", "count",
                 "size")

    def __init__(self, write):
        writer = CdrWriter().time(0)
        write(writer)
        data = writer.data()
        self.size = len(data)
        self._runs = tuple(writer.runs)         # (byte offset, float count) of each float run
        spans = sorted([(offset, 8 * count, "d") for offset, count in writer.runs]
                       + [(offset, 8 * count, "x") for offset, count in writer.zero_runs])
        spans.append((self.size, 0, "x"))
        pack, read = ["<4siI"], ["<4xiI"]
        self._checks = [(0, data[:2])]          # the byte order (the reader ignores bytes 2-3)
        pieces = []                             # constant bytes, or the length of a float run
        position = _STAMP_END
        for offset, length, kind in spans:
            if offset > position:              # constant fields before this span
                constant = data[position:offset]
                self._checks.append((position, constant))
                pieces.append(constant)
                pack.append(f"{len(constant)}s")
                read.append(f"{len(constant)}x")
            if kind == "d":
                pieces.append(length // 8)
            if length:
                run = f"{length // 8}d" if kind == "d" else f"{length}x"
                pack.append(run)
                read.append(run)
            position = offset + length
        self.count = sum(n for n in pieces if isinstance(n, int))
        runs = [i for i, piece in enumerate(pieces) if isinstance(piece, int)] or [len(pieces)]
        first, last = runs[0], runs[-1]
        # constants only before and after the floats: their (head, tail) items, else None
        self._ends = None if any(isinstance(p, bytes) for p in pieces[first:last]) else (
            tuple(pieces[:first]), tuple(pieces[last + 1:]))
        # else: the struct's items picked from (header, sec, nanosec, *floats, *constants)
        self._constants = tuple(p for p in pieces if isinstance(p, bytes))
        order, next_float, next_constant = [0, 1, 2], 3, 3 + self.count
        for piece in pieces:
            if isinstance(piece, bytes):
                order.append(next_constant)
                next_constant += 1
            else:
                order.extend(range(next_float, next_float + piece))
                next_float += piece
        self._arrange = operator.itemgetter(*order)
        self._pack = struct.Struct("".join(pack)).pack
        self._read = struct.Struct("".join(read)).unpack_from

    def pack(self, stamp_ns: int, floats) -> bytes:
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        if self._ends is not None:
            head, tail = self._ends
            return self._pack(ENCAPSULATION_LE, sec, nanosec, *head, *floats, *tail)
        return self._pack(*self._arrange((ENCAPSULATION_LE, sec, nanosec, *floats,
                                          *self._constants)))

    def unpack(self, data):
        return self.decode(_floats, _no_layout, data)

    def unpack_many(self, messages):
        """(stamps_ns (N,) int64, floats (N, count) float64) of messages that are all in this
        layout (`unpack` of each, with numpy over the N messages at once), else None."""
        if not messages or set(map(type, messages)) != {bytes} or \
                set(map(len, messages)) != {self.size}:
            return None
        rows = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), self.size)
        for offset, constant in self._checks:
            if not (rows[:, offset:offset + len(constant)]
                    == np.frombuffer(constant, np.uint8)).all():
                return None
        stamp = np.ascontiguousarray(rows[:, _HEADER_SIZE:_STAMP_END]).view(np.dtype("<i4, <u4"))
        stamps_ns = stamp["f0"][:, 0].astype(np.int64) * NS_PER_S + stamp["f1"][:, 0]
        floats = [np.ascontiguousarray(rows[:, offset:offset + 8 * count]).view("<f8")
                  for offset, count in self._runs]
        return stamps_ns, (np.concatenate(floats, axis=1) if floats
                           else np.zeros((len(messages), 0)))

    def decode(self, value_of, otherwise, data) -> tuple:
        """(stamp_ns, value_of(stamp_ns, floats)) of bytes in this layout, else otherwise(data)
        (unpack and its use in one call: a subscriber's path, with the first two bound)."""
        if type(data) is not bytes or len(data) != self.size:
            return otherwise(data)
        for offset, constant in self._checks:
            if not data.startswith(constant, offset):
                return otherwise(data)
        values = self._read(data)
        stamp_ns = values[0] * NS_PER_S + values[1]
        return stamp_ns, value_of(stamp_ns, values[2:])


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


_STAMPS = (struct.Struct(">iI").unpack_from, _STAMP.unpack_from)     # by the byte-order bit


def stamp_from_cdr(data) -> int:
    """Stamp [ns] of a CDR message whose first field is a builtin_interfaces/Time
    (std_msgs/Header.stamp or rosgraph_msgs/Clock.clock): int32 sec, uint32 nanosec at byte 4."""
    if len(data) < 12:
        raise CdrError(f"data: {len(data)} bytes, a stamped CDR message has at least 12")
    sec, nanosec = _STAMPS[data[1] & 1](data, 4)
    return sec * NS_PER_S + nanosec


def stamps_from_cdr(messages) -> list:
    """stamp_from_cdr of each message (without a call per message: a batch's)."""
    if min(map(len, messages), default=12) < 12:
        raise CdrError("data: a stamped CDR message has at least 12 bytes")
    return [sec * NS_PER_S + nanosec for sec, nanosec in
            (_STAMPS[data[1] & 1](data, 4) for data in messages)]
