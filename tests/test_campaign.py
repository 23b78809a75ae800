"""Dispersion campaigns end to end on Ray: short flights (3 s, guidance law hold).

One embedded local Ray with 2 workers (the command's default, here held by the test process and
shared by its campaigns) flies a 4-run campaign; a Ray head started here (`ray start --head`)
is joined with --address by a campaign process that is killed mid-way; the campaign resumed
gives the same rows as the uninterrupted one; a re-flown run matches its row; failing and
timed-out runs are recorded while the campaign completes; the bare engine gives the graph's rows;
a failed run keeps the bag of its one flight.
"""
import csv
import json
import os
from pathlib import Path
import secrets
import signal
import socket
import subprocess
import sys
import time

import pytest
import yaml

from wires_bringup.campaign.orchestrate import ray_session, run_campaign
from wires_bringup.campaign.results import WALL_CLOCK_COLUMNS, flatten
from wires_bringup.campaign.spec import load_campaign
from wires_bringup.campaign.task import bag_flight_difference, fly_task
from wires_bringup.fly import main as fly_main
from wires_msgs.contract import TOPICS
from wires_msgs.recording import load_recording
from wires_msgs.scenario import DEFAULT_SCENARIO, load_scenario, scenario_text

CAMPAIGN = {
    "description": "test campaign: 3 s flights",
    "scenario": str(DEFAULT_SCENARIO),
    "set": {"simulation.duration_s": 3.0, "guidance.law": "hold",
            "environment.turbulence.enabled": True},
    "seed": 11,
    "runs": 4,
    "dispersions": {
        "environment.turbulence.seed": {"dist": "uniform", "low": 0, "high": 4294967295},
        "environment.wind.direction_from_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
        "truth.aero.Cm_de.scale": {"dist": "normal", "sigma": 0.1, "clip": [0.7, 1.3]},
        "truth.mass_scale": {"dist": "normal", "sigma": 0.03, "clip": [0.91, 1.09]},
        "plant.initial.roll_deg": {"dist": "normal", "sigma": 5.0, "clip": [-15.0, 15.0]},
    },
    "criteria": {"miss_distance_m": 30000.0, "no_divergence": True},
}
VARYING = set(WALL_CLOCK_COLUMNS) | {"worker_host"}
# the test's cluster and its drivers share a token of their own (Ray's token authentication)
TOKEN_AUTH = dict(os.environ, RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=secrets.token_hex(32))


def _write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def _campaign_process(*args):
    command = [sys.executable, "-m", "wires_bringup.campaign", *map(str, args), "--quiet"]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=TOKEN_AUTH)


def _rows(out_dir: Path) -> list:
    with open(out_dir / "runs.csv", newline="") as handle:
        return list(csv.DictReader(handle))


def _deterministic(rows):
    return [{k: v for k, v in r.items() if k not in VARYING} for r in rows]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_head(tmp_path_factory):
    """A Ray head on localhost (`ray start --head --block`), stopped by SIGTERM at the end."""
    port = _free_port()
    log = open(tmp_path_factory.mktemp("ray_head") / "head.log", "w")
    head = subprocess.Popen(
        [str(Path(sys.executable).parent / "ray"), "start", "--head", "--block",
         f"--port={port}", "--node-ip-address=127.0.0.1", "--num-cpus=2",
         "--include-dashboard=false", "--disable-usage-stats"],
        stdout=log, stderr=subprocess.STDOUT, env=TOKEN_AUTH)
    address = f"127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and head.poll() is None:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.2)
    try:
        assert head.poll() is None, "ray start --head failed"
        yield address
    finally:
        head.send_signal(signal.SIGTERM)        # ray start --block stops what it started
        head.wait(timeout=60)
        log.close()


@pytest.fixture(scope="module")
def local_ray():
    """The embedded local Ray of the campaign command, 2 workers, shared by this module."""
    with ray_session(address=None, workers=2) as window:
        yield window


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("campaign") / "quick.yaml", CAMPAIGN)


def _run(local_ray, path, out, **kwargs):
    return run_campaign(load_campaign(path), out, window=local_ray, progress=False, **kwargs)


@pytest.fixture(scope="module")
def local_run(local_ray, campaign_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("local") / "out"
    _run(local_ray, campaign_file, out)
    return out


@pytest.fixture(scope="module")
def resumed_run(local_ray, campaign_file, ray_head, tmp_path_factory):
    """The campaign command on the Ray head (--address), killed (SIGKILL) once a run has
    finished, then resumed."""
    out = tmp_path_factory.mktemp("resumed") / "out"
    first = _campaign_process(campaign_file, "--address", ray_head, "--out", out)
    deadline = time.monotonic() + 600   # a loaded machine: the first run may take minutes
    while time.monotonic() < deadline and first.poll() is None \
            and not list(out.glob("runs/*/result.json")):
        time.sleep(0.1)
    first.kill()
    output, _ = first.communicate()
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("runs/*/result.json")}
    assert 1 <= len(finished) < 4 and not (out / "runs.csv").exists(), output
    _run(local_ray, campaign_file, out, resume=True)
    return out, finished


