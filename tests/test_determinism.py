"""Determinism: two lockstep runs of the same scenario (the whole graph through `fly`, with GA
re-plans) give identical message payloads on every topic and an identical summary.json, apart
from the fields that hold wall-clock values."""
import json
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message

from wires_bringup.campaign.results import flatten
from wires_bringup.fly import fly
from wires_bringup.summary import termination
from wires_msgs.contract import TOPICS, decode_diagnostics
from wires_msgs.recorder import read_messages_tolerant
from wires_msgs.scenario import load_scenario

# summary.json fields measured on the wall clock (or the machine): everything else must match
WALL_CLOCK_FIELDS = ("wall_time_s", "real_time_factor", "ros_domain_id",
                     "guidance.replan_wall_s.median", "guidance.replan_wall_s.max",
                     # the recorder reports on a steady-clock timer: its count follows wall time
                     f"message_counts.{TOPICS['diagnostics_recorder'].name}")
# diagnostics values measured on the wall clock; the recorder's whole topic is steady-clock
WALL_CLOCK_DIAGNOSTICS = {"replan_wall_time_s", "kernel_warm_up_s"}
RECORDER_DIAGNOSTICS = TOPICS["diagnostics_recorder"].name
_DIAGNOSTICS_TOPICS = {t.name for k, t in TOPICS.items() if k.startswith("diagnostics_")}


def _payloads(bag: Path) -> dict:
    """{topic: [(log time, payload)]}; diagnostics as decoded dicts without wall-clock values."""
    _, channels, messages, _, _ = read_messages_tolerant(bag / f"{bag.name}_0.mcap")
    by_topic = {}
    for message in messages:
        topic = channels[message.channel_id].topic
        payload = bytes(message.data)
        if topic in _DIAGNOSTICS_TOPICS:
            msg_type = next(t.msg_type for t in TOPICS.values() if t.name == topic)
            payload = {name: {k: v for k, v in values.items() if k not in WALL_CLOCK_DIAGNOSTICS}
                       for name, values in decode_diagnostics(
                           deserialize_message(payload, msg_type)).items()}
        by_topic.setdefault(topic, []).append((message.log_time, payload))
    return by_topic


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """5 s of the return flight, re-planning every 2 s (three GA plans), twice."""
    scenario = load_scenario(None, ["simulation.duration_s=5", "guidance.replan_period_s=2"])
    runs = []
    for i in range(2):
        out = tmp_path_factory.mktemp(f"determinism{i}")
        fly(scenario, out, progress=False, report=False)
        runs.append(out)
    return runs


def test_two_lockstep_runs_give_identical_payloads(two_runs):
    first, second = (_payloads(run / "bag") for run in two_runs)
    # every topic is recorded (the recorder's own diagnostics only once its wall timer ticked:
    # a run of well under a second of wall time may end before)
    expected = {t.name for t in TOPICS.values()} - {RECORDER_DIAGNOSTICS}
    assert set(first) - {RECORDER_DIAGNOSTICS} == set(second) - {RECORDER_DIAGNOSTICS} == expected
    assert len(first[TOPICS["plan"].name]) == 3                       # t = 0, 2, 4 s
    for topic in sorted(first):
        if topic == RECORDER_DIAGNOSTICS:
            continue
        assert len(first[topic]) == len(second[topic]), topic
        assert first[topic] == second[topic], topic
    assert len(first[TOPICS["odometry"].name]) == 501


def test_two_lockstep_runs_give_identical_summaries(two_runs):
    first, second = (flatten(json.loads((run / "summary.json").read_text()), skip=())
                     for run in two_runs)
    assert set(first) - set(WALL_CLOCK_FIELDS) == set(second) - set(WALL_CLOCK_FIELDS)
    recorder_count = f"message_counts.{RECORDER_DIAGNOSTICS}"
    for field in WALL_CLOCK_FIELDS:
        assert field in first or field == recorder_count, field   # the exclusions are real
    differing = [k for k in first if k not in WALL_CLOCK_FIELDS and first[k] != second[k]]
    assert differing == []
    assert first["terminated_reason"] == termination("duration")
    assert first["recording_complete"] is True
    assert first["guidance.replans"] == 3
