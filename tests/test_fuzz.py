"""Fuzz: random and extreme messages that break the contract, published on every contract data
topic at a running lockstep graph (every node its own process). Every node stays alive and keeps
publishing, counts the rejections in its diagnostics, and the flight is bit for bit the flight
of an undisturbed run."""
import functools
import math
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from wires_bringup.graph import DomainLease, run_graph
from wires_msgs.contract import (AIR_DATA_RANGES, ATTITUDE_COMMAND_RANGES, MAP_FRAME, SURFACE_RANGE,
                                 TOPICS, AccelData, ContractError, NavSatData, OdometryData,
                                 decode_accel, decode_clock, decode_named_values, decode_navsat,
                                 decode_odometry, decode_wind, encode_accel, encode_clock,
                                 encode_named_values, encode_navsat, encode_odometry, encode_plan,
                                 encode_wind, PlanData, qos_profile, to_message)
from wires_msgs.node_base import FUTURE_TOLERANCE_S
from wires_msgs.scenario import load_scenario
from wires_msgs.timebase import NS_PER_S

pytestmark = pytest.mark.serial     # node processes under a wall-clock flood

GRAPH = ("plant", "actuators", "controller", "guidance", "recorder")
# contract topic -> the nodes that consume (and validate) it
CONSUMERS = {"odometry": ("controller", "guidance"), "navsat": ("guidance",),
             "accel": (),            # read by the controller with law sas only (here: hdi)
             "air_data": ("controller", "guidance"),
             "wind": ("guidance",), "attitude_command": ("controller",),
             "surface_command": ("actuators",), "surface_state": ("plant",)}
SAMPLE_EVERY = {"navsat": 10, "wind": 10}    # default 10 Hz samples of the 100 Hz loop
RECORDED_ONLY = ("clock", "plan")             # no validating consumer: the recorder stores them
FUZZ_WALL_S = 3.0                             # wall time of the fuzzing
FUZZ_PERIOD_S = 0.02                          # one invalid message per topic per period
START_AFTER_NS = NS_PER_S // 2                # fuzz once every input holds a good value
MATCH_TIMEOUT_S = 10.0                        # wall time for the fuzzer's publishers to match
DECODERS = {"odometry": decode_odometry, "navsat": decode_navsat, "accel": decode_accel,
            "wind": decode_wind, **{k: functools.partial(decode_named_values, k)
                                    for k in ("air_data", "attitude_command",
                                              "surface_command", "surface_state")}}
NOMINAL = {"air_data": [80.0, 0.1, 0.0, 0.27, 283.0, 0.088, 20000.0, -0.1, -1.57],
           "attitude_command": [0.2, 0.0, 0.3], "surface_command": [0.01, -0.02, 0.0],
           "surface_state": [0.01, -0.02, 0.0]}
RANGES = {"air_data": AIR_DATA_RANGES, "attitude_command": ATTITUDE_COMMAND_RANGES,
          "surface_command": dict.fromkeys(TOPICS["surface_command"].names, SURFACE_RANGE),
          "surface_state": dict.fromkeys(TOPICS["surface_state"].names, SURFACE_RANGE)}
STAMP_FAULTS = ("stamp_future", "stamp_past", "stamp_negative")


def _extreme(rng) -> float:
    return float(rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308]))


def _outside(rng, low, high) -> float:
    """A value outside [low, high] (by a random margin, up to far outside)."""
    margin = float(10.0 ** rng.uniform(-3, 6))
    return high + margin if rng.random() < 0.5 else low - margin


def _stamp(fault, now_ns) -> int:
    return {"stamp_future": now_ns + 1000 * NS_PER_S, "stamp_past": 0,
            "stamp_negative": -NS_PER_S * 7}.get(fault, now_ns)