def test_four_run_campaign_on_a_local_ray_with_two_workers(local_run):
    rows = _rows(local_run)
    assert [r["index"] for r in rows] == ["0", "1", "2", "3"]
    summary = json.loads((local_run / "summary.json").read_text())
    assert summary["runs"] == 4 and summary["throughput"]["workers"] == 2
    assert summary["successes"] == sum(r["success"] == "True" for r in rows)
    for r in rows:             # every dispersed value is the one in the run's scenario file
        scenario = yaml.safe_load((local_run / "runs" / r["index"] / "scenario.yaml").read_text())
        assert float(r["truth.mass_scale"]) == scenario["truth"]["mass_scale"]
        assert int(r["environment.turbulence.seed"]) == \
            scenario["environment"]["turbulence"]["seed"]
        assert r["terminated_reason"] == "timeout" and float(r["flight_time_s"]) == 3.0
    assert len({r["environment.turbulence.seed"] for r in rows}) == 4
    for name in ("campaign.yaml", "report.md", "landing.png", "miss_cdf.png",
                 "miss_vs_inputs.png"):
        assert (local_run / name).stat().st_size > 0
    assert "./scripts/fly --scenario" in (local_run / "report.md").read_text()
    assert not list(local_run.glob("runs/*/bag"))      # only failed runs keep their bag


def test_resume_after_the_campaign_is_killed_joins_a_ray_head(resumed_run):
    out, finished = resumed_run
    assert [r["index"] for r in _rows(out)] == ["0", "1", "2", "3"]
    for name, mtime in finished.items():    # finished runs were skipped, not flown again
        assert (out / "runs" / name / "result.json").stat().st_mtime_ns == mtime


def test_the_same_campaign_twice_gives_identical_rows(local_run, resumed_run):
    assert _deterministic(_rows(local_run)) == _deterministic(_rows(resumed_run[0]))


