"""The campaign's runs as Ray tasks: one flight per task, each in its own worker process.

Local by default (an embedded Ray with one worker per core, started and stopped here); with an
address it joins a running cluster (`ray start --head` / `ray start --address=...`). The driver
keeps at most one task per worker in flight, so a task starts when it is submitted and its wall
timeout counts from then; a run past `run_timeout_s`, or one whose worker dies, is recorded as
`error` and the campaign goes on. Tasks send back the summary, the log and, when kept, the
bag: the output folder lives on the driver's machine only. Ctrl-C cancels the runs in flight,
writes what has finished and stops the local Ray; `--resume` flies only the missing runs.
"""
from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
import sys
import time

import yaml
from tqdm import tqdm

from wires_bringup.campaign.engine import DEFAULT_ENGINE, KEEP_BAGS
from wires_bringup.campaign.fields import CampaignError
from wires_bringup.campaign.report import write_report
from wires_bringup.campaign.results import load_records, row, save_record, write_csv
from wires_bringup.campaign.sampling import plan_runs
from wires_bringup.campaign.spec import CampaignSpec
from wires_bringup.campaign.statistics import campaign_summary
from wires_bringup.campaign.task import fly_task

CAMPAIGN_FILE = "campaign.yaml"
POLL_S = 0.5


@contextlib.contextmanager
def ray_session(address=None, workers=None):
    """Ray for the block: an embedded local one (`workers` CPUs, default one per core) or the
    cluster at `address`; yields the number of runs to keep in flight; stops or leaves it."""
    import ray
    try:
        yield _connect(address, workers)
    finally:
        ray.shutdown()


def _connect(address, workers) -> int:
    import ray
    common = {"log_to_driver": False, "logging_level": "warning"}
    if address:
        ray.init(address=address, **common)
        slots = int(ray.cluster_resources().get("CPU", 1))
        return max(1, min(workers or slots, slots))
    cpus = workers or os.cpu_count() or 1
    ray.init(address="local", num_cpus=cpus, include_dashboard=False, **common)
    return cpus


def _prepare_folder(spec: CampaignSpec, out_dir: Path, resume: bool, plan: list):
    """campaign.yaml and every run's scenario.yaml; a resumed campaign must be the same one."""
    resolved = spec.resolved()
    existing = out_dir / CAMPAIGN_FILE
    if existing.exists():
        if not resume:
            raise CampaignError(f"--out {out_dir}: holds a campaign already (--resume continues "
                                "it, or choose another folder)")
        before = yaml.safe_load(existing.read_text())
        same = {k: v for k, v in before.items() if k != "runs"} == \
            {k: v for k, v in resolved.items() if k != "runs"}
        if not same:
            raise CampaignError(f"--resume: {existing} is a different campaign (only runs may "
                                "change)")
    out_dir.mkdir(parents=True, exist_ok=True)
    existing.write_text(yaml.safe_dump(resolved, sort_keys=False))
    for index, _seed, _values, text in plan:
        path = out_dir / "runs" / str(index) / "scenario.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


