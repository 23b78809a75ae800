"""The main job end to end: a shortened return flight through the whole node graph, its
recording read back, the summary and the report; a short multi-process run; a bad scenario."""
import json
import subprocess
import sys

import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from wires_bringup.fly import fly
from wires_bringup.report import write_report
from wires_msgs.contract import TOPICS
from wires_msgs.recording import load_recording, recorded_scenario
from wires_msgs.scenario import load_scenario

SHORT_FLIGHT_S = 30.0


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fly")
    scenario = load_scenario(None, [f"simulation.duration_s={SHORT_FLIGHT_S}"])
    summary = fly(scenario, out, progress=False, report=False)
    return out, summary


def test_short_flight_is_recorded_and_summarized(short_run):
    out, summary = short_run
    assert summary["terminated_reason"] == "timeout"
    assert summary["flight_time_s"] == pytest.approx(SHORT_FLIGHT_S, abs=0.011)
    steps = round(SHORT_FLIGHT_S * 100) + 1
    with Reader(out / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
    for key in ("odometry", "air_data", "surface_command", "surface_state", "attitude_command"):
        topic = TOPICS[key]
        assert types[topic.name] == topic.type_name
        assert abs(counts[topic.name] - steps) <= 1, (key, counts[topic.name])
    assert counts[TOPICS["plan"].name] >= 1                    # the plan at the start
    assert summary["message_counts"][TOPICS["odometry"].name] == counts[TOPICS["odometry"].name]
    on_disk = json.loads((out / "summary.json").read_text())
    for key in ("terminated_reason", "flight_time_s", "wall_time_s", "real_time_factor",
                "miss_distance_m", "final_heading_error_deg", "guidance", "tracking",
                "saturation_fraction", "max_load_factor", "message_counts"):
        assert key in on_disk, key
    assert on_disk["guidance"]["replans"] >= 2                  # t = 0 and t = 20 s
    assert set(on_disk["saturation_fraction"]) == {"elevon_left", "elevon_right", "rudder"}
    # 30 s of glide from 20 km at ~80-200 m/s: a physically sensible place to be
    assert 1.0 < on_disk["max_load_factor"] < 5.0
    assert on_disk["tracking"]["beta"]["rms_deg"] < 1.0


def test_report_renders_from_the_recording(short_run):
    out, _summary = short_run
    report_dir, figures = write_report(out)
    for name in ("ground_track.png", "time_histories.png", "zoom.png", "forces_moments.png"):
        assert name in figures
        assert (report_dir / name).stat().st_size > 10_000
    text = (report_dir / "report.md").read_text()
    assert "ground_track.png" in text and "miss_distance_m" in text


@pytest.mark.serial                # node processes
def test_short_flight_as_separate_processes(tmp_path):
    """The recorder process stores the resolved scenario (overrides included) and writes the
    chunks with its recording.compression."""
    scenario = load_scenario(None, ["simulation.duration_s=3.0", "recording.compression=lz4"])
    summary = fly(scenario, tmp_path, processes=True, progress=False, report=False)
    assert summary["terminated_reason"] == "timeout"
    assert summary["mode"] == "processes"
    assert summary["message_counts"][TOPICS["surface_state"].name] >= 300
    recorded = recorded_scenario(load_recording(tmp_path / "bag"))
    assert recorded == scenario
    (mcap_path,) = (tmp_path / "bag").glob("*.mcap")
    with open(mcap_path, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert chunks and {chunk.compression for chunk in chunks} == {"lz4"}


def test_malformed_scenario_is_rejected_naming_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("extends: " + str(load_scenario().source) + "\n"
                   "guidance:\n  population: 0\n")
    result = subprocess.run([sys.executable, "-m", "wires_bringup.fly", "--scenario", str(bad),
                             "--quiet", "--out", str(tmp_path / "run")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert "guidance.population" in result.stderr
    assert not (tmp_path / "run").exists()
