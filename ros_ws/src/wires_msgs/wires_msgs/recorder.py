"""rosbag2-style MCAP recording of serialized (CDR) messages, without rclpy.

A bag is a directory holding `metadata.yaml` and one `<name>_0.mcap` written with the MCAP `ros2`
profile, as rosbag2 (Jazzy, metadata version 9) writes it: one `ros2msg` schema per type holding
the full message definition (dependencies appended after `=====...` / `MSG: pkg/Type` lines),
`cdr` channels with `offered_qos_profiles` and `topic_type_hash` metadata, zstd (or lz4)
compressed chunks with message indexes and a summary section. The scenario text is an
attachment and the software version a metadata record, both written at open so they survive a
crash. The file itself is written by McapFile (~4 us per message, against ~25 us through the
mcap package's Writer): its own chunk builder on the mcap package's record classes.

Crash safety (chunk/flush policy): a chunk is closed and the file flushed to the OS when a
message arrives whose stamp is `chunk_duration_ns` (default 1 s of simulation time) past the
chunk's first stamp, or when the chunk holds `chunk_bytes` (default 1 MiB) of payload. A killed
writer therefore leaves every message of the closed chunks readable by a streaming MCAP reader
(`read_messages_tolerant`); `recover()` rewrites such a file into a complete bag.
"""
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from io import BytesIO
import json
import os
from pathlib import Path
import re
import struct
import sys
import zlib