def _named(key, rng, now_ns):
    names = list(TOPICS[key].names)
    fault = rng.choice(["non_finite", "range", "frame", "names", "length", *STAMP_FAULTS]
                       + (["rate"] if key == "surface_state" else []))
    position = list(NOMINAL[key])
    velocity = [0.0] * len(names) if key == "surface_state" else None
    i = int(rng.integers(len(names)))
    if fault == "non_finite":
        position[i] = float(rng.choice([math.nan, math.inf, -math.inf]))
    elif fault == "range":
        position[i] = _outside(rng, *RANGES[key][names[i]])
    elif fault == "rate":
        velocity = ([_outside(rng, -100.0, 100.0)] * len(names) if rng.random() < 0.5
                    else velocity[:-1])
    msg = to_message(key, encode_named_values(key, _stamp(fault, now_ns), position, velocity))
    if fault == "frame":
        msg.header.frame_id = rng.choice(["", MAP_FRAME, "base_link", "\u00e9\u00e9"])
    elif fault == "names":
        msg.name = rng.permutation(names).tolist() if rng.random() < 0.5 else names[:-1]
        if msg.name == names:
            msg.name = names[::-1]
    elif fault == "length":
        msg.position = [] if rng.random() < 0.5 else position + [0.0] * 3
    return msg


def _odometry(rng, now_ns):
    fault = rng.choice(["non_finite", "quaternion", "frame", "child_frame", *STAMP_FAULTS])
    position, quaternion = [0.0, 0.0, -20000.0], [1.0, 0.0, 0.0, 0.0]
    velocity, rates = [80.0, 0.0, 7.0], [0.0, 0.0, 0.0]
    if fault == "non_finite":
        vector = (position, velocity, rates)[int(rng.integers(3))]
        vector[int(rng.integers(3))] = _extreme(rng)
        if all(map(math.isfinite, position + velocity + rates)):     # 1e308 is finite
            position[0] = math.nan
    elif fault == "quaternion":
        scale = float(rng.choice([0.0, 0.5, 2.0, 1e6]))
        quaternion = [scale * q for q in quaternion]
    msg = to_message("odometry", encode_odometry(OdometryData(
        _stamp(fault, now_ns), np.array(position), np.array(quaternion), np.array(velocity),
        np.array(rates))))
    if fault == "frame":
        msg.header.frame_id = "base_link_frd"
    elif fault == "child_frame":
        msg.child_frame_id = "map_ned"
    return msg


def _navsat(rng, now_ns):
    fault = rng.choice(["range", "non_finite", "frame", *STAMP_FAULTS])
    msg = to_message("navsat", encode_navsat(NavSatData(_stamp(fault, now_ns), 0.6, -2.0,
                                                        20000.0)))
    if fault == "range":
        if rng.random() < 0.5:
            msg.latitude = _outside(rng, -90.0, 90.0)
        else:
            msg.longitude = _outside(rng, -180.0, 180.0)
    elif fault == "non_finite":
        msg.altitude = float(rng.choice([math.nan, math.inf]))
    elif fault == "frame":
        msg.header.frame_id = MAP_FRAME
    return msg


def _vector_topic(key, rng, now_ns):
    fault = rng.choice(["non_finite", "frame", *STAMP_FAULTS])
    values = [1.0, 2.0, 3.0]
    if fault == "non_finite":
        values[int(rng.integers(3))] = float(rng.choice([math.nan, math.inf, -math.inf]))
    stamp = _stamp(fault, now_ns)
    msg = to_message(key, encode_wind(stamp, values) if key == "wind"
                     else encode_accel(AccelData(stamp, np.array(values), np.array(values))))
    if fault == "frame":
        msg.header.frame_id = "base_link_frd" if key == "wind" else MAP_FRAME
    return msg


def _recorded_only(key, rng, now_ns):
    stamp = int(rng.choice([now_ns, -NS_PER_S, 2**31 * NS_PER_S - 1]))
    if key == "clock":
        return encode_clock(stamp)
    return encode_plan(PlanData(stamp, np.array([stamp, stamp]),
                                np.full((2, 3), _extreme(rng))))


