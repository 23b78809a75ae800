"""The topic contract: names, standard message types, QoS, frames, named-value lists, and the
conversions between each message and the core's numpy structures.

Every topic uses a standard ROS 2 message. "Named values" topics are sensor_msgs/JointState whose
`name[i]` labels `position[i]` (and `velocity[i]`); the names are part of the contract and are
stored in every message, so a recording explains itself. Angles in radians, SI units, stamps from
the simulation clock (integer nanoseconds, see timebase).

Encoders fill `msg` in place when given one (a node re-uses one message per topic: building
ROS message objects costs more than filling them) and return it.
Decoders validate what they receive and raise ContractError with the reason; a node counts the
rejection, reports it in its diagnostics and keeps its last good value.
"""
from dataclasses import dataclass, field
import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, NavSatFix, NavSatStatus

from wires_msgs.timebase import NS_PER_S, ns_to_time, time_to_ns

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

def _finite(name: str, values) -> np.ndarray:
    array = np.array(values, dtype=float)
    if not math.isfinite(array.sum()):          # any NaN or inf makes the sum non-finite
        raise ContractError(f"{name}: non-finite value {array.tolist()}")
    return array


def _check_frame(msg_frame: str, expected: str, what: str):
    if msg_frame != expected:
        raise ContractError(f"{what}: frame_id '{msg_frame}' (expected '{expected}')")


def _check_ranges(names, values, ranges, what):
    for name, value in zip(names, values):
        low, high = ranges[name]
        if not low <= value <= high:
            raise ContractError(f"{what}.{name} = {value:.6g} outside [{low:.6g}, {high:.6g}]")


def _set_stamp(header, stamp_ns: int):
    """Stamp a header in place (no Time object per message)."""
    header.stamp.sec, header.stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)


def _vec3(v) -> tuple:
    return (v.x, v.y, v.z)


def _set_vec3(target, values):
    target.x, target.y, target.z = (float(x) for x in values)


# ---------------------------------------------------------------- clock

def encode_clock(stamp_ns: int, msg=None) -> Clock:
    msg = msg if msg is not None else Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(int(stamp_ns), NS_PER_S)
    return msg


def decode_clock(msg: Clock) -> int:
    return time_to_ns(msg.clock)


# ---------------------------------------------------------------- odometry

