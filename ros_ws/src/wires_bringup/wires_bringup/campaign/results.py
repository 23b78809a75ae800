"""Run records and runs.csv: one row per run (index, seed, outcome, dispersed values, every
summary figure, wall time, worker host).

A record is what a finished run leaves in runs/<i>/result.json:
    {"index", "seed", "values": {field: value}, "summary": summary.json or None,
     "error": message or "", "run_wall_time_s", "run_cpu_time_s" (the worker process's CPU
     time: below the wall time when the machine's other load takes the cores), "worker_host"}
"""
from __future__ import annotations

import csv
import json
import os
from pathlib import Path

from wires_bringup.campaign.spec import ERROR, Criteria

RESULT_FILE = "result.json"
HEAD_COLUMNS = ("index", "seed", "success", "failed", "terminated_reason")
TAIL_COLUMNS = ("run_wall_time_s", "run_cpu_time_s", "worker_host", "error")
# summary.json keys that are bookkeeping, not figures of the flight
NOT_FIGURES = ("terminated_reason", "message_counts", "mode", "ros_domain_id", "scenario",
               "overrides")
# columns that depend on the wall clock (everything else is a function of the run's scenario)
WALL_CLOCK_COLUMNS = ("wall_time_s", "real_time_factor", "guidance.replan_wall_s.median",
                      "guidance.replan_wall_s.max", "run_wall_time_s", "run_cpu_time_s")


def flatten(summary: dict, prefix="", skip=NOT_FIGURES) -> dict:
    """summary.json figures as flat columns ('tracking.alpha.rms_deg'); north/east pairs
    ('final_north_east_m') become two columns ('final_north_m', 'final_east_m'). skip: the
    top-level keys left out (bookkeeping; () keeps every key)."""
    flat = {}
    for key, value in summary.items():
        if not prefix and key in skip:
            continue
        name = prefix + key
        if isinstance(value, dict):
            flat.update(flatten(value, name + ".", skip))
        elif isinstance(value, list) and name.endswith("_north_east_m") and len(value) == 2:
            stem = name[:-len("_north_east_m")]
            flat[f"{stem}_north_m"], flat[f"{stem}_east_m"] = value
        else:
            flat[name] = value
    return flat


def outcome(record: dict, criteria: Criteria) -> tuple:
    """(success, failed criteria) of a run record."""
    failed = criteria.failures(record["summary"] if not record.get("error") else None)
    return not failed, failed


def row(record: dict, criteria: Criteria) -> dict:
    summary = record["summary"] if not record.get("error") else None
    success, failed = outcome(record, criteria)
    values = {"index": record["index"], "seed": record["seed"], "success": success,
              "failed": ";".join(failed),
              "terminated_reason": summary["terminated_reason"] if summary else ERROR}
    values.update(record["values"])
    values.update(flatten(summary) if summary else {})
    values.update({key: record.get(key, "") for key in TAIL_COLUMNS})
    return values


def columns(rows: list, dispersed: list) -> list:
    """Column order: head, dispersed fields, figures (first seen), tail."""
    fixed = set(HEAD_COLUMNS) | set(TAIL_COLUMNS) | set(dispersed)
    figures = []
    for values in rows:
        figures += [key for key in values if key not in fixed and key not in figures]
    return [*HEAD_COLUMNS, *dispersed, *figures, *TAIL_COLUMNS]


def write_csv(path: Path, rows: list, dispersed: list):
    """runs.csv (rows sorted by index); floats at full precision, None as empty."""
    rows = sorted(rows, key=lambda r: r["index"])
    names = columns(rows, dispersed)
    temporary = path.with_suffix(".tmp")
    with open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=names)
        writer.writeheader()
        for values in rows:
            writer.writerow({k: "" if values.get(k) is None else values.get(k, "") for k in names})
    os.replace(temporary, path)


def read_csv(path: Path) -> list:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def save_record(run_dir: Path, record: dict):
    """runs/<i>/result.json, written atomically: its presence marks the run finished."""
    run_dir.mkdir(parents=True, exist_ok=True)
    temporary = run_dir / (RESULT_FILE + ".tmp")
    temporary.write_text(json.dumps(record, indent=1) + "\n")
    os.replace(temporary, run_dir / RESULT_FILE)


def load_records(runs_dir: Path) -> dict:
    """{index: record} of the finished runs under runs/."""
    records = {}
    if runs_dir.is_dir():
        for path in runs_dir.glob(f"*/{RESULT_FILE}"):
            record = json.loads(path.read_text())
            records[record["index"]] = record
    return records
