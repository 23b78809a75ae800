"""One campaign run on a Ray worker: fly the scenario in a scratch folder and send back what the
driver stores (summary, error, log, the bag when kept). Imports only what a flight needs."""
from __future__ import annotations

import contextlib
import gc
import json
import os
from pathlib import Path
import socket
import sys
import tempfile
import time
import traceback

from wires_bringup.campaign.engine import fly_run
from wires_bringup.campaign.results import WALL_CLOCK_COLUMNS, flatten
from wires_bringup.campaign.spec import Criteria

LOG_TAIL_BYTES = 200_000        # a run's log sent back at most (its end)


@contextlib.contextmanager
def _captured_output(path: Path):
    """The process's stdout and stderr (Python and C level, e.g. rclpy's logger) into a file."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(path, "w") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _bag_files(bag_dir: Path) -> dict:
    return {str(p.relative_to(bag_dir)): p.read_bytes() for p in sorted(bag_dir.rglob("*"))
            if p.is_file()}


def fly_task(index: int, scenario_text: str, engine: str, criteria: dict, keep_bags: str) -> dict:
    """Fly run `index` (its scenario file's text) and return its result for the driver.

    Either engine writes a bag only for a run whose bag is kept: with keep_bags "failed" a
    failed run's bag is written after its flight from the messages the run kept. A run that
    kept none (it raised before its summary, or its bag could not be written) is flown a
    second time with its bag (the flight is deterministic; a second flight that differs from
    the first is an error)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    started, cpu_started = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="wires_campaign_") as scratch:
        scratch = Path(scratch)
        (scratch / "scenario.yaml").write_text(scenario_text)
        with _captured_output(scratch / "log.txt"):
            bagged = keep_bags == "all"
            failures = Criteria(**criteria).failures
            bag_when = (lambda summary: bool(failures(summary))) if keep_bags == "failed" else None
            summary, error = _fly(scratch, "run", engine, bagged, bag_when)
            failed = failures(None if error else summary)
            keep = keep_bags == "all" or (keep_bags == "failed" and failed)
            run_dir = scratch / "run"
            if keep and not bagged and summary is not None and (run_dir / "bag").is_dir():
                print(f"campaign: run {index} failed: its bag written from its flight",
                      file=sys.stderr)
            elif keep and not bagged:
                print(f"campaign: run {index} failed and kept no bag: flown again for its bag",
                      file=sys.stderr)
                again, _ = _fly(scratch, "run_with_bag", engine, True)
                error = error or bag_flight_difference(summary, again)
                run_dir = scratch / "run_with_bag"
        bag_dir = run_dir / "bag"
        log = (scratch / "log.txt").read_bytes()[-LOG_TAIL_BYTES:].decode(errors="replace")
        return {"index": index, "summary": summary, "error": error.strip().splitlines()[-1]
                if error else "", "log": log, "run_wall_time_s": time.perf_counter() - started,
                "run_cpu_time_s": time.process_time() - cpu_started,
                "worker_host": socket.gethostname(),
                "bag": _bag_files(bag_dir) if keep and bag_dir.is_dir() else {}}


def _fly(scratch: Path, name: str, engine: str, bag: bool, bag_when=None) -> tuple:
    """(summary or None, error traceback or "") of the scenario in `scratch` flown into
    scratch/name (fly_run's bag and bag_when)."""
    from wires_msgs.scenario import load_scenario
    try:
        return fly_run(load_scenario(scratch / "scenario.yaml"), scratch / name, engine, bag,
                       bag_when), ""
    except Exception:       # a crashed run is a result: recorded as error
        error = traceback.format_exc()
        print(error, file=sys.stderr)
        return None, error
    finally:
        gc.unfreeze()       # the graph froze its set-up objects: let them go


def bag_flight_difference(first, second) -> str:
    """"" when a second flight (for the bag) repeats the first (its summary, None if it
    crashed) in every runs.csv figure but the wall-clock ones, else the error to record."""
    def figures(summary):
        return json.dumps({k: v for k, v in flatten(summary).items()
                           if k not in WALL_CLOCK_COLUMNS}, sort_keys=True)
    if first is None or second is None:
        same = first is None and second is None
    else:
        same = figures(first) == figures(second)
    if same:
        return ""
    message = "error: the run flown again for its bag differs from its first flight"
    print(message, file=sys.stderr)
    return message