def invalid_message(key, rng, now_ns):
    """A message on contract topic `key` that breaks the contract in one random way: a
    non-finite or out-of-range value, wrong frame, wrong names or lengths, a bad quaternion,
    or a stamp far in the future, before the last accepted one, or negative."""
    if key in NOMINAL:
        return _named(key, rng, now_ns)
    if key == "odometry":
        return _odometry(rng, now_ns)
    if key == "navsat":
        return _navsat(rng, now_ns)
    if key in ("wind", "accel"):
        return _vector_topic(key, rng, now_ns)
    return _recorded_only(key, rng, now_ns)


def test_every_fuzz_message_breaks_the_contract():
    """Decoded as a node does (wires_msgs.node_base): a ContractError, or a stamp that is
    negative, older than the last accepted one or beyond the future tolerance."""
    rng = np.random.default_rng(11)
    now_ns = 5 * NS_PER_S
    reasons = {}
    for key in CONSUMERS:
        for _ in range(300):
            msg = invalid_message(key, rng, now_ns)
            try:
                stamp = DECODERS[key](msg)
            except ContractError as error:
                reasons.setdefault(key, set()).add(str(error).split(":")[0].split(".")[0])
                continue
            stamp = stamp if isinstance(stamp, int) else (
                stamp[0] if isinstance(stamp, tuple) else stamp.stamp_ns)
            assert stamp < now_ns or stamp > now_ns + FUTURE_TOLERANCE_S * NS_PER_S, key
            reasons.setdefault(key, set()).add("stamp")
    assert set(reasons) == set(CONSUMERS)
    assert all("stamp" in found and len(found) >= 2 for found in reasons.values()), reasons
    assert decode_clock(_recorded_only("clock", rng, now_ns)) in (now_ns, -NS_PER_S,
                                                                  2**31 * NS_PER_S - 1)


class Fuzzer(Node):
    """Publishes invalid messages on every contract data topic; counts what it sent. Its
    publishers are made once the graph runs (`arm`), so the plant's start-up check, which counts
    publishers, never mistakes one of them for a node of the graph."""

    def __init__(self, context, seed):
        super().__init__("wires_fuzzer", context=context)
        self.rng = np.random.default_rng(seed)
        self.now_ns = None
        self.sent = dict.fromkeys(list(CONSUMERS) + list(RECORDED_ONLY), 0)
        self.publishers_ = {}
        clock = TOPICS["clock"]
        self.create_subscription(clock.msg_type, clock.name, self._on_clock, qos_profile(clock))

    def _on_clock(self, msg):
        stamp = decode_clock(msg)
        if stamp >= 0 and (self.now_ns is None or stamp > self.now_ns) \
                and stamp < 10_000 * NS_PER_S:
            self.now_ns = stamp

    def arm(self):
        self.publishers_ = {key: self.create_publisher(TOPICS[key].msg_type, TOPICS[key].name,
                                                       qos_profile(TOPICS[key]))
                            for key in self.sent}

    def matched(self) -> bool:
        """Every publisher reaches its consumers and the recorder."""
        return all(self.publishers_[key].get_subscription_count() >= len(CONSUMERS.get(key, ()))
                   + 1 for key in self.publishers_)

    def fuzz_once(self):
        for key, publisher in self.publishers_.items():
            publisher.publish(invalid_message(key, self.rng, self.now_ns))
            self.sent[key] += 1


