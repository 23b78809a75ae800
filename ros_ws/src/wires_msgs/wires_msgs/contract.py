"""The topic contract: names, standard message types, QoS, frames, named-value lists, and the
conversions between each message and the core's numpy structures.

Every topic uses a standard ROS 2 message. "Named values" topics are sensor_msgs/JointState whose
`name[i]` labels `position[i]` (and `velocity[i]`); the names are part of the contract and are
stored in every message, so a recording explains itself. Angles in radians, SI units, stamps from
the simulation clock (integer nanoseconds, see timebase).

Every topic travels as CDR bytes (wires_msgs.cdr): the encoders return the serialized message,
which rclpy publishes as it is, and the nodes subscribe raw, so no ROS message object is built
on the hot path. `to_message(key, data)` gives the ROS message of CDR bytes (for tests and
tools). Decoders take CDR bytes or a message object, validate what they receive and raise
ContractError with the reason; a node counts the rejection, reports it in its diagnostics and
keeps its last good value. `deliver(key, value)` is the wire without the bytes: the value a
subscriber decodes from the message an encoder writes of `value` (the same checks and
conversions; the bare loop's wire). This module imports no rclpy (its serialization is loaded
only to turn message objects into bytes and back).
"""
from dataclasses import dataclass, field
import functools
import math
import operator
import struct

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, NavSatFix, NavSatStatus

from wires_msgs.cdr import CdrError, CdrLayout, CdrReader, CdrWriter, stamp_from_cdr
from wires_msgs.timebase import time_to_ns

MAP_FRAME = "map_ned"
BODY_FRAME = "base_link_frd"

AIR_DATA_NAMES = ("airspeed", "alpha", "beta", "mach", "dynamic_pressure", "density",
                  "altitude", "flight_path_angle", "course")
ATTITUDE_COMMAND_NAMES = ("alpha", "beta", "bank")
SURFACE_NAMES = ("elevon_left", "elevon_right", "rudder")

HALF_PI = 0.5 * math.pi
# Physical ranges a decoder accepts (inclusive) for named values; outside is a rejection.
AIR_DATA_RANGES = {
    "airspeed": (0.0, 3000.0), "alpha": (-HALF_PI, HALF_PI), "beta": (-HALF_PI, HALF_PI),
    "mach": (0.0, 10.0), "dynamic_pressure": (0.0, 2.0e6), "density": (0.0, 2.0),
    "altitude": (-1000.0, 200_000.0), "flight_path_angle": (-HALF_PI, HALF_PI),
    "course": (-2.0 * math.pi, 2.0 * math.pi),
}
ATTITUDE_COMMAND_RANGES = {"alpha": (-HALF_PI, HALF_PI), "beta": (-HALF_PI, HALF_PI),
                           "bank": (-math.pi, math.pi)}
SURFACE_RANGE = (-HALF_PI, HALF_PI)          # deflection [rad]
SURFACE_RATE_RANGE = (-100.0, 100.0)          # [rad/s]
QUATERNION_NORM_TOLERANCE = 1e-3


class ContractError(ValueError):
    """A message that breaks the contract (the reason is the text)."""


@dataclass(frozen=True)
class Topic:
    name: str
    msg_type: type
    frame_id: str
    description: str
    depth: int = 10
    names: tuple = ()

    @property
    def type_name(self) -> str:
        """ROS type name, e.g. 'nav_msgs/msg/Odometry'."""
        module = self.msg_type.__module__.split(".")[0]
        return f"{module}/msg/{self.msg_type.__name__}"