import lz4.frame
import yaml
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import (Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd,
                          Footer, Header, Message, Metadata, MetadataIndex, Schema,
                          Statistics, SummaryOffset)
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC as MCAP_MAGIC

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9                      # rosbag2 Jazzy metadata.yaml version
MSG_SEPARATOR = "=" * 80 + "\n"
PRIMITIVE_TYPES = frozenset((
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring", "time", "duration"))
# A field line's type (rosbag2 message_definition_cache's MSG_FIELD_TYPE_REGEX).
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_INFINITE = {"sec": 9223372036, "nsec": 854775807}   # RMW_DURATION_INFINITE as rosbag2 stores it
COMPRESSIONS = {"zstd": zstandard.compress, "lz4": lz4.frame.compress, "none": bytes}


# ---------------------------------------------------------------- message definitions

def _share_prefixes() -> list:
    """Install prefixes holding share/<pkg>/msg: AMENT_PREFIX_PATH, then this interpreter's."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return prefixes + [Path(sys.prefix)]


def _interface_file(type_name: str, suffix: str) -> Path:
    package, _, name = _split_type(type_name)
    for prefix in _share_prefixes():
        path = prefix / "share" / package / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    raise ValueError(f"type_name: no installed share/{package}/msg/{name}{suffix} for "
                     f"'{type_name}' (searched AMENT_PREFIX_PATH and {sys.prefix})")


def _split_type(type_name: str) -> tuple:
    """'pkg/msg/Type' or 'pkg/Type' -> (pkg, 'msg', Type)."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], "msg", parts[2]
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    raise ValueError(f"type_name '{type_name}': expected 'package/msg/Type'")


def _dependencies(text: str, package: str) -> list:
    """Non-primitive field types of a .msg text as 'pkg/Type', sorted (as rosbag2's std::set)."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def message_definition(type_name: str) -> str:
    """Full `ros2msg` definition text of a type as rosbag2 writes it in the MCAP schema.

    The root .msg text, then each dependency not yet written, depth first, as
    '\\n' + '=' * 80 + '\\nMSG: pkg/Type\\n' + its .msg text.
    """
    seen = set()

    def append(package: str, name: str) -> str:
        text = _interface_file(f"{package}/{name}", ".msg").read_text()
        for dependency in _dependencies(text, package):
            if dependency not in seen:
                seen.add(dependency)
                dep_package, _, dep_name = _split_type(dependency)
                text += f"\n{MSG_SEPARATOR}MSG: {dependency}\n" + append(dep_package, dep_name)
        return text

    package, _, name = _split_type(type_name)
    return append(package, name)


def type_hash(type_name: str) -> str:
    """RIHS01 type-description hash of an installed type (from share/<pkg>/msg/<Type>.json)."""
    package, _, name = _split_type(type_name)
    full_name = f"{package}/msg/{name}"
    description = json.loads(_interface_file(type_name, ".json").read_text())
    for entry in description["type_hashes"]:
        if entry["type_name"] == full_name:
            return entry["hash_string"]
    raise ValueError(f"type_name: no hash for '{full_name}' in its .json description")


# ---------------------------------------------------------------- QoS, stamps, version

def qos_profiles(depth: int, reliability: str = "reliable", durability: str = "volatile",
                 history: str = "keep_last") -> list:
    """Offered QoS as rosbag2 v9 stores it (list of one profile, policy names in lower case)."""
    if depth < 0:
        raise ValueError(f"depth must be >= 0, got {depth}")
    return [{"history": history, "depth": int(depth), "reliability": reliability,
             "durability": durability, "deadline": dict(_INFINITE),
             "lifespan": dict(_INFINITE), "liveliness": "automatic",
             "liveliness_lease_duration": dict(_INFINITE),
             "avoid_ros_namespace_conventions": False}]


def _yaml_text(data) -> str:
    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False).strip()


def software_version() -> str:
    """Versions of the installed wires_* distributions and the git commit of the source tree."""
    versions = []
    for dist in importlib_metadata.distributions():
        name = (dist.metadata["Name"] or "").replace("_", "-")
        if name.startswith("wires-"):
            versions.append(f"{name} {dist.version}")
    commit = _git_commit(Path(__file__).resolve())
    return ", ".join(sorted(versions) + ([f"git {commit}"] if commit else []))


def _git_commit(start: Path) -> str:
    """HEAD commit of the first enclosing git work tree ('' when none); reads .git directly."""
    for folder in start.parents:
        git = folder / ".git"
        if not (git / "HEAD").is_file():
            continue
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref: "):
            return head
        ref = head[5:]
        if (git / ref).is_file():
            return (git / ref).read_text().strip()
        packed = git / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                if line.endswith(" " + ref):
                    return line.split()[0]
        return ""
    return ""


# ---------------------------------------------------------------- MCAP file

# Message record: opcode u8, record length u64, channel id u16, sequence u32, log and publish
# time u64 (MCAP spec), then the payload.
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_FIXED = _MESSAGE_HEAD.size - 9
_MESSAGE_OPCODE = int(Opcode.MESSAGE)


def _message_index(channel_id: int, entries) -> bytes:
    """A MessageIndex record (MCAP spec: opcode, record length, channel id, then the byte length
    and the (log time, offset) pairs) in one struct call (as the mcap package writes it)."""
    count = len(entries)
    return struct.pack(f"<BQHI{2 * count}Q", Opcode.MESSAGE_INDEX, 6 + 16 * count, channel_id,
                       16 * count, *(value for entry in entries for value in entry))


def _serialized(record) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


class McapFile:
    """Chunked, indexed MCAP file with a fast message path: a message is appended to the open
    chunk with one struct.pack (the mcap package's Writer spends ~25 us per message); every
    other record is serialized by the mcap package's record classes. Schemas, channels,
    attachments and metadata go into the data section outside chunks, so a truncated file
    still declares its channels before any chunk."""

    def __init__(self, path, compression: str, profile: str, library: str):
        self._compress = COMPRESSIONS[compression]
        self._compression = "" if compression == "none" else compression
        self._stream = open(path, "wb")
        self._stream.write(MCAP_MAGIC)
        self._schemas, self._channels = [], []
        self._chunk_indexes, self._attachment_indexes, self._metadata_indexes = [], [], []
        self._channel_counts = {}
        self._start = self._end = None
        self._chunk = bytearray()
        self._chunk_index = {}
        self._chunk_start = self._chunk_end = 0
        self._write(Header(profile=profile, library=library))

    def _write(self, record) -> tuple:
        """(offset, length) of a record written to the data section."""
        data = _serialized(record)
        offset = self._stream.tell()
        self._stream.write(data)
        return offset, len(data)

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._write(schema)
        self._schemas.append(schema)
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, schema_id=schema_id,
                          message_encoding=message_encoding, metadata=metadata)
        self._write(channel)
        self._channels.append(channel)
        self._channel_counts[channel.id] = 0
        return channel.id

    def add_attachment(self, name: str, media_type: str, data: bytes):
        offset, length = self._write(Attachment(create_time=0, log_time=0, name=name,
                                                media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=offset, length=length, create_time=0, log_time=0, data_size=len(data),
            name=name, media_type=media_type))

    def add_metadata(self, name: str, metadata: dict):
        offset, length = self._write(Metadata(name=name, metadata=metadata))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def add_message(self, channel_id: int, time_ns: int, data: bytes):
        """Append a message (log_time = publish_time = time_ns; sequence: the channel's
        messages before it, modulo 2**32) to the open chunk."""
        self.add_messages(((channel_id, time_ns, data),))

    def add_messages(self, messages):
        """add_message of each (channel_id, time_ns, data), in order (one loop for a batch)."""
        chunk, indexes, counts = self._chunk, self._chunk_index, self._channel_counts
        if not messages:
            return
        if not chunk:
            self._chunk_start = self._chunk_end = messages[0][1]
        start, end, pack = self._chunk_start, self._chunk_end, _MESSAGE_HEAD.pack
        for channel_id, time_ns, data in messages:
            if time_ns > end:
                end = time_ns
            elif time_ns < start:
                start = time_ns
            index = indexes.get(channel_id)
            if index is None:
                index = indexes[channel_id] = []
            index.append((time_ns, len(chunk)))
            sequence = counts[channel_id]
            counts[channel_id] = sequence + 1
            chunk += pack(_MESSAGE_OPCODE, _MESSAGE_FIXED + len(data), channel_id,
                          sequence & 0xFFFFFFFF, time_ns, time_ns)
            chunk += data
        self._chunk_start, self._chunk_end = start, end

    def channel_count(self, channel_id: int) -> int:
        """Messages of a channel so far."""
        return self._channel_counts[channel_id]

    def time_range(self) -> tuple:
        """(first, last) message time [ns] so far, (None, None) before any message."""
        start, end = self._start, self._end
        if self._chunk:
            start = self._chunk_start if start is None else min(start, self._chunk_start)
            end = self._chunk_end if end is None else max(end, self._chunk_end)
        return start, end

    def close_chunk(self):
        """Write the open chunk (compressed) and its message indexes; flush to the OS."""
        if self._chunk:
            records = bytes(self._chunk)
            compressed = self._compress(records)
            start, end = self._chunk_start, self._chunk_end
            offset, length = self._write(Chunk(
                compression=self._compression, data=compressed, message_start_time=start,
                message_end_time=end, uncompressed_crc=zlib.crc32(records),
                uncompressed_size=len(records)))
            index_start = self._stream.tell()
            index_data, index_offsets = bytearray(), {}
            for channel_id, entries in self._chunk_index.items():
                index_offsets[channel_id] = index_start + len(index_data)
                index_data += _message_index(channel_id, entries)
            self._stream.write(index_data)
            self._chunk_indexes.append(ChunkIndex(
                message_start_time=start, message_end_time=end, chunk_start_offset=offset,
                chunk_length=length, message_index_offsets=index_offsets,
                message_index_length=len(index_data), compression=self._compression,
                compressed_size=len(compressed), uncompressed_size=len(records)))
            self._start = start if self._start is None else min(self._start, start)
            self._end = end if self._end is None else max(self._end, end)
            self._chunk = bytearray()
            self._chunk_index = {}
        self._stream.flush()

    def finish(self):
        """Close the chunk, write data end, the summary (repeated schemas and channels,
        statistics, chunk/attachment/metadata indexes, summary offsets), footer and magic."""
        self.close_chunk()
        self._write(DataEnd(data_section_crc=0))
        summary_start = self._stream.tell()
        statistics = Statistics(
            message_count=sum(self._channel_counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=len(self._attachment_indexes),
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self._start or 0, message_end_time=self._end or 0,
            channel_message_counts=dict(self._channel_counts))
        groups = [(Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                  (Opcode.STATISTICS, [statistics]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
                  (Opcode.ATTACHMENT_INDEX, self._attachment_indexes),
                  (Opcode.METADATA_INDEX, self._metadata_indexes)]
        summary, offsets = bytearray(), []
        for opcode, records in groups:
            group = b"".join(_serialized(record) for record in records)
            if group:
                offsets.append(SummaryOffset(group_opcode=opcode,
                                             group_start=summary_start + len(summary),
                                             group_length=len(group)))
                summary += group
        summary_offset_start = summary_start + len(summary)
        summary += b"".join(_serialized(offset) for offset in offsets)
        # the footer CRC covers the summary and the footer up to the CRC field (MCAP spec)
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start)
        self._stream.write(summary)
        self._stream.write(_serialized(Footer(
            summary_start=summary_start, summary_offset_start=summary_offset_start,
            summary_crc=zlib.crc32(footer_head, zlib.crc32(summary)))))
        self._stream.write(MCAP_MAGIC)
        self._stream.close()


# ---------------------------------------------------------------- writer

@dataclass(frozen=True)
class TopicSpec:
    """A recorded topic: name, ROS type ('pkg/msg/Type') and the offered QoS depth."""
    name: str
    type_name: str
    depth: int = 10


class BagWriter:
    """Write serialized CDR messages into a rosbag2-style MCAP bag directory.

    `topics`: TopicSpec sequence, all registered at open. `write(topic, data, stamp_ns)` records
    one message with log_time = publish_time = stamp_ns (simulation time). `close()` writes the
    summary, the rosbag2 metadata record and metadata.yaml; use as a context manager.
    """

    def __init__(self, bag_dir, topics, scenario_text: str = "",
                 scenario_name: str = "scenario.yaml", version: str = None,
                 chunk_duration_ns: int = 1_000_000_000, chunk_bytes: int = 1 << 20,
                 compression: str = "zstd"):
        if chunk_duration_ns <= 0:
            raise ValueError(f"chunk_duration_ns must be > 0, got {chunk_duration_ns}")
        if chunk_bytes <= 0:
            raise ValueError(f"chunk_bytes must be > 0, got {chunk_bytes}")
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression '{compression}' not in {sorted(COMPRESSIONS)}")
        self.bag_dir = Path(bag_dir)
        if self.bag_dir.exists() and any(self.bag_dir.iterdir()):
            raise ValueError(f"bag_dir '{self.bag_dir}' exists and is not empty")
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.bag_dir / f"{self.bag_dir.name}_0.mcap"
        self.chunk_duration_ns = int(chunk_duration_ns)
        self.chunk_bytes = int(chunk_bytes)
        self.version = software_version() if version is None else version
        self.scenario_name = scenario_name
        self._topics = {}
        self._channel = {}
        self.flushed_count = 0            # messages in closed chunks (on disk after a kill)
        self.chunk_count = 0
        self._chunk_start_ns = None
        self._chunk_payload = 0
        self._chunk_messages = 0
        self._closed = False
        self._file = McapFile(self.mcap_path, compression, profile="ros2",
                              library=f"wires_msgs.recorder ({self.version})")
        self._write_provenance(scenario_text)
        schema_ids = {}
        for topic in topics:
            self._add_topic(topic, schema_ids)
        self._file.close_chunk()

    def _write_provenance(self, scenario_text: str):
        self._file.add_metadata("wires", {"software_version": self.version,
                                          "scenario_file": self.scenario_name,
                                          "ros_distro": ROS_DISTRO})
        self._file.add_attachment(self.scenario_name, "application/yaml",
                                  scenario_text.encode("utf-8"))

    def _add_topic(self, topic: TopicSpec, schema_ids: dict):
        if topic.name in self._topics:
            raise ValueError(f"topics: '{topic.name}' listed twice")
        if topic.type_name not in schema_ids:
            schema_ids[topic.type_name] = self._file.add_schema(
                name=topic.type_name, encoding="ros2msg",
                data=message_definition(topic.type_name).encode("utf-8"))
        entry = {"name": topic.name, "type": topic.type_name, "serialization_format": "cdr",
                 "offered_qos_profiles": qos_profiles(topic.depth),
                 "type_description_hash": type_hash(topic.type_name)}
        self._channel[topic.name] = self._file.add_channel(
            topic=topic.name, message_encoding="cdr", schema_id=schema_ids[topic.type_name],
            metadata={"offered_qos_profiles": _yaml_text(entry["offered_qos_profiles"]),
                      "topic_type_hash": entry["type_description_hash"]})
        self._topics[topic.name] = entry

    @property
    def message_counts(self) -> dict:
        """{topic: messages written}."""
        return {name: self._file.channel_count(channel) for name, channel in self._channel.items()}

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    @property
    def start_ns(self):
        """Stamp of the earliest message written (None before any)."""
        return self._file.time_range()[0]

    @property
    def end_ns(self):
        """Stamp of the latest message written (None before any)."""
        return self._file.time_range()[1]

    def write(self, topic: str, data: bytes, stamp_ns: int):
        """Record one serialized message of a registered topic at simulation time stamp_ns."""
        self.write_many(((topic, data, stamp_ns),))

    def write_many(self, messages):
        """`write` of each (topic, data, stamp_ns), in order; when one cannot be written, the
        ValueError comes before any of them is."""
        channel = self._channel
        entries = [(channel.get(topic), stamp_ns, data) for topic, data, stamp_ns in messages]
        for i, (channel_id, stamp_ns, _) in enumerate(entries):
            if channel_id is None or stamp_ns < 0 or self._closed:
                self._refuse(messages[i][0], stamp_ns)
        first = 0                          # entries[first:] not yet in the file
        for i, (_, stamp_ns, data) in enumerate(entries):
            if not self._chunk_messages:
                self._chunk_start_ns = stamp_ns
            elif (stamp_ns - self._chunk_start_ns >= self.chunk_duration_ns
                  or self._chunk_payload >= self.chunk_bytes):
                self._file.add_messages(entries[first:i])
                first = i
                self.flush()
                self._chunk_start_ns = stamp_ns
            self._chunk_payload += len(data)
            self._chunk_messages += 1
        self._file.add_messages(entries[first:])

    def _refuse(self, topic: str, stamp_ns: int):
        """Raise why a message cannot be written."""
        if self._closed:
            raise ValueError(f"write({topic!r}): the bag '{self.bag_dir}' is closed")
        if topic not in self._channel:
            raise ValueError(f"topic '{topic}' is not registered (known: {sorted(self._channel)})")
        raise ValueError(f"stamp_ns must be >= 0, got {stamp_ns}")

    def flush(self):
        """Close the open chunk (if it holds messages) and hand the file to the OS."""
        if self._closed:
            return
        if self._chunk_messages:
            self.chunk_count += 1
        self._file.close_chunk()
        self.flushed_count += self._chunk_messages
        self._chunk_messages = 0
        self._chunk_payload = 0

    def metadata(self) -> dict:
        """The rosbag2 metadata (version 9) of what has been written so far."""
        first, last = self._file.time_range()
        start = first or 0
        duration = (last - start) if last is not None else 0
        counts = self.message_counts
        count = sum(counts.values())
        return {"rosbag2_bagfile_information": {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": entry, "message_count": counts[name]}
                for name, entry in self._topics.items()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.mcap_path.name],
            "files": [{"path": self.mcap_path.name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": {"software_version": self.version,
                            "scenario_file": self.scenario_name},
            "ros_distro": ROS_DISTRO,
        }}

    def close(self):
        """Finish the MCAP file (summary, rosbag2 metadata record) and write metadata.yaml."""
        if self._closed:
            return
        self.flush()
        info = self.metadata()
        # the MCAP copy holds the inner mapping, as rosbag2's update_metadata writes it
        self._file.add_metadata("rosbag2", {"serialized_metadata": _yaml_text(
            info["rosbag2_bagfile_information"])})
        self._file.finish()
        self._closed = True
        (self.bag_dir / "metadata.yaml").write_text(_yaml_text(info) + "\n")

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def contract_bag(bag_dir, scenario_text: str = "", scenario_name: str = "scenario.yaml",
                 chunk_duration_ns: int = 1_000_000_000, **options) -> BagWriter:
    """A BagWriter of every contract topic (wires_msgs.contract.TOPICS), the recorder's bag;
    options: chunk_bytes, compression (a scenario's `recording` section)."""
    from wires_msgs.contract import TOPICS
    return BagWriter(bag_dir, [TopicSpec(t.name, t.type_name, t.depth) for t in TOPICS.values()],
                     scenario_text=scenario_text, scenario_name=scenario_name,
                     chunk_duration_ns=chunk_duration_ns, **options)


def scenario_bag(bag_dir, scenario, chunk_duration_ns: int = 1_000_000_000) -> BagWriter:
    """The contract bag of a run of `scenario`: the resolved scenario stored, the scenario's
    recording.compression and recording.chunk_size_bytes."""
    from wires_msgs.scenario import scenario_text
    return contract_bag(bag_dir, scenario_text(scenario), Path(str(scenario.source)).name,
                        chunk_duration_ns, compression=scenario.recording.compression,
                        chunk_bytes=scenario.recording.chunk_size_bytes)


def stamped_records(messages) -> tuple:
    """BagWriter.write_many's (topic, data, stamp_ns) of (topic name, CDR bytes) messages, each
    at the stamp its CDR holds (one batch)."""
    from wires_msgs.cdr import stamps_from_cdr
    names, data = zip(*messages) if messages else ((), ())
    return tuple(zip(names, data, stamps_from_cdr(data)))


def bag_of_sent(bag_dir, scenario, messages):
    """Write the contract bag of a run of `scenario` from the messages it sent, (topic name,
    CDR bytes) in the order sent, each at its own stamp: what the recorder writes of them, once
    the flight is over (a graph run in one process without a recorder keeps them)."""
    records = stamped_records(messages)          # a bad message is refused before the bag opens
    with scenario_bag(bag_dir, scenario) as writer:
        writer.write_many(records)


# ---------------------------------------------------------------- reading a killed recording

def read_messages_tolerant(mcap_path):
    """(schemas, channels, messages, attachments, metadata) of an MCAP file read front to back,
    ignoring a truncated end (a writer killed before its summary, or inside a record).

    schemas/channels: dicts by id; messages: list of mcap Message in file order.
    """
    data = Path(mcap_path).read_bytes()
    if data[:len(MCAP_MAGIC)] != MCAP_MAGIC:
        raise ValueError(f"mcap_path '{mcap_path}': not an MCAP file")
    schemas, channels, messages, attachments, metadata = {}, {}, [], [], []
    stream = BytesIO(data[:_complete_records_end(data)])
    try:
        for record in StreamReader(stream, validate_crcs=True).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Attachment):
                attachments.append(record)
            elif isinstance(record, Metadata):
                metadata.append(record)
    except EndOfFile:                     # no footer: the file ends after its last full record
        pass
    return schemas, channels, messages, attachments, metadata


def _complete_records_end(data: bytes) -> int:
    """Offset after the last top-level record that is wholly in `data` (opcode u8, length u64)."""
    offset = len(MCAP_MAGIC)
    while offset + 9 <= len(data):
        end = offset + 9 + struct.unpack_from("<Q", data, offset + 1)[0]
        if end > len(data):
            break
        offset = end
    return offset


def recover(bag_dir, mcap_name: str = None) -> Path:
    """Rebuild a complete bag from a killed recording (like `ros2 bag reindex`): every message
    readable from `bag_dir`'s .mcap is rewritten into `<bag_dir>_recovered`; returns that path."""
    bag_dir = Path(bag_dir)
    source = bag_dir / (mcap_name or f"{bag_dir.name}_0.mcap")
    schemas, channels, messages, attachments, records = read_messages_tolerant(source)
    provenance = next((r.metadata for r in records if r.name == "wires"), {})
    scenario = next((a for a in attachments if a.media_type == "application/yaml"), None)
    topics = []
    for channel in channels.values():
        qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "")) or [{}]
        topics.append(TopicSpec(channel.topic, schemas[channel.schema_id].name,
                                int(qos[0].get("depth", 10))))
    target = bag_dir.with_name(bag_dir.name + "_recovered")
    with BagWriter(target, topics, scenario_text=scenario.data.decode() if scenario else "",
                   scenario_name=scenario.name if scenario else "scenario.yaml",
                   version=provenance.get("software_version", "")) as writer:
        for message in messages:
            writer.write(channels[message.channel_id].topic, message.data, message.log_time)
    return target