def _fuzz(domain_id, done: threading.Event, sent: dict, stop: threading.Event):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    fuzzer = Fuzzer(context, seed=5)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(fuzzer)
    try:
        while not stop.is_set() and (fuzzer.now_ns or 0) < START_AFTER_NS:
            executor.spin_once(timeout_sec=0.02)
        fuzzer.arm()
        matched_by = time.monotonic() + MATCH_TIMEOUT_S
        while not stop.is_set() and not fuzzer.matched() and time.monotonic() < matched_by:
            executor.spin_once(timeout_sec=0.02)
        now = time.monotonic()
        end, next_round = now + FUZZ_WALL_S, now
        while not stop.is_set() and now < end:
            if now >= next_round:
                fuzzer.fuzz_once()
                next_round += FUZZ_PERIOD_S
            executor.spin_once(timeout_sec=max(0.0, next_round - now))
            now = time.monotonic()
        sent.update(fuzzer.sent)
    finally:
        done.set()
        fuzzer.destroy_node()
        rclpy.shutdown(context=context)


def test_running_graph_survives_fuzzing(tmp_path):
    """Lockstep, every node its own process, GA guidance (one plan, at t = 0). The run stops at
    the first plant diagnostics after the fuzzing (so the nodes run on after it); a second,
    undisturbed in-process run to the same time must end in the same state, bit for bit."""
    scenario = load_scenario(None, ["simulation.duration_s=120", "guidance.replan_period_s=1000"])
    lease = DomainLease()
    done, stop, sent = threading.Event(), threading.Event(), {}
    fuzz = threading.Thread(target=_fuzz, args=(lease.id, done, sent, stop), daemon=True)
    fuzz.start()
    after = {}

    def until(time_s, _values):
        if done.is_set():
            after.setdefault("first", time_s)
            return time_s >= after["first"] + 1.0       # a simulated second after the fuzz
        return False

    try:
        result = run_graph(scenario, nodes=GRAPH, processes=True, out_dir=tmp_path,
                           until=until, domain_id=lease.id)
    finally:
        stop.set()
        fuzz.join(timeout=30.0)
        lease.release()
    assert result.terminated_reason == "until", result.terminated_reason
    assert sent and min(sent.values()) >= 50, sent          # the fuzzer did run
    assert result.alive_at_end == dict.fromkeys(GRAPH[1:], True)
    steps = result.steps
    health = result.diagnostics
    retransmits = health["plant"]["retransmits"]
    for key, nodes in CONSUMERS.items():
        for node in nodes:
            values = health[node]
            # rejected: only fuzz messages (at most what was sent), most of what was sent
            assert 0.5 * sent[key] <= values[f"{key}.rejected"] <= sent[key], (node, key, values)
            assert values[f"{key}.last_reject_reason"], (node, key)
            # accepted: exactly the graph's own messages, one per step (one per sample step
            # of navsat and wind, and the last step)
            every = SAMPLE_EVERY.get(key, 1)
            count = steps // every + 1                       # sent for the steps 0 .. steps
            assert count - 1 <= values[f"{key}.received"] <= count + (every > 1), (node, key)
            # a repeated stamp only from the plant re-sending a step (a message lost in a
            # flood: it re-sends once after half the input timeout)
            assert values[f"{key}.duplicates"] <= retransmits, (node, key, retransmits)
    for node in ("controller", "guidance", "actuators", "plant"):
        assert "fault" not in health[node], (node, health[node].get("fault"))
    # one message per step 0 .. steps, and one more per step the plant re-sent (a re-sent step
    # goes out with all its outputs and each node answers it once again)
    for key in ("odometry", "attitude_command", "surface_command", "surface_state"):
        assert steps <= result.message_counts[TOPICS[key].name] <= steps + 1 + retransmits, \
            (key, retransmits)
    assert health["recorder"]["messages"] > 0
    undisturbed = run_graph(scenario, nodes=GRAPH[:-1], until=result.final_time_s)
    assert undisturbed.steps == steps
    final, reference = health["plant"], undisturbed.diagnostics["plant"]
    for key in ("altitude_m", "airspeed_mps", "alpha_deg", "beta_deg", "roll_deg", "pitch_deg",
                "yaw_deg", "north_m", "east_m"):
        assert final[key] == reference[key], key
