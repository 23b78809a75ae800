"""Simulation time as integer nanoseconds (exact lockstep stamps) and its ROS forms."""
from builtin_interfaces.msg import Time

NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    """Nearest integer nanosecond of a time in seconds."""
    return int(round(seconds * NS_PER_S))


def ns_to_seconds(stamp_ns: int) -> float:
    return stamp_ns / NS_PER_S


def ns_to_time(stamp_ns: int) -> Time:
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def time_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def step_ns(rate_hz: float) -> int:
    """Loop period in integer nanoseconds; the rate must divide 1 s into whole nanoseconds."""
    if not rate_hz > 0:
        raise ValueError(f"loop rate must be > 0 Hz, got {rate_hz}")
    period = NS_PER_S / rate_hz
    if abs(period - round(period)) > 1e-6:
        raise ValueError(f"loop rate {rate_hz} Hz does not give a whole-nanosecond period")
    return int(round(period))
