"""The bare loop (wires_bringup.bare) flies the node graph's flight bit for bit: the same CDR
bytes on every data topic of the bag, the same series for the summary and the same
summary.json (wall-clock and message-bookkeeping fields aside), and so does the graph without
a bag (the recording taken in memory), on a flight to the ground
with GA re-plans, severe Dryden turbulence (light is zero at these altitudes), an actuator
rate limit that the servos hit and the guidance's wind and polar estimates; it imports no rclpy; a failing core ends the run with an
error naming it."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wires_bringup.bare import run_bare
from wires_bringup.campaign.results import flatten
from wires_bringup.fly import fly, run_summary
from wires_bringup.graph import NODE_NAMES, run_graph
from wires_control.controller_loop import ControllerLoop
from wires_msgs.contract import TOPICS
from wires_msgs.recorder import read_messages_tolerant
from wires_msgs.recording import load_recording
from wires_msgs.scenario import load_scenario

RATE_LIMIT_DPS = 40.0
# to the ground (a terminal altitude reached after about 40 s: the end the return flights have),
# re-planning at 0 and 20 s and early, when the estimates move, at most every 2 s (without the
# minimum interval the severe turbulence moves the wind estimate enough for a re-plan about
# every 0.3 s: some 140 plans, most of the test's time)
FLIGHT = ["simulation.duration_s=60", "simulation.terminal_altitude_m=14500",
          "environment.turbulence.enabled=true", "environment.turbulence.intensity=severe",
          f"actuators.rate_limit_dps={RATE_LIMIT_DPS}",
          # the guidance's estimates: wind from odometry and air data, polar from accel
          "guidance.wind_estimate.enabled=true", "guidance.polar_estimate.enabled=true",
          "guidance.replan_min_interval_s=2.0"]
DATA_TOPICS = {t.name for k, t in TOPICS.items() if not k.startswith("diagnostics_")}
# summary fields that are measured on the wall clock or count the engine's own messages
ENGINE_FIELDS = ("wall_time_s", "real_time_factor", "guidance.replan_wall_s.median",
                 "guidance.replan_wall_s.max", "mode", "ros_domain_id")


def _records(bag: Path) -> list:
    """[(topic, log time, CDR bytes)] of every message, in recorded order."""
    _, channels, messages, _, _ = read_messages_tolerant(bag / f"{bag.name}_0.mcap")
    return [(channels[m.channel_id].topic, m.log_time, bytes(m.data)) for m in messages]


def _data_payloads(bag: Path) -> dict:
    """{data topic: [(log time, CDR bytes)]} in recorded order."""
    by_topic = {}
    for topic, log_time, data in _records(bag):
        if topic in DATA_TOPICS:
            by_topic.setdefault(topic, []).append((log_time, data))
    return by_topic


@pytest.fixture(scope="module")
def two_engines(tmp_path_factory):
    """The graph through `fly` (in one process); the bare loop with its bag and the recording
    it builds as it flies (what `fly(engine="bare")` summarizes)."""
    scenario = load_scenario(None, FLIGHT)
    graph_out, bare_out = tmp_path_factory.mktemp("graph"), tmp_path_factory.mktemp("bare")
    graph = fly(scenario, graph_out, progress=False, report=False)
    bare = run_bare(scenario, bare_out, bag=True)
    return {"graph": (graph_out, graph), "bare": (bare_out, bare)}


def test_the_flight_exercises_replans_turbulence_and_the_rate_limit(two_engines):
    out, summary = two_engines["graph"]
    assert summary["terminated_reason"] == "ground" and summary["guidance"]["replans"] >= 2
    assert two_engines["bare"][1].terminated_reason == "terminal_altitude"
    recording = load_recording(out / "bag")
    rates = np.column_stack([recording.series["surface_state"][f"{name}_rate"]
                             for name in ("elevon_left", "elevon_right", "rudder")])
    limit = math.radians(RATE_LIMIT_DPS)
    assert np.max(np.abs(rates)) == pytest.approx(limit, rel=1e-12)     # the servos hit it
    assert np.mean(np.isclose(np.abs(rates), limit, rtol=1e-12)) > 0.001
    wind = recording.series["wind"]["wind_ned"]
    assert np.std(np.diff(wind[:, 2])) > 0.01              # turbulence: a wind that moves


def test_bare_bag_holds_the_graph_bytes_on_every_data_topic(two_engines):
    graph = _data_payloads(two_engines["graph"][0] / "bag")
    bare = _data_payloads(two_engines["bare"][0] / "bag")
    assert set(graph) == set(bare) == DATA_TOPICS
    for topic in sorted(DATA_TOPICS):
        assert len(bare[topic]) == len(graph[topic]), topic
        assert bare[topic] == graph[topic], topic
    assert len(graph[TOPICS["odometry"].name]) > 3000
    assert len(graph[TOPICS["plan"].name]) >= 2


def _assert_same_recording(recording, other):
    """The same series (bit for bit) and plans."""
    assert set(recording.series) == set(other.series)
    for key, series in other.series.items():
        mine = recording.series[key]
        assert np.array_equal(mine.t, series.t), key
        assert list(mine.columns) == list(series.columns), key
        for column in series.columns:
            assert np.array_equal(mine[column], series[column]), (key, column)
    assert len(recording.plans) == len(other.plans) >= 2
    for (stamp, times, path), (stamp_b, times_b, path_b) in zip(recording.plans, other.plans):
        assert stamp == stamp_b and np.array_equal(times, times_b) and np.array_equal(path, path_b)


def _assert_same_summary(summary, graph_summary):
    """summary.json equal to the graph's in every field but the engine's own."""
    graph, other = flatten(graph_summary, skip=()), flatten(summary, skip=())
    compared = [k for k in graph if k not in ENGINE_FIELDS and not k.startswith("message_counts")]
    assert set(compared) == {k for k in other if k not in ENGINE_FIELDS
                             and not k.startswith("message_counts")}
    assert [k for k in compared if graph[k] != other[k]] == []
    for field in ENGINE_FIELDS:
        assert field in graph and field in other, field              # the exclusions are real
    for topic in DATA_TOPICS:                                         # bookkeeping: same counts
        assert summary["message_counts"][topic] == graph_summary["message_counts"][topic]


def test_bare_series_and_summary_equal_the_graph_ones(two_engines):
    (graph_out, graph_summary), (_, result) = two_engines["graph"], two_engines["bare"]
    _assert_same_recording(result.recording, load_recording(graph_out / "bag"))
    bare_summary = run_summary(load_scenario(None, FLIGHT), result)
    assert bare_summary["mode"] == "bare" and bare_summary["ros_domain_id"] is None
    _assert_same_summary(bare_summary, graph_summary)


def test_graph_without_a_bag_keeps_what_the_recorder_takes(two_engines, tmp_path):
    """In one process without a bag the nodes' taps (no recorder node) give the recording the
    graph's bag holds, and the same summary; the bag written from them after the flight holds
    the recorder's bytes on every data topic, and every node's diagnostics."""
    graph_out, graph_summary = two_engines["graph"]
    scenario = load_scenario(None, FLIGHT)
    result = run_graph(scenario, nodes=NODE_NAMES, bag=False)
    assert result.bag_dir == "" and result.terminated_reason == "terminal_altitude"
    _assert_same_recording(result.recording, load_recording(graph_out / "bag"))
    summary = run_summary(scenario, result)
    assert summary["mode"] == graph_summary["mode"] and summary["ros_domain_id"] is not None
    _assert_same_summary(summary, graph_summary)
    assert TOPICS["diagnostics_recorder"].name not in summary["message_counts"]   # no recorder
    result.write_bag(tmp_path / "bag")
    assert _data_payloads(tmp_path / "bag") == _data_payloads(graph_out / "bag")
    recorder = TOPICS["diagnostics_recorder"].name          # the order across topics too
    assert [r[:2] for r in _records(tmp_path / "bag")] == [
        r[:2] for r in _records(graph_out / "bag") if r[0] != recorder]
    written = load_recording(tmp_path / "bag")
    _assert_same_recording(written, result.recording)
    assert written.counts == result.recording.counts
    assert all(written.counts[TOPICS[f"diagnostics_{node}"].name] > 0
               for node in ("plant", "guidance", "control", "actuators"))


def test_bare_flight_imports_no_rclpy_and_of_scipy_only_linalg(tmp_path):
    # the rest of scipy (optimize, signal, stats, integrate: about 1 s of every node process's
    # start-up) is imported where it is used, by trims, analyses and tools the flight never runs
    code = ("import sys\n"
            "from wires_bringup.fly import fly\n"
            "from wires_msgs.scenario import load_scenario\n"
            "summary = fly(load_scenario(None, ['simulation.duration_s=0.5']), "
            f"{str(tmp_path)!r}, progress=False, report=False, engine='bare')\n"
            "assert summary['terminated_reason'] == 'timeout', summary\n"
            "assert not [m for m in sys.modules if m.split('.')[0] == 'rclpy'], 'rclpy imported'\n"
            "scipy = {m.split('.')[1] for m in sys.modules if m.startswith('scipy.')}\n"
            "assert not scipy & {'optimize', 'signal', 'stats', 'integrate'}, sorted(scipy)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "bag" / "metadata.yaml").exists()
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["mode"] == "bare" and on_disk["flight_time_s"] == pytest.approx(0.5)


def test_a_failing_core_ends_the_bare_run_with_an_error_naming_it(monkeypatch):
    calls = []

    def failing(self, stamp_ns, *args):
        calls.append(stamp_ns)
        if len(calls) > 10:
            raise ValueError("inversion failed")
        return original(self, stamp_ns, *args)

    original = ControllerLoop.compute
    monkeypatch.setattr(ControllerLoop, "compute", failing)
    result = run_bare(load_scenario(None, ["simulation.duration_s=1"]))
    assert not result.ok and result.steps == 10
    assert result.terminated_reason.startswith("error: controller: ValueError('inversion failed')")


def test_a_failing_bare_loop_leaves_the_bag_of_what_it_sent(monkeypatch, tmp_path):
    import wires_bringup.bare as bare
    calls = []

    def failing(key, values):
        calls.append(key)
        if len(calls) > 50:
            raise RuntimeError("the loop fails")
        return original(key, values)

    original = bare._deliver
    monkeypatch.setattr(bare, "_deliver", failing)
    with pytest.raises(RuntimeError, match="the loop fails"):
        run_bare(load_scenario(None, ["simulation.duration_s=1"]), tmp_path, bag=True)
    # deliveries: 7 at step 0 (navsat and wind too), 5 a step after it: the 51st, step 9's
    # surface_command, raises once steps 0-9 went out and steps 0-8 were answered
    counts = load_recording(tmp_path / "bag").counts
    assert counts[TOPICS["odometry"].name] == 10 and counts[TOPICS["plan"].name] == 1
    assert counts[TOPICS["surface_state"].name] == 9


def test_fly_writes_the_bag_after_the_flight_when_its_summary_asks(tmp_path, monkeypatch,
                                                                    capsys):
    """bag_when(summary): the bag of the messages kept (none when it says no); a bag that
    cannot be written is reported and leaves the summary and no bag folder."""
    import wires_bringup.bare as bare
    scenario = load_scenario(None, ["simulation.duration_s=1"])
    asked = fly(scenario, tmp_path / "asked", progress=False, report=False, engine="bare",
                bag=False, bag_when=lambda summary: summary["flight_time_s"] > 0.5)
    recording = load_recording(tmp_path / "asked" / "bag")
    assert recording.counts == asked["message_counts"]
    assert recording.counts[TOPICS["odometry"].name] == 101
    fly(scenario, tmp_path / "not", progress=False, report=False, engine="bare", bag=False,
        bag_when=lambda summary: False)
    assert not (tmp_path / "not" / "bag").exists()

    def full_disk(self, writer):
        writer.close()
        raise OSError("no space left on device")

    monkeypatch.setattr(bare._Recorder, "write_to", full_disk)
    failed = fly(scenario, tmp_path / "failed", progress=False, report=False, engine="bare",
                 bag=False, bag_when=lambda summary: True)
    assert json.loads((tmp_path / "failed" / "summary.json").read_text()) == failed
    assert not (tmp_path / "failed" / "bag").exists()
    assert "the bag of the flight could not be written" in capsys.readouterr().err


def test_fly_refuses_the_bare_engine_with_processes(tmp_path):
    result = subprocess.run([sys.executable, "-m", "wires_bringup.fly", "--engine", "bare",
                             "--processes", "--quiet", "--out", str(tmp_path / "run")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "engine bare" in result.stderr
    assert not (tmp_path / "run").exists()


def test_fly_refuses_no_bag_with_processes(tmp_path):
    """The recorder process writes the bag: separate processes keep it."""
    result = subprocess.run([sys.executable, "-m", "wires_bringup.fly", "--no-bag",
                             "--processes", "--quiet", "--out", str(tmp_path / "run")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "no bag: not with processes" in result.stderr
    assert not (tmp_path / "run").exists()