def encode_odometry(data: OdometryData, msg=None) -> Odometry:
    msg = msg if msg is not None else Odometry()
    _set_stamp(msg.header, data.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    msg.child_frame_id = BODY_FRAME
    _set_vec3(msg.pose.pose.position, data.position_ned)
    w, x, y, z = (float(v) for v in data.quaternion_wxyz)
    o = msg.pose.pose.orientation
    o.w, o.x, o.y, o.z = w, x, y, z
    _set_vec3(msg.twist.twist.linear, data.velocity_body)
    _set_vec3(msg.twist.twist.angular, data.rates_body)
    return msg


def decode_odometry(msg: Odometry) -> OdometryData:
    _check_frame(msg.header.frame_id, MAP_FRAME, "odometry")
    _check_frame(msg.child_frame_id, BODY_FRAME, "odometry child")
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    quaternion = _finite("odometry.orientation", (o.w, o.x, o.y, o.z))
    norm = math.sqrt(o.w * o.w + o.x * o.x + o.y * o.y + o.z * o.z)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ContractError(f"odometry.orientation: quaternion norm {norm:.6g} is not 1")
    return OdometryData(
        stamp_ns=time_to_ns(msg.header.stamp),
        position_ned=_finite("odometry.position", (p.x, p.y, p.z)),
        quaternion_wxyz=quaternion / norm,
        velocity_body=_finite("odometry.twist.linear", _vec3(msg.twist.twist.linear)),
        rates_body=_finite("odometry.twist.angular", _vec3(msg.twist.twist.angular)),
    )


# ---------------------------------------------------------------- navsat

def encode_navsat(data: NavSatData, msg=None) -> NavSatFix:
    msg = msg if msg is not None else NavSatFix()
    _set_stamp(msg.header, data.stamp_ns)
    msg.header.frame_id = BODY_FRAME
    msg.status.status = NavSatStatus.STATUS_FIX
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude = math.degrees(data.latitude_rad)
    msg.longitude = math.degrees(data.longitude_rad)
    msg.altitude = float(data.height_m)
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return msg


def decode_navsat(msg: NavSatFix) -> NavSatData:
    _check_frame(msg.header.frame_id, BODY_FRAME, "navsat")
    lat, lon, height = _finite("navsat", (msg.latitude, msg.longitude, msg.altitude))
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ContractError(f"navsat: latitude {lat} / longitude {lon} out of range")
    return NavSatData(time_to_ns(msg.header.stamp), math.radians(lat), math.radians(lon),
                      float(height))


# ---------------------------------------------------------------- accel

def encode_accel(data: AccelData, msg=None) -> AccelStamped:
    msg = msg if msg is not None else AccelStamped()
    _set_stamp(msg.header, data.stamp_ns)
    msg.header.frame_id = BODY_FRAME
    _set_vec3(msg.accel.linear, data.specific_force_body)
    _set_vec3(msg.accel.angular, data.angular_accel_body)
    return msg


def decode_accel(msg: AccelStamped) -> AccelData:
    _check_frame(msg.header.frame_id, BODY_FRAME, "accel")
    return AccelData(time_to_ns(msg.header.stamp),
                     _finite("accel.linear", _vec3(msg.accel.linear)),
                     _finite("accel.angular", _vec3(msg.accel.angular)))


# ---------------------------------------------------------------- wind

def encode_wind(stamp_ns: int, wind_ned, msg=None) -> Vector3Stamped:
    msg = msg if msg is not None else Vector3Stamped()
    _set_stamp(msg.header, stamp_ns)
    msg.header.frame_id = MAP_FRAME
    _set_vec3(msg.vector, wind_ned)
    return msg


def decode_wind(msg: Vector3Stamped) -> tuple:
    """(stamp_ns, wind NED array)."""
    _check_frame(msg.header.frame_id, MAP_FRAME, "wind")
    return time_to_ns(msg.header.stamp), _finite("wind", _vec3(msg.vector))


# ---------------------------------------------------------------- named values

def encode_named_values(topic_key: str, stamp_ns: int, position, velocity=None,
                        msg=None) -> JointState:
    topic = TOPICS[topic_key]
    if msg is None:
        msg = JointState()
        msg.header.frame_id = topic.frame_id
        msg.name = list(topic.names)
    _set_stamp(msg.header, stamp_ns)
    msg.position = [float(v) for v in position]
    if velocity is not None:
        msg.velocity = [float(v) for v in velocity]
    return msg


_NAMED_RANGES = {
    "air_data": AIR_DATA_RANGES,
    "attitude_command": ATTITUDE_COMMAND_RANGES,
    "surface_command": {name: SURFACE_RANGE for name in SURFACE_NAMES},
    "surface_state": {name: SURFACE_RANGE for name in SURFACE_NAMES},
}


def decode_named_values(topic_key: str, msg: JointState) -> NamedValues:
    """Check names, frame, finiteness and ranges; values come back in contract order."""
    topic = TOPICS[topic_key]
    _check_frame(msg.header.frame_id, topic.frame_id, topic_key)
    if tuple(msg.name) != topic.names:
        raise ContractError(f"{topic_key}: names {list(msg.name)} (expected {list(topic.names)})")
    position = _finite(f"{topic_key}.position", msg.position)
    if position.shape != (len(topic.names),):
        raise ContractError(f"{topic_key}: {position.size} positions for {len(topic.names)} names")
    _check_ranges(topic.names, position, _NAMED_RANGES[topic_key], topic_key)
    velocity = _finite(f"{topic_key}.velocity", msg.velocity)
    if topic_key == "surface_state":
        if velocity.shape != position.shape:
            raise ContractError(f"surface_state: {velocity.size} rates for {position.size} surfaces")
        low, high = SURFACE_RATE_RANGE
        if np.any(velocity < low) or np.any(velocity > high):
            raise ContractError(f"surface_state: rate {velocity.tolist()} outside [{low}, {high}]")
    return NamedValues(time_to_ns(msg.header.stamp), position, velocity)


# ---------------------------------------------------------------- plan

def encode_plan(data: PlanData) -> Path:
    msg = Path()
    msg.header.stamp = ns_to_time(data.stamp_ns)
    msg.header.frame_id = MAP_FRAME
    for t_ns, position in zip(data.times_ns, data.positions_ned):
        pose = PoseStamped()
        pose.header.stamp = ns_to_time(int(t_ns))
        pose.header.frame_id = MAP_FRAME
        _set_vec3(pose.pose.position, position)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def decode_plan(msg: Path) -> PlanData:
    _check_frame(msg.header.frame_id, MAP_FRAME, "plan")
    times = np.array([time_to_ns(p.header.stamp) for p in msg.poses], dtype=np.int64)
    positions = _finite("plan.poses", [_vec3(p.pose.position) for p in msg.poses])
    return PlanData(time_to_ns(msg.header.stamp), times, positions.reshape(-1, 3))


# ---------------------------------------------------------------- diagnostics

LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
          "error": DiagnosticStatus.ERROR, "stale": DiagnosticStatus.STALE}


def encode_diagnostics(stamp_ns: int, node_name: str, level: str, message: str,
                       values: dict) -> DiagnosticArray:
    """One status for a node; `values` become key/value pairs (numbers as text)."""
    msg = DiagnosticArray()
    msg.header.stamp = ns_to_time(stamp_ns)
    status = DiagnosticStatus(level=LEVELS[level], name=f"wires/{node_name}",
                              message=message, hardware_id="wires_sim")
    status.values = [KeyValue(key=str(k), value=_format_value(v)) for k, v in values.items()]
    msg.status = [status]
    return msg


def _format_value(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def decode_diagnostics(msg: DiagnosticArray) -> dict:
    """{status name: {"level": int, "message": str, key: value-text, ...}}."""
    result = {}
    for status in msg.status:
        entry = {"level": int.from_bytes(status.level, "little")
                 if isinstance(status.level, bytes) else int(status.level),
                 "message": status.message}
        entry.update({kv.key: kv.value for kv in status.values})
        result[status.name] = entry
    return result