TOPICS = {
    "clock": Topic("/clock", Clock, "", "simulation time", depth=10),
    "odometry": Topic("/wires/plant/odometry", Odometry, MAP_FRAME,
                      "NED position [m]; orientation of body FRD in NED; twist: body-axis ground "
                      "velocity [m/s] and body rates P, Q, R [rad/s]; child frame base_link_frd"),
    "navsat": Topic("/wires/plant/navsat", NavSatFix, BODY_FRAME,
                    "WGS84 latitude, longitude [deg], ellipsoidal height [m]"),
    "accel": Topic("/wires/plant/accel", AccelStamped, BODY_FRAME,
                   "body specific force [m/s^2] (linear) and angular acceleration [rad/s^2]"),
    "air_data": Topic("/wires/plant/air_data", JointState, BODY_FRAME,
                      "air data in position[] (SI, rad)", names=AIR_DATA_NAMES),
    "wind": Topic("/wires/plant/wind", Vector3Stamped, MAP_FRAME,
                  "wind velocity NED [m/s] (steady + gust + turbulence)"),
    "attitude_command": Topic("/wires/guidance/attitude_command", JointState, BODY_FRAME,
                              "alpha, beta, bank commands [rad] after the command filter",
                              names=ATTITUDE_COMMAND_NAMES),
    "plan": Topic("/wires/guidance/plan", Path, MAP_FRAME,
                  "predicted glide of the current plan; pose stamps = predicted times", depth=5),
    "surface_command": Topic("/wires/control/surface_command", JointState, BODY_FRAME,
                             "commanded deflections [rad] after limits", names=SURFACE_NAMES),
    "surface_state": Topic("/wires/actuators/surface_state", JointState, BODY_FRAME,
                           "deflection (position) [rad] and rate (velocity) [rad/s]",
                           names=SURFACE_NAMES),
}
for _node in ("plant", "control", "actuators", "guidance", "recorder"):
    TOPICS[f"diagnostics_{_node}"] = Topic(
        f"/wires/{_node}/diagnostics", DiagnosticArray, "",
        f"{_node} node health: rejected and stale inputs, saturation, timing")


def qos_profile(topic: Topic):
    """Reliable, volatile, keep-last QoS of a contract topic (lockstep needs reliable)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=topic.depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


# ---------------------------------------------------------------- core structures

@dataclass
class OdometryData:
    stamp_ns: int
    position_ned: np.ndarray
    quaternion_wxyz: np.ndarray      # body FRD -> NED rotation (scalar first)
    velocity_body: np.ndarray        # ground velocity in body axes
    rates_body: np.ndarray           # P, Q, R


@dataclass
class NavSatData:
    stamp_ns: int
    latitude_rad: float
    longitude_rad: float
    height_m: float


@dataclass
class AccelData:
    stamp_ns: int
    specific_force_body: np.ndarray
    angular_accel_body: np.ndarray


@dataclass
class NamedValues:
    """A named-value message: values in the contract's name order."""
    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass
class PlanData:
    stamp_ns: int
    times_ns: np.ndarray
    positions_ned: np.ndarray        # (N, 3)


# ---------------------------------------------------------------- validation helpers

_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


def _finite(name: str, values) -> np.ndarray:
    """The values as an array; any NaN or inf (or an overflowing sum) is a rejection."""
    if not len(values):
        return _EMPTY
    if not math.isfinite(sum(values)):
        raise ContractError(f"{name}: non-finite value {[float(v) for v in values]}")
    return np.array(values, dtype=float)


# The frame ids after the stamp of each per-step message (header.frame_id, child_frame_id).
_FRAME_IDS = {"odometry": (MAP_FRAME, BODY_FRAME),
              **{key: (TOPICS[key].frame_id,) for key in ("navsat", "accel", "wind")}}
_NAMED_KEYS = ("air_data", "attitude_command", "surface_command", "surface_state")
_RATES = {"surface_state"}                     # named values that carry velocity[] too


def _named_layout(key: str) -> CdrLayout:
    topic = TOPICS[key]
    zeros = (0.0,) * len(topic.names)
    rates = zeros if key in _RATES else ()
    return CdrLayout(lambda w: w.string(topic.frame_id).strings(topic.names)
                     .uint32(len(zeros)).doubles(zeros).uint32(len(rates)).doubles(rates)
                     .uint32(0))