def _store(out_dir: Path, plan_entry, result: dict) -> dict:
    """Write a finished run's files; its record (result.json) last."""
    index, seed, values, _text = plan_entry
    run_dir = out_dir / "runs" / str(index)
    summary = result.get("summary")
    if summary is not None:
        summary["scenario"] = str(run_dir / "scenario.yaml")
        (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if result.get("log"):
        (run_dir / "log.txt").write_text(result["log"])
    for name, data in result.get("bag", {}).items():
        path = run_dir / "bag" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    record = {"index": index, "seed": seed, "values": values, "summary": summary,
              "error": result.get("error", ""),
              "run_wall_time_s": result.get("run_wall_time_s"),
              "run_cpu_time_s": result.get("run_cpu_time_s"),
              "worker_host": result.get("worker_host", "")}
    save_record(run_dir, record)
    return record


class _Progress:
    """Runs done/total, success so far, ETA."""

    def __init__(self, spec, records, enabled):
        self.criteria = spec.criteria
        self.ok = sum(1 for r in records.values() if not self.criteria.failures(
            None if r.get("error") else r["summary"]))
        self.done = len(records)
        self.bar = tqdm(total=spec.runs, initial=self.done, unit="run", disable=not enabled,
                        dynamic_ncols=True, file=sys.stderr)
        self._postfix()

    def _postfix(self):
        rate = f"{100.0 * self.ok / self.done:.0f}%" if self.done else "-"
        self.bar.set_postfix_str(f"success {self.ok}/{self.done} ({rate})")

    def add(self, record):
        self.done += 1
        self.ok += not self.criteria.failures(None if record.get("error") else record["summary"])
        self._postfix()
        self.bar.update(1)

    def close(self):
        self.bar.close()


def finish(spec: CampaignSpec, out_dir: Path, records: dict, throughput: dict, engine: str) -> dict:
    """runs.csv, summary.json and report.md of the finished runs."""
    records = [records[i] for i in sorted(records)]
    write_csv(out_dir / "runs.csv", [row(r, spec.criteria) for r in records],
              list(spec.dispersions))
    summary = campaign_summary(spec, records, throughput, engine)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_report(out_dir, spec, records, summary)
    return summary


def run_campaign(spec: CampaignSpec, out_dir: Path, workers=None, address=None, resume=False,
                 keep_bags="failed", engine=DEFAULT_ENGINE, progress=True, window=None) -> dict:
    """Fly the campaign's missing runs; returns summary.json (`interrupted` set on Ctrl-C).
    window: runs in flight on a Ray session the caller holds (ray_session); None starts (or
    joins, with `address`) Ray for this campaign alone."""
    if keep_bags not in KEEP_BAGS:
        raise ValueError(f"keep_bags: {keep_bags!r} is not one of {list(KEEP_BAGS)}")
    plan = plan_runs(spec)
    _prepare_folder(spec, out_dir, resume, plan)
    records = load_records(out_dir / "runs") if resume else {}
    records = {i: r for i, r in records.items() if i < spec.runs}
    todo = [entry for entry in plan if entry[0] not in records]
    with contextlib.ExitStack() as stack:
        if window is None:
            window = stack.enter_context(ray_session(address, workers))
        flown, wall, interrupted = _fly(spec, out_dir, todo, records, window, keep_bags, engine,
                                        progress)
    if resume and (out_dir / "summary.json").exists():    # earlier sessions of this campaign
        before = json.loads((out_dir / "summary.json").read_text())["throughput"]
        flown, wall = flown + before["flights"], wall + before["wall_time_s"]
    throughput = {"flights": flown, "wall_time_s": wall, "workers": window,
                  "flights_per_hour": 3600.0 * flown / wall if wall > 0 else None}
    summary = finish(spec, out_dir, records, throughput, engine)
    if interrupted:
        summary["interrupted"] = True
    return summary


def _fly(spec, out_dir, todo, records, window, keep_bags, engine, progress) -> tuple:
    """Keep `window` runs in flight until every run of `todo` is recorded in `records`;
    (runs flown, wall time, interrupted)."""
    import ray
    task = ray.remote(num_cpus=1, max_retries=0)(fly_task)
    bar = _Progress(spec, records, progress)
    in_flight, flown, interrupted = {}, 0, False
    started = time.perf_counter()
    criteria = spec.criteria.to_dict()
    try:
        while todo or in_flight:
            while todo and len(in_flight) < window:
                entry = todo.pop(0)
                ref = task.remote(entry[0], entry[3], engine, criteria, keep_bags)
                in_flight[ref] = (entry, time.perf_counter())
            ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_S)
            now = time.perf_counter()
            for ref in list(in_flight):
                entry, submitted = in_flight[ref]
                if ref in ready:
                    try:
                        result = ray.get(ref)
                    except Exception as error:     # the worker died (crash, kill)
                        result = {"error": f"worker failed: {type(error).__name__}: "
                                  f"{str(error).strip().splitlines()[0] if str(error) else ''}",
                                  "log": str(error)}
                elif now - submitted > spec.run_timeout_s:
                    ray.cancel(ref, force=True)
                    result = {"error": f"exceeded the per-run wall timeout of "
                              f"{spec.run_timeout_s:g} s (cancelled)",
                              "log": f"run {entry[0]} cancelled after {now - submitted:.1f} s "
                              f"of wall time (run_timeout_s {spec.run_timeout_s:g})\n",
                              "run_wall_time_s": now - submitted}
                else:
                    continue
                del in_flight[ref]
                records[entry[0]] = _store(out_dir, entry, result)
                flown += 1
                bar.add(records[entry[0]])
    except KeyboardInterrupt:
        interrupted = True
        for ref in in_flight:
            ray.cancel(ref, force=True)
    finally:
        bar.close()
    return flown, time.perf_counter() - started, interrupted
