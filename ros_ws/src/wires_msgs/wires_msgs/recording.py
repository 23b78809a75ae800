"""Read a run's recording (rosbag2-style MCAP folder) into numpy arrays: `rosbags` reads the
bag, the per-step messages in their fixed layouts are unpacked by those layouts, the diagnostics
read by contract.diagnostics_of_cdr, every other message (and, with layouts=False, every
message) is decoded by rosbags, an independent reader of what the recorder wrote. Used by the
report, the summary and the along-flight linearization; it reads nothing but the recording.
"""
import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from wires_msgs.contract import DECODERS, TOPICS, diagnostics_of_cdr, wires_of_cdr
from wires_msgs.recorder import recover

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_KEY_OF_TOPIC = {topic.name: key for key, topic in TOPICS.items()}
_TYPE_OF_TOPIC = {topic.name: topic.type_name for topic in TOPICS.values()}


def _stamp_ns(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _vec(v) -> tuple:
    return (v.x, v.y, v.z)


@dataclass
class Series:
    """One topic as arrays: `t` [s] and named columns."""
    t: np.ndarray
    columns: dict

    def __getitem__(self, name):
        return self.columns[name]

    def __len__(self):
        return len(self.t)


@dataclass
class Recording:
    series: dict                       # topic key -> Series
    plans: list                        # [(stamp_s, times_s (N,), positions_ned (N, 3))]
    diagnostics: dict                  # node -> [(t_s, {key: text})]
    counts: dict                       # topic name -> message count
    complete: bool = True              # False: the recorder never closed (recovered copy read)
    metadata: dict = field(default_factory=dict)   # MCAP metadata records {name: {k: v}}
    attachments: dict = field(default_factory=dict)  # name -> bytes


def recorded_scenario(recording: Recording):
    """The scenario stored in the recording (the resolved text the run flew); fields that a
    newer schema added take the default scenario's values, so older recordings stay readable."""
    import yaml
    from wires_msgs.scenario import load_scenario, merge, scenario_from_dict
    name = recording.metadata.get("wires", {}).get("scenario_file")
    text = recording.attachments.get(name) if name else None
    if text is None:
        raise ValueError("recording holds no scenario attachment: cannot interpret it")
    data = load_scenario().to_dict()
    merge(data, yaml.safe_load(text.decode("utf-8")))
    return scenario_from_dict(data)


def _extract(key, msg):
    """(stamp_ns, {column: values}) of one decoded message."""
    if key == "clock":
        return msg.clock.sec * 1_000_000_000 + msg.clock.nanosec, {}
    if key == "odometry":
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        return _stamp_ns(msg.header), {
            "position_ned": _vec(p), "quaternion_wxyz": (o.w, o.x, o.y, o.z),
            "velocity_body": _vec(msg.twist.twist.linear),
            "rates_body": _vec(msg.twist.twist.angular)}
    if key == "navsat":
        return _stamp_ns(msg.header), {"latitude_deg": msg.latitude,
                                       "longitude_deg": msg.longitude, "height_m": msg.altitude}
    if key == "accel":
        return _stamp_ns(msg.header), {"specific_force_body": _vec(msg.accel.linear),
                                       "angular_accel_body": _vec(msg.accel.angular)}
    if key == "wind":
        return _stamp_ns(msg.header), {"wind_ned": _vec(msg.vector)}
    if TOPICS[key].names:
        columns = dict(zip(msg.name, msg.position))
        columns.update({f"{name}_rate": v for name, v in zip(msg.name, msg.velocity)})
        return _stamp_ns(msg.header), columns
    raise KeyError(key)


def readable_bag(run_dir: Path) -> tuple:
    """(bag folder to read, complete?): a recording that never closed is recovered first."""
    if (run_dir / "metadata.yaml").exists():
        return run_dir, True
    mcaps = list(run_dir.glob("*.mcap"))
    if not mcaps:
        raise FileNotFoundError(f"no recording (metadata.yaml or *.mcap) in {run_dir}")
    recovered = run_dir.with_name(run_dir.name + "_recovered")     # recover()'s target
    if (recovered / "metadata.yaml").exists() and \
            (recovered / "metadata.yaml").stat().st_mtime >= max(p.stat().st_mtime for p in mcaps):
        return recovered, False                  # recovered before (e.g. fly, then the report)
    return recover(run_dir), False


def _mcap_records(run_dir: Path):
    metadata, attachments = {}, {}
    for path in sorted(run_dir.glob("*.mcap")):
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            for record in reader.iter_metadata():
                metadata[record.name] = dict(record.metadata)
            for record in reader.iter_attachments():
                attachments[record.name] = bytes(record.data)
    return metadata, attachments


# Where `_extract`'s columns of each per-step topic sit in the topic's wire floats
# (wires_msgs.contract.wire: the float64 runs of its message in wire order): an index, or a list
# of them for a vector column. Named values: `name` at i, `name_rate` at len(names) + i.
_WIRE_COLUMNS = {
    "clock": {},
    "odometry": {"position_ned": [0, 1, 2], "quaternion_wxyz": [6, 3, 4, 5],
                 "velocity_body": [7, 8, 9], "rates_body": [10, 11, 12]},
    "navsat": {"latitude_deg": 0, "longitude_deg": 1, "height_m": 2},
    "accel": {"specific_force_body": [0, 1, 2], "angular_accel_body": [3, 4, 5]},
    "wind": {"wind_ned": [0, 1, 2]},
}


def _wire_columns(key: str, count: int) -> dict:
    """{column: index or indices} of a per-step topic whose wire floats number `count`."""
    names = TOPICS[key].names
    if not names:
        return _WIRE_COLUMNS[key]
    columns = {name: i for i, name in enumerate(names)}
    if count > len(names):
        columns.update({f"{name}_rate": len(names) + i for i, name in enumerate(names)})
    return columns


class RecordingBuilder:
    """A Recording assembled message by message: `recording_of_topics` fills one from a bag's
    or the taps' messages (a per-step topic at once, `samples_of`; other messages decoded), the
    bare loop (wires_bringup.bare) from the wire floats of the values it sends (`sample`: one
    append per message; the columns are cut out of them at `build`)."""

    def __init__(self):
        self.rows, self.plans, self.diagnostics, self.counts = {}, [], {}, {}
        self.samples = {}                  # topic key -> (stamps_ns, floats, count per message)
        self.arrays = {}                   # topic key -> (stamps_ns (N,), wire floats (N, count))

    def count(self, topic_name: str):
        self.counts[topic_name] = self.counts.get(topic_name, 0) + 1

    def message(self, key: str, stamp_ns: int, columns: dict):
        self.rows.setdefault(key, []).append((stamp_ns, columns))

    def sample(self, key: str, stamp_ns: int, floats):
        """A per-step message of topic `key` by its wire floats (counted too). Kept in flat
        machine arrays (no object per message for the collector to scan or `build` to convert);
        every message of a topic has the same float count."""
        entry = self.samples.get(key)
        if entry is None:
            entry = (array.array("q"), array.array("d"), len(floats))
        elif len(floats) != entry[2]:
            raise ValueError(f"{key}: {len(floats)} wire floats after messages of {entry[2]}")
        stamps, values, count = entry
        try:
            values.extend(floats)
            stamps.append(stamp_ns)
        except Exception:
            del values[len(stamps) * count:]        # no part of a refused message is kept
            raise
        if len(stamps) == 1:                        # a topic is kept from its first message
            self.samples[key] = entry

    def samples_of(self, key: str, stamps_ns, floats):
        """All the messages of per-step topic `key` at once: their stamps (N,) and wire floats
        (N, count), as arrays."""
        self.arrays[key] = (stamps_ns, floats)

    def plan(self, stamp_ns: int, times_ns, positions):
        self.plans.append((stamp_ns * 1e-9, np.asarray(times_ns) * 1e-9,
                           np.asarray(positions, dtype=float).reshape(-1, 3)))

    def diagnostic(self, node: str, stamp_ns: int, values: dict):
        """values: {key: text} plus "message" and "level" (as a DiagnosticStatus holds them)."""
        self.diagnostics.setdefault(node, []).append((stamp_ns * 1e-9, values))

    def _sample_arrays(self):
        """(key, stamps [ns] as floats (N,), wire floats (N, count)) of each per-step topic
        taken by sample or samples_of, one topic at a time."""
        for key, (stamps, floats, count) in self.samples.items():
            yield (key, np.frombuffer(stamps, dtype=np.int64).astype(float),
                   np.frombuffer(floats, dtype=float).reshape(len(stamps), count).copy())
        for key, (stamps, floats) in self.arrays.items():
            yield key, stamps.astype(float), floats

    def build(self, complete=True, metadata=None, attachments=None) -> Recording:
        series, counts = {}, dict(self.counts)
        for key, entries in self.rows.items():
            t = np.array([stamp for stamp, _ in entries], dtype=float) * 1e-9
            names = entries[0][1].keys()
            series[key] = Series(t, {name: np.array([c.get(name, np.nan) for _, c in entries],
                                                    dtype=float) for name in names})
        for key, stamps, floats in self._sample_arrays():
            series[key] = Series(stamps * 1e-9, {
                name: np.ascontiguousarray(floats[:, index])
                for name, index in _wire_columns(key, floats.shape[1]).items()})
            name = TOPICS[key].name
            counts[name] = counts.get(name, 0) + len(stamps)
        return Recording(series, self.plans, self.diagnostics, counts, complete,
                         metadata or {}, attachments or {})


def load_recording(run_dir, layouts: bool = True) -> Recording:
    """The recording of a run folder's bag. Its container (chunks, channels, order) is read by
    `rosbags`, its messages by `recording_of_topics`."""
    bag_dir, complete = readable_bag(Path(run_dir))
    topics = {}
    with Reader(bag_dir) as reader:
        for connection, _log_time, raw in reader.messages():
            entry = topics.get(connection.topic)
            if entry is None:
                entry = topics[connection.topic] = (connection.msgtype, [])
            entry[1].append(raw)
    recording = recording_of_topics(topics, layouts)
    recording.complete = complete
    recording.metadata, recording.attachments = _mcap_records(bag_dir)
    return recording


def recording_of_taps(taps) -> Recording:
    """The Recording of (topic name, CDR bytes) as the nodes hand them to the recorder in one
    process (WiresNode.tap), in the order sent."""
    topics = {}
    for name, data in taps:
        messages = topics.get(name)
        if messages is None:
            messages = topics[name] = []
        messages.append(data)
    return recording_of_topics({name: (_TYPE_OF_TOPIC[name], messages)
                                for name, messages in topics.items()})


def recording_of_topics(topics: dict, layouts: bool = True) -> Recording:
    """The Recording of {topic name: (ROS type name, [CDR bytes in recorded order])}: a bag's,
    or what the recorder would take in one process (wires_bringup.graph without a bag).

    A per-step topic whose messages all have their fixed layout (every message a WIRES node
    writes) is unpacked by that layout (wires_msgs.contract.wires_of_cdr), the same float64
    bytes at a fraction of the cost, and a diagnostics message read in one pass over its
    strings (contract.diagnostics_of_cdr); every other message, and with layouts=False all of
    them, is deserialized by rosbags' own CDR decoder, an independent reader of the bytes
    (test_recording holds the two equal)."""
    builder = RecordingBuilder()
    for topic, (msgtype, messages) in topics.items():
        key = _KEY_OF_TOPIC.get(topic)
        wires = wires_of_cdr(key, messages) if layouts and key in DECODERS else None
        if wires is not None:
            builder.samples_of(key, *wires)
            continue
        diagnostics = layouts and key is not None and key.startswith("diagnostics_")
        for data in messages:
            builder.count(topic)
            read = diagnostics_of_cdr(data) if diagnostics else None
            if read is not None:
                _diagnostic(builder, key, *read)
            elif key is not None:
                _decoded(builder, key, _TYPESTORE.deserialize_cdr(data, msgtype))
    return builder.build()


def _diagnostic(builder: RecordingBuilder, key: str, stamp_ns: int, statuses):
    """A diagnostics message of topic `key`: (name, level, message, [(key, value text)]) per
    status."""
    node = key.removeprefix("diagnostics_")
    for _name, level, message, pairs in statuses:
        values = dict(pairs)
        values["message"] = message
        values["level"] = int(level)
        builder.diagnostic(node, stamp_ns, values)


def _decoded(builder: RecordingBuilder, key: str, msg):
    """One rosbags-decoded message of contract topic `key` into the builder."""
    if key == "plan":
        builder.plan(_stamp_ns(msg.header), [_stamp_ns(p.header) for p in msg.poses],
                     [_vec(p.pose.position) for p in msg.poses])
    elif key.startswith("diagnostics_"):
        _diagnostic(builder, key, _stamp_ns(msg.header), [
            (status.name, status.level, status.message,
             [(kv.key, kv.value) for kv in status.values]) for status in msg.status])
    else:
        builder.message(key, *_extract(key, msg))