# The fixed layout of each per-step message as the encoders write it (wires_msgs.cdr.CdrLayout):
# one struct call writes it, and reads it back when a message has exactly this layout (every
# message of a WIRES node); other bytes are parsed field by field.
_LAYOUTS = {
    "clock": CdrLayout(lambda w: None),
    "odometry": CdrLayout(lambda w: w.string(MAP_FRAME).string(BODY_FRAME).doubles((0.0,) * 7)
                          .zeros(36).doubles((0.0,) * 6).zeros(36)),
    "navsat": CdrLayout(lambda w: w.string(BODY_FRAME).int8(NavSatStatus.STATUS_FIX)
                        .uint16(NavSatStatus.SERVICE_GPS).doubles((0.0,) * 3).zeros(9)
                        .uint8(NavSatFix.COVARIANCE_TYPE_UNKNOWN)),
    "accel": CdrLayout(lambda w: w.string(BODY_FRAME).doubles((0.0,) * 6)),
    "wind": CdrLayout(lambda w: w.string(MAP_FRAME).doubles((0.0,) * 3)),
    **{key: _named_layout(key) for key in _NAMED_KEYS},
}


def _layout_values(key: str, msg):
    """(stamp_ns, float64 runs) of CDR bytes in the topic's own layout, else None."""
    if isinstance(msg, bytes):
        return _LAYOUTS[key].unpack(msg)
    return None


def _frame_ids(key: str, reader: CdrReader) -> tuple:
    """The frame ids after the stamp, as sent."""
    return tuple(reader.string() for _ in _FRAME_IDS[key])


def _check_frame(msg_frame: str, expected: str, what: str):
    if msg_frame != expected:
        raise ContractError(f"{what}: frame_id '{msg_frame}' (expected '{expected}')")


def _check_ranges(bounds, values, what):
    for (name, low, high), value in zip(bounds, values):
        if not low <= value <= high:
            raise ContractError(f"{what}.{name} = {value:.6g} outside [{low:.6g}, {high:.6g}]")


def _vec3(v) -> tuple:
    return (v.x, v.y, v.z)


def _read(key: str, msg, read) -> tuple:
    """`read(reader)` over `msg` on topic `key`: CDR bytes (a raw subscription), or a message
    object of the topic's type (serialized first); malformed bytes are a ContractError."""
    if isinstance(msg, TOPICS[key].msg_type):
        from rclpy.serialization import serialize_message
        msg = serialize_message(msg)
    try:
        return read(CdrReader(msg))
    except CdrError as error:
        raise ContractError(f"{key}: {error}") from None


