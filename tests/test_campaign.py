"""Dispersion campaigns end to end on Ray: short flights (3 s, guidance law hold).

One embedded local Ray with 2 workers (the command's default, here held by the test process and
shared by its campaigns) flies a 4-run campaign; a Ray head started here (`ray start --head`)
is joined with --address by a campaign process that is killed mid-way; the campaign resumed
gives the same rows as the uninterrupted one; a re-flown run matches its row; failing and
timed-out runs are recorded while the campaign completes; the bare engine gives the graph's rows
and flies a failed run again for its bag.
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
from wires_bringup.campaign.task import bag_flight_difference
from wires_bringup.fly import main as fly_main
from wires_msgs.scenario import DEFAULT_SCENARIO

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
def test_a_failed_run_is_flown_again_for_its_bag(local_ray, tmp_path, engine):
    path = _write(tmp_path / "failing.yaml", FAILING)
    kept, none = tmp_path / "kept", tmp_path / "none"
    _run(local_ray, path, kept, engine=engine)
    _run(local_ray, path, none, engine=engine, keep_bags="none")
    assert _deterministic(_rows(kept)) == _deterministic(_rows(none))
    assert [r["success"] for r in _rows(kept)] == ["True", "False"]
    assert (kept / "runs" / "1" / "bag" / "metadata.yaml").exists()
    assert "flown again for its bag" in (kept / "runs" / "1" / "log.txt").read_text()
    assert not (kept / "runs" / "0" / "bag").exists() and not list(none.glob("runs/*/bag"))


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