def test_a_run_flown_again_with_fly_matches_its_row(local_run, tmp_path):
    row = _rows(local_run)[2]
    out = tmp_path / "again"
    assert fly_main(["--scenario", str(local_run / "runs" / "2" / "scenario.yaml"), "--quiet",
                     "--no-report", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    stored = json.loads((local_run / "runs" / "2" / "summary.json").read_text())
    figures = {k: v for k, v in flatten(summary).items() if k not in VARYING}
    assert figures == {k: v for k, v in flatten(stored).items() if k not in VARYING}
    assert all(row[k] == ("" if v is None else str(v)) for k, v in figures.items())


def test_the_bare_engine_gives_the_rows_of_the_graph(local_ray, local_run, campaign_file,
                                                     tmp_path):
    out = tmp_path / "bare"
    summary = _run(local_ray, campaign_file, out, engine="bare")
    assert summary["engine"] == "bare"
    assert _deterministic(_rows(out)) == _deterministic(_rows(local_run))


FAILING = {**CAMPAIGN, "runs": 2, "dispersions": {
    "plant.initial.alpha_deg": {"dist": "list", "values": [5.0, 85.0]}}}


@pytest.mark.parametrize("engine", ["bare", "graph"])
def test_a_failed_run_keeps_the_bag_of_its_one_flight(local_ray, tmp_path, engine):
    """The bag is written after the flight from the messages the run kept: no second flight,
    and the bag's recording is the flight the run's summary describes."""
    path = _write(tmp_path / "failing.yaml", FAILING)
    kept, none = tmp_path / "kept", tmp_path / "none"
    _run(local_ray, path, kept, engine=engine)
    _run(local_ray, path, none, engine=engine, keep_bags="none")
    assert _deterministic(_rows(kept)) == _deterministic(_rows(none))
    assert [r["success"] for r in _rows(kept)] == ["True", "False"]
    failed = kept / "runs" / "1"
    assert (failed / "bag" / "metadata.yaml").exists()
    log = (failed / "log.txt").read_text()
    assert "its bag written from its flight" in log and "flown again" not in log
    assert not (kept / "runs" / "0" / "bag").exists() and not list(none.glob("runs/*/bag"))
    summary = json.loads((failed / "summary.json").read_text())
    assert summary["terminated_reason"] == "diverged"           # at once: alpha 85 deg
    recording = load_recording(failed / "bag")
    assert recording.counts == summary["message_counts"] == {TOPICS["diagnostics_plant"].name: 1}
    assert recording.diagnostics["plant"][0][1]["terminated_reason"].startswith("diverged")


def _fly_task(monkeypatch, *args) -> dict:
    """fly_task with sys.stdout and sys.stderr writing to file descriptors 1 and 2, as in a Ray
    worker (the task captures its run's log at the descriptors; pytest's streams bypass them),
    and the discovery range it sets kept to the test."""
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE",
                       os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"))
    saved = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = open(1, "w", closefd=False), open(2, "w", closefd=False)
    try:
        return fly_task(*args)
    finally:
        sys.stdout, sys.stderr = saved


def _task_bag(result: dict, bag_dir: Path) -> Path:
    """The bag files a run's task sends back (fly_task's "bag"), written into bag_dir."""
    for name, data in result["bag"].items():
        (bag_dir / name).parent.mkdir(parents=True, exist_ok=True)
        (bag_dir / name).write_bytes(data)
    return bag_dir


@pytest.mark.parametrize("engine", ["bare", "graph"])
def test_a_failed_flight_sends_back_the_bag_of_its_flight(tmp_path, engine, monkeypatch):
    """fly_task (no Ray): a 2 s guided flight failing its 1 m miss criterion sends back the bag
    written from the messages it kept: every topic it sent, the first plan included."""
    text = scenario_text(load_scenario(None, ["simulation.duration_s=2"]))
    result = _fly_task(monkeypatch, 7, text, engine, {"miss_distance_m": 1.0}, "failed")
    assert result["error"] == "" and "its bag written from its flight" in result["log"]
    assert "flown again" not in result["log"]
    recording = load_recording(_task_bag(result, tmp_path / "bag"))
    assert recording.counts == result["summary"]["message_counts"]
    assert recording.counts[TOPICS["odometry"].name] == 201 and len(recording.plans) == 1


def test_a_run_that_kept_no_bag_is_flown_again_for_it(tmp_path, monkeypatch):
    """A flight that raises keeps no messages: fly_task flies it a second time with its bag,
    and records the first flight's error."""
    import wires_bringup.campaign.task as task
    calls = []

    def raising_first(scenario, run_dir, engine, bag, bag_when=None):
        calls.append(bag)
        if len(calls) == 1:
            raise RuntimeError("the first flight fails")
        return real(scenario, run_dir, engine, bag, bag_when)

    real = task.fly_run
    monkeypatch.setattr(task, "fly_run", raising_first)
    text = scenario_text(load_scenario(None, ["simulation.duration_s=1"]))
    result = _fly_task(monkeypatch, 3, text, "bare", {"miss_distance_m": 1.0}, "failed")
    assert calls == [False, True] and "flown again for its bag" in result["log"]
    assert "the first flight fails" in result["error"]
    assert load_recording(_task_bag(result, tmp_path / "bag")).counts[
        TOPICS["odometry"].name] == 101


def test_a_second_flight_for_the_bag_must_repeat_the_first():
    first = {"miss_distance_m": 12.5, "wall_time_s": 3.0, "real_time_factor": 10.0,
             "guidance": {"replans": 17, "replan_wall_s": {"median": 0.15, "max": 0.4}}}
    clock_only = {**first, "wall_time_s": 4.0, "real_time_factor": 7.5,
                  "guidance": {"replans": 17, "replan_wall_s": {"median": 0.2, "max": 0.5}}}
    assert bag_flight_difference(first, clock_only) == ""
    assert "differs" in bag_flight_difference(first, {**first, "miss_distance_m": 12.5000001})
    assert "differs" in bag_flight_difference(
        first, {**first, "guidance": {**first["guidance"], "replans": 18}})
    assert "differs" in bag_flight_difference(first, None)
    assert bag_flight_difference(None, None) == ""


def test_failing_and_timed_out_runs_are_recorded_and_the_campaign_completes(local_ray,
                                                                            tmp_path):
    out = tmp_path / "failing"
    summary = _run(local_ray, _write(tmp_path / "failing.yaml", FAILING), out)
    rows = _rows(out)
    assert rows[0]["success"] == "True" and rows[1]["success"] == "False"
    assert rows[1]["terminated_reason"] == "diverged" and "no_divergence" in rows[1]["failed"]
    assert (out / "runs" / "1" / "bag" / "metadata.yaml").exists()   # a failed run's bag
    assert not (out / "runs" / "0" / "bag").exists()
    assert summary["failures"]["no_divergence"] == 1
    # a run past its wall timeout is cancelled (its worker killed: this test comes last) and
    # recorded as error, with its log
    slow = {**CAMPAIGN, "runs": 1, "run_timeout_s": 0.5,      # a flight of some seconds
            "set": {**CAMPAIGN["set"], "simulation.duration_s": 120.0}}
    out = tmp_path / "slow"
    summary = _run(local_ray, _write(tmp_path / "slow.yaml", slow), out)
    (row,) = _rows(out)
    assert row["terminated_reason"] == "error" and "wall timeout" in row["error"]
    assert "cancelled" in (out / "runs" / "0" / "log.txt").read_text()
    assert summary["failures"]["error"] == 1 and summary["success_rate"] == 0.0