def _as_message(msg, msg_type):
    """A message object of `msg_type` (CDR bytes are deserialized)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        from rclpy.serialization import deserialize_message
        return deserialize_message(bytes(msg), msg_type)
    return msg


def to_message(key: str, data: bytes):
    """The ROS message object of CDR bytes published on contract topic `key`."""
    return _as_message(data, TOPICS[key].msg_type)


# ---------------------------------------------------------------- the per-step topics
#
# Each per-step value has its wire floats: the float64 runs of its topic's layout in wire order
# (`_WIRE[key](value)`, None when the value does not fit the layout), which the encoder packs
# and the decoder unpacks; `_FROM_WIRE[key](stamp_ns, floats)` is the value a subscriber holds
# of them. A decoder of bytes in the layout and `deliver` both take that one path, so the bare
# loop's values are the decoders' bit for bit. Its checks are one expression over the floats;
# when it fails, the general checks below (the `*_value` functions) raise the reason.


def _items(values):
    """A run of floats as a sequence (a numpy array's items as Python floats, in one call)."""
    return values.tolist() if type(values) is np.ndarray else values


def _stamp(key: str, value) -> int:
    """Stamp [ns] of a per-step value."""
    if key == "clock":
        return int(value)
    if key == "wind":
        return value[0]
    return value.stamp_ns


# ---------------------------------------------------------------- clock

def encode_clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    return _LAYOUTS["clock"].pack(int(stamp_ns), ())


def decode_clock(msg) -> int:
    fast = _layout_values("clock", msg)
    return fast[0] if fast else _read("clock", msg, CdrReader.time)


# ---------------------------------------------------------------- odometry

def _odometry_wire(data: OdometryData) -> tuple:
    """pose.pose (position, orientation x y z w), twist.twist (linear, angular)."""
    w, x, y, z = _items(data.quaternion_wxyz)
    return (*_items(data.position_ned), x, y, z, w, *_items(data.velocity_body),
            *_items(data.rates_body))


def encode_odometry(data: OdometryData) -> bytes:
    """nav_msgs/Odometry: pose.pose (position, orientation x y z w), twist.twist (linear,
    angular); covariances zero."""
    return _LAYOUTS["odometry"].pack(data.stamp_ns, _odometry_wire(data))


def decode_odometry(msg) -> OdometryData:
    fast = _layout_values("odometry", msg)
    if fast:
        return _odometry_from_wire(*fast)

    def read(r):
        head = (r.time(), *_frame_ids("odometry", r), r.doubles(7))
        r.doubles(36)                                   # pose covariance
        return (*head, r.doubles(6))

    stamp, frame, child, pose, twist = _read("odometry", msg, read)
    _check_frame(frame, MAP_FRAME, "odometry")
    _check_frame(child, BODY_FRAME, "odometry child")
    x, y, z, w = pose[3:7]
    return odometry_value(stamp, pose[0:3], (w, x, y, z), twist[0:3], twist[3:6])


def _odometry_from_wire(stamp_ns, floats) -> OdometryData:
    px, py, pz, x, y, z, w, u, v, vz, p, q, r = floats
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if (math.isfinite(w + x + y + z) and abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE
            and math.isfinite(px + py + pz) and math.isfinite(u + v + vz)
            and math.isfinite(p + q + r)):
        return OdometryData(stamp_ns, np.array((px, py, pz), float),
                            np.array((w / norm, x / norm, y / norm, z / norm), float),
                            np.array((u, v, vz), float), np.array((p, q, r), float))
    return odometry_value(stamp_ns, floats[0:3], (w, x, y, z), floats[7:10], floats[10:13])


def odometry_value(stamp_ns, position, quaternion_wxyz, velocity, rates) -> OdometryData:
    """The odometry a subscriber holds: every part finite, the quaternion of unit norm (within
    QUATERNION_NORM_TOLERANCE) and normalised."""
    quaternion = _finite("odometry.orientation", quaternion_wxyz)
    w, x, y, z = quaternion_wxyz
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ContractError(f"odometry.orientation: quaternion norm {norm:.6g} is not 1")
    return OdometryData(
        stamp_ns=stamp_ns,
        position_ned=_finite("odometry.position", position),
        quaternion_wxyz=quaternion / norm,
        velocity_body=_finite("odometry.twist.linear", velocity),
        rates_body=_finite("odometry.twist.angular", rates),
    )


# ---------------------------------------------------------------- navsat

def navsat_fields(data: NavSatData) -> tuple:
    """Latitude, longitude [deg] and height [m] as NavSatFix carries them."""
    return (math.degrees(data.latitude_rad), math.degrees(data.longitude_rad),
            float(data.height_m))


def encode_navsat(data: NavSatData) -> bytes:
    """sensor_msgs/NavSatFix: status FIX / GPS, latitude and longitude [deg], altitude [m],
    covariance unknown."""
    return _LAYOUTS["navsat"].pack(data.stamp_ns, navsat_fields(data))


def decode_navsat(msg) -> NavSatData:
    fast = _layout_values("navsat", msg)
    if fast:
        return _navsat_from_wire(*fast)
    stamp, (frame,), _status, _service, position = _read("navsat", msg, lambda r: (
        r.time(), _frame_ids("navsat", r), r.int8(), r.uint16(), r.doubles(3)))
    _check_frame(frame, BODY_FRAME, "navsat")
    return navsat_value(stamp, position)


def _navsat_from_wire(stamp_ns, floats) -> NavSatData:
    lat, lon, height = floats
    if math.isfinite(lat + lon + height) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0:
        return NavSatData(stamp_ns, math.radians(lat), math.radians(lon), float(height))
    return navsat_value(stamp_ns, floats)


def navsat_value(stamp_ns, position_deg) -> NavSatData:
    """The fix a subscriber holds from (latitude [deg], longitude [deg], height [m])."""
    lat, lon, height = _finite("navsat", position_deg)
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ContractError(f"navsat: latitude {lat} / longitude {lon} out of range")
    return NavSatData(stamp_ns, math.radians(lat), math.radians(lon), float(height))


# ---------------------------------------------------------------- accel

def _accel_wire(data: AccelData) -> tuple:
    return (*_items(data.specific_force_body), *_items(data.angular_accel_body))


def encode_accel(data: AccelData) -> bytes:
    """geometry_msgs/AccelStamped: accel.linear, accel.angular."""
    return _LAYOUTS["accel"].pack(data.stamp_ns, _accel_wire(data))


def decode_accel(msg) -> AccelData:
    fast = _layout_values("accel", msg)
    if fast:
        return _accel_from_wire(*fast)
    stamp, (frame,), values = _read("accel", msg, lambda r: (
        r.time(), _frame_ids("accel", r), r.doubles(6)))
    _check_frame(frame, BODY_FRAME, "accel")
    return accel_value(stamp, values[0:3], values[3:6])


def _accel_from_wire(stamp_ns, floats) -> AccelData:
    a, b, c, p, q, r = floats
    if math.isfinite(a + b + c) and math.isfinite(p + q + r):
        return AccelData(stamp_ns, np.array((a, b, c), float), np.array((p, q, r), float))
    return accel_value(stamp_ns, floats[0:3], floats[3:6])


def accel_value(stamp_ns, linear, angular) -> AccelData:
    return AccelData(stamp_ns, _finite("accel.linear", linear), _finite("accel.angular", angular))


# ---------------------------------------------------------------- wind

def _wind_wire(value) -> tuple | None:
    vector = tuple(_items(value[1]))
    return vector if len(vector) == 3 else None


def encode_wind(stamp_ns: int, wind_ned) -> bytes:
    """geometry_msgs/Vector3Stamped."""
    vector = _wind_wire((stamp_ns, wind_ned))
    if vector is not None:
        return _LAYOUTS["wind"].pack(stamp_ns, vector)
    return CdrWriter().time(stamp_ns).string(MAP_FRAME).doubles(tuple(wind_ned)).data()


def decode_wind(msg) -> tuple:
    """(stamp_ns, wind NED array)."""
    fast = _layout_values("wind", msg)
    if fast:
        return _wind_from_wire(*fast)
    stamp, (frame,), vector = _read("wind", msg, lambda r: (
        r.time(), _frame_ids("wind", r), r.doubles(3)))
    _check_frame(frame, MAP_FRAME, "wind")
    return wind_value(stamp, vector)


def _wind_from_wire(stamp_ns, floats) -> tuple:
    if math.isfinite(sum(floats)):
        return stamp_ns, np.array(floats, float)
    return wind_value(stamp_ns, floats)


def wind_value(stamp_ns, vector) -> tuple:
    return stamp_ns, _finite("wind", vector)


# ---------------------------------------------------------------- named values

def named_wire(topic_key: str, position, velocity=()) -> tuple | None:
    """The wire floats of named values (position[], then velocity[] for surface_state), or None
    when their counts do not fit the topic (the encoder then writes them field by field)."""
    position = _items(position)
    velocity = () if velocity is None else _items(velocity)
    count = len(TOPICS[topic_key].names)
    if len(position) == count and len(velocity) == (count if topic_key in _RATES else 0):
        return (*position, *velocity)
    return None


def encode_named_values(topic_key: str, stamp_ns: int, position, velocity=None) -> bytes:
    """sensor_msgs/JointState: the contract's names, position[] (and velocity[]), no effort."""
    floats = named_wire(topic_key, position, velocity)
    if floats is not None:
        return _LAYOUTS[topic_key].pack(stamp_ns, floats)
    topic = TOPICS[topic_key]
    velocity = () if velocity is None else tuple(velocity)
    return (CdrWriter().time(stamp_ns).string(topic.frame_id).strings(topic.names)
            .double_sequence(tuple(position)).double_sequence(velocity).double_sequence(())
            .data())


# (name, low, high) of each value of a named-values topic, in contract order
_BOUNDS = {key: tuple((name, *ranges[name]) for name in TOPICS[key].names) for key, ranges in {
    "air_data": AIR_DATA_RANGES,
    "attitude_command": ATTITUDE_COMMAND_RANGES,
    "surface_command": dict.fromkeys(SURFACE_NAMES, SURFACE_RANGE),
    "surface_state": dict.fromkeys(SURFACE_NAMES, SURFACE_RANGE),
}.items()}


def decode_named_values(topic_key: str, msg) -> NamedValues:
    """Check names, frame, finiteness and ranges; values come back in contract order."""
    fast = _layout_values(topic_key, msg)
    if fast:
        return _FROM_WIRE[topic_key](*fast)
    topic = TOPICS[topic_key]
    stamp, frame, names, position, velocity = _read(topic_key, msg, lambda r: (
        r.time(), r.string(), tuple(r.strings()), r.double_sequence(), r.double_sequence()))
    _check_frame(frame, topic.frame_id, topic_key)
    if tuple(names) != topic.names:
        raise ContractError(f"{topic_key}: names {list(names)} (expected {list(topic.names)})")
    return named_value(topic_key, stamp, position, velocity)


def _named_from_wire(topic_key: str):
    """The `(stamp_ns, floats) -> NamedValues` of a named-values topic: every value within its
    range (which a NaN or an inf never is), the rates of surface_state within
    SURFACE_RATE_RANGE."""
    bounds = _BOUNDS[topic_key]
    count = len(bounds)
    rates = count if topic_key in _RATES else 0
    low = tuple(b[1] for b in bounds) + (SURFACE_RATE_RANGE[0],) * rates
    high = tuple(b[2] for b in bounds) + (SURFACE_RATE_RANGE[1],) * rates

    def from_wire(stamp_ns, floats) -> NamedValues:
        if all(map(operator.le, low, floats)) and all(map(operator.le, floats, high)):
            if rates:
                return NamedValues(stamp_ns, np.array(floats[:count], float),
                                   np.array(floats[count:], float))
            return NamedValues(stamp_ns, np.array(floats, float), _EMPTY)
        return named_value(topic_key, stamp_ns, floats[:count], floats[count:])
    return from_wire


def named_value(topic_key: str, stamp_ns, position, velocity=()) -> NamedValues:
    """The named values a subscriber holds: finite, one per name, in range."""
    bounds = _BOUNDS[topic_key]
    array = _finite(f"{topic_key}.position", position)
    if len(array) != len(bounds) or array.ndim != 1:
        raise ContractError(f"{topic_key}: {array.size} positions for {len(bounds)} names")
    _check_ranges(bounds, position, topic_key)
    rates = _finite(f"{topic_key}.velocity", velocity)
    if topic_key in _RATES:
        if rates.shape != array.shape:
            raise ContractError(f"surface_state: {rates.size} rates for {array.size} surfaces")
        low, high = SURFACE_RATE_RANGE
        if not all(low <= rate <= high for rate in velocity):
            raise ContractError(f"surface_state: rate {rates.tolist()} outside [{low}, {high}]")
    return NamedValues(stamp_ns, array, rates)


# ---------------------------------------------------------------- plan

def encode_plan(data: PlanData) -> bytes:
    """nav_msgs/Path: one PoseStamped per predicted point (stamp = predicted time, identity
    orientation)."""
    writer = CdrWriter().time(data.stamp_ns).string(MAP_FRAME).uint32(len(data.times_ns))
    for t_ns, position in zip(data.times_ns, data.positions_ned):
        writer.time(int(t_ns)).string(MAP_FRAME).doubles((*map(float, position), 0.0, 0.0, 0.0, 1.0))
    return writer.data()


def decode_plan(msg) -> PlanData:
    msg = _as_message(msg, Path)
    _check_frame(msg.header.frame_id, MAP_FRAME, "plan")
    times = np.array([time_to_ns(p.header.stamp) for p in msg.poses], dtype=np.int64)
    positions = _finite("plan.poses", [x for p in msg.poses for x in _vec3(p.pose.position)])
    return PlanData(time_to_ns(msg.header.stamp), times, positions.reshape(-1, 3))


# ---------------------------------------------------------------- diagnostics

def _level(constant) -> int:
    return int.from_bytes(constant, "little") if isinstance(constant, bytes) else int(constant)


_UINT32_AT = struct.Struct("<I").unpack_from
LEVELS = {"ok": _level(DiagnosticStatus.OK), "warn": _level(DiagnosticStatus.WARN),
          "error": _level(DiagnosticStatus.ERROR), "stale": _level(DiagnosticStatus.STALE)}


def encode_diagnostics(stamp_ns: int, node_name: str, level: str, message: str,
                       values: dict) -> bytes:
    """diagnostic_msgs/DiagnosticArray of one status for a node; `values` become key/value
    pairs (numbers as text)."""
    writer = (CdrWriter().time(stamp_ns).string("").uint32(1).uint8(LEVELS[level])
              .string(f"wires/{node_name}").string(message).string("wires_sim")
              .uint32(len(values)))
    return writer.string_run([text for key, value in values.items()
                              for text in (str(key), format_value(value))]).data()


def format_value(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def diagnostics_of_cdr(data):
    """(stamp_ns, [(name, level, message, [(key, value), ...]) per status]) of the CDR bytes of
    a little-endian diagnostic_msgs/DiagnosticArray, field by field as encode_diagnostics writes
    them (a recording's reader: one pass over the strings), else None (another byte order,
    truncated or bad bytes)."""
    if type(data) is not bytes or not data.startswith(b"\x00\x01"):
        return None
    unpack, end = _UINT32_AT, len(data)
    position = 12                                        # encapsulation, stamp

    def text():
        nonlocal position
        position += -(position - 4) % 4
        size, = unpack(data, position)
        start, position = position + 4, position + 4 + size
        if size == 0 or position > end or data[position - 1] != 0:
            raise ValueError("bad string")
        return data[start:position - 1].decode()

    def count():
        nonlocal position
        position += -(position - 4) % 4
        position += 4
        return unpack(data, position - 4)[0]

    try:
        stamp_ns = stamp_from_cdr(data)
        text()                                           # frame_id
        statuses = []
        for _ in range(count()):
            level = data[position]
            position += 1
            name, message = text(), text()
            text()                                       # hardware_id
            statuses.append((name, level, message,
                             [(text(), text()) for _ in range(count())]))
    except (ValueError, IndexError, struct.error):
        return None
    return (stamp_ns, statuses) if position == end else None


def decode_diagnostics(msg) -> dict:
    """{status name: {"level": int, "message": str, key: value-text, ...}} of a DiagnosticArray
    (object or CDR bytes)."""
    msg = _as_message(msg, DiagnosticArray)
    result = {}
    for status in msg.status:
        entry = {"level": _level(status.level), "message": status.message}
        entry.update({kv.key: kv.value for kv in status.values})
        result[status.name] = entry
    return result


# ---------------------------------------------------------------- the wire without the bytes

# The wire floats of each per-step value (None: it does not fit the topic's layout)
_WIRE = {"clock": lambda value: (), "odometry": _odometry_wire, "navsat": navsat_fields,
         "accel": _accel_wire, "wind": _wind_wire,
         **{key: (lambda value, key=key: named_wire(key, value.position, value.velocity))
            for key in _NAMED_KEYS}}
# The value a subscriber holds of a per-step topic's wire floats (raises ContractError)
_FROM_WIRE = {"clock": lambda stamp_ns, floats: stamp_ns, "odometry": _odometry_from_wire,
              "navsat": _navsat_from_wire, "accel": _accel_from_wire, "wind": _wind_from_wire,
              **{key: _named_from_wire(key) for key in _NAMED_KEYS}}


def wire(key: str, value):
    """(stamp_ns, wire floats) of a per-step topic's value: what `encode` packs, `deliver`
    checks and a recording's columns hold (wires_msgs.recording); None when the value does not
    fit the topic's fixed layout."""
    floats = _WIRE[key](value)
    if floats is None or len(floats) != _LAYOUTS[key].count:
        return None
    return _stamp(key, value), floats


def encode_wire(key: str, stamp_ns: int, floats) -> bytes:
    """The CDR message of a per-step topic's wire floats (`wire`)."""
    return _LAYOUTS[key].pack(stamp_ns, floats)


def wires_of_cdr(key: str, messages):
    """(stamps_ns (N,) int64, wire floats (N, count)) of a per-step topic's CDR messages when
    every one has the topic's fixed layout (as the encoders write them; constant fields
    compared), else None: `encode_wire` inverted, without checks of the values (a recording's
    reader)."""
    return _LAYOUTS[key].unpack_many(messages)


def from_wire(key: str, stamp_ns: int, floats):
    """What a subscriber of `key` decodes from the message of these wire floats (raises
    ContractError with the decoder's reason)."""
    return _FROM_WIRE[key](stamp_ns, floats)


def wire_receiver(key: str):
    """`from_wire` of one topic: the function (stamp_ns, floats) -> the value a subscriber
    holds (for a per-step caller)."""
    return _FROM_WIRE[key]


def encode(key: str, value) -> bytes:
    """The CDR message of a per-step topic's value: OdometryData (odometry), NavSatData
    (navsat), AccelData (accel), (stamp, wind NED) (wind), NamedValues (named values) or the
    stamp (clock)."""
    if key in _NAMED_KEYS:
        return encode_named_values(key, value.stamp_ns, value.position, value.velocity)
    if key == "wind":
        return encode_wind(*value)
    return _ENCODERS[key](value)


def deliver(key: str, value):
    """What a subscriber of `key` decodes from the message `encode(key, value)` writes: the
    same checks and conversions (raises the same ContractError), without the bytes."""
    if key not in _WIRE:
        raise KeyError(f"deliver: {key!r} is not a per-step topic")
    values = wire(key, value)
    if values is not None:
        return _FROM_WIRE[key](*values)
    if key in _NAMED_KEYS:                     # a value that does not fit the layout
        return named_value(key, value.stamp_ns, value.position, value.velocity)
    if key == "odometry":
        return odometry_value(value.stamp_ns, value.position_ned, value.quaternion_wxyz,
                              value.velocity_body, value.rates_body)
    if key == "accel":
        return accel_value(value.stamp_ns, value.specific_force_body, value.angular_accel_body)
    return wind_value(*value)


_ENCODERS = {"odometry": encode_odometry, "navsat": encode_navsat, "accel": encode_accel,
             "clock": encode_clock}


def _named_decoder(key: str):
    def decode(msg) -> NamedValues:
        return decode_named_values(key, msg)
    decode.__name__ = f"decode_{key}"
    return decode


def _stamped_decoder(key: str, decode):
    """`msg -> (stamp_ns, value)` of `decode` on topic `key`: bytes in the topic's layout by one
    unpack and the wire floats' path (what `decode` takes for them), other messages by `decode`."""
    def otherwise(msg) -> tuple:
        value = decode(msg)
        return _stamp(key, value), value
    return functools.partial(_LAYOUTS[key].decode, _FROM_WIRE[key], otherwise)


# The decoder of each per-step topic (one object per topic: a node's subscription names it, so
# that one process can decode a message once for all its subscribers); `decode.stamped(msg)`
# gives (stamp_ns, value), the receive path of the nodes.
DECODERS = {"clock": decode_clock, "odometry": decode_odometry, "navsat": decode_navsat,
            "accel": decode_accel, "wind": decode_wind,
            **{key: _named_decoder(key) for key in _NAMED_KEYS}}
for _key, _decode in DECODERS.items():
    _decode.stamped = _stamped_decoder(_key, _decode)
