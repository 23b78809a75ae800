"""`./scripts/fly`: fly a scenario through the whole node graph, record it, summarize it.

Runs plant, actuators, controller, guidance and recorder in one process (lockstep, the default)
or as separate processes (--processes), shows a progress bar (simulated time, altitude, distance
to the target, real-time factor), and writes the run folder: `bag/` (rosbag2-style MCAP
recording of every contract topic), `summary.json`, node logs (processes) and `report/`.
`--engine bare` flies the same core objects without ROS (wires_bringup.bare: the graph's flight
bit for bit, lockstep only). The bag is optional for the bare engine and the graph in one
process (`--no-bag`: the recording kept in memory for the summary; no bag, no report). Before the
flight the pre-flight stability check (wires_control.analysis.preflight) prints its warnings;
summary.json records it as `preflight`.

    summary = fly(scenario, run_dir, engine="graph" | "bare")      # the Python API
"""
import argparse
import json
import math
from datetime import datetime
from pathlib import Path
import shutil
import sys
import time

from tqdm import tqdm

from wires_msgs.recording import load_recording
from wires_bringup.run_context import RunContext, flight_goal
from wires_bringup.summary import summarize
from wires_control.analysis.preflight import preflight_check
from wires_msgs.scenario import DEFAULT_SCENARIO, ScenarioError, load_scenario, scenario_text

REPO_ROOT = DEFAULT_SCENARIO.parents[1]
ENGINES = ("graph", "bare")


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="fly", description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(DEFAULT_SCENARIO),
                        help="scenario YAML (default: the thesis's return flight)")
    parser.add_argument("--out", help="run folder (default runs/<time>_<scenario>)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field, e.g. "
                        "control.omega_hz=0.8 (repeatable)")
    parser.add_argument("--realtime", action="store_true",
                        help="step on the wall clock instead of lockstep")
    parser.add_argument("--processes", action="store_true",
                        help="run every node as its own process")
    parser.add_argument("--engine", choices=ENGINES, default="graph",
                        help="graph: the ROS node graph (default); bare: the same core objects "
                        "by direct calls, no ROS (lockstep; the same flight bit for bit)")
    parser.add_argument("--no-bag", action="store_true",
                        help="keep no bag (summary.json only, no report; not with --processes)")
    parser.add_argument("--no-report", action="store_true", help="skip the PNG report")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser.parse_args(argv)


def default_run_dir(scenario_path) -> Path:
    stamp = datetime.now().strftime("%Y%m%d_%H%M%S")
    return REPO_ROOT / "runs" / f"{stamp}_{Path(scenario_path).stem}"


class ProgressBar:
    """tqdm bar over simulated time with altitude, distance to target and real-time factor."""

    def __init__(self, context: RunContext, duration_s: float, enabled: bool):
        self.context = context
        self.target_ne = context.target_ne
        self.bar = tqdm(total=round(duration_s), unit="sim s", disable=not enabled,
                        dynamic_ncols=True, bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s "
                        "[{elapsed}<{remaining}] {postfix}")
        self.started = time.perf_counter()

    def __call__(self, time_s, altitude_m, values):
        self.bar.update(max(0.0, time_s - self.bar.n))
        postfix = {"alt": f"{altitude_m / 1e3:.2f} km"}
        if "north_m" in values and "east_m" in values:
            distance = math.hypot(values["north_m"] - self.target_ne[0],
                                  values["east_m"] - self.target_ne[1])
            postfix["to target"] = f"{distance / 1e3:.2f} km"
        wall = time.perf_counter() - self.started
        if wall > 0:
            postfix["RTF"] = f"{time_s / wall:.1f}x"
        self.bar.set_postfix(postfix, refresh=False)

    def close(self):
        self.bar.close()


def _check_engine(engine, scenario, processes, events, bag=True):
    if engine not in ENGINES:
        raise ValueError(f"engine: {engine!r} not one of {list(ENGINES)}")
    if processes and not bag:
        raise ValueError("no bag: not with processes (the recorder process writes the bag)")
    if engine == "bare" and (processes or events or scenario.simulation.mode != "lockstep"):
        raise ValueError("engine bare: lockstep in one loop only (no processes, node events or "
                         "real time)")


def run_summary(scenario, result, preflight=None) -> dict:
    """summary.json of a run (a RunResult of either engine): from the recording kept as it flew
    (the bare loop, a run without a bag), or read back from the graph's bag; `preflight`: the
    scenario's preflight_check (run here when not given)."""
    recording = (result.recording if result.recording is not None
                 else load_recording(result.bag_dir))
    summary = summarize(recording, flight_goal(scenario), result.terminated_reason,
                        result.wall_time_s)
    summary["mode"] = result.mode
    summary["ros_domain_id"] = result.domain_id
    summary["scenario"] = str(scenario.source)
    summary["overrides"] = list(scenario.overrides)
    summary["preflight"] = preflight_check(scenario) if preflight is None else preflight
    return summary


def _write_bag_after(result, bag_dir: Path):
    """The run's bag from the messages it kept; a failure to write it is reported and leaves
    no new bag folder (the flight and its summary stand)."""
    existed = bag_dir.exists()
    try:
        result.write_bag(bag_dir)
    except Exception as error:
        if not existed:
            shutil.rmtree(bag_dir, ignore_errors=True)
        print(f"fly: error: the bag of the flight could not be written: {error!r}",
              file=sys.stderr)


def fly(scenario, out_dir: Path, processes=False, progress=True, report=True, events=(),
        engine="graph", bag=True, preflight=None, bag_when=None) -> dict:
    """Fly the full loop of a loaded scenario; returns the summary written to summary.json.
    engine "graph": the node graph (processes=True: every node its own process; events: node
    kills/restarts of a processes run, wires_bringup.graph.NodeEvent); "bare": the same cores
    by direct calls (wires_bringup.bare). The bag is written when `bag` (else the recording
    is kept in memory, in one process, and there is no report); without it, when
    bag_when(summary) is true, out_dir/bag is written after the flight from the messages the
    run kept (RunResult.write_bag: a campaign's failed run keeps its bag without a second
    flight).
    preflight: the scenario's preflight_check when already run (recorded as `preflight`)."""
    _check_engine(engine, scenario, processes, events, bag)
    if preflight is None:
        preflight = preflight_check(scenario)
    out_dir = Path(out_dir)
    context = RunContext.from_scenario(scenario)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "scenario.yaml").write_text(scenario_text(scenario))
    bar = ProgressBar(context, scenario.simulation.duration_s, progress)
    started = time.perf_counter()
    try:
        if engine == "bare":
            from wires_bringup.bare import run_bare
            result = run_bare(scenario, out_dir, progress=bar, bag=bag)
        else:
            from wires_bringup.graph import NODE_NAMES, run_graph
            result = run_graph(scenario, nodes=NODE_NAMES, processes=processes, out_dir=out_dir,
                               progress=bar, events=events, bag=bag)
    finally:
        bar.close()
    if not result.wall_time_s:
        result.wall_time_s = time.perf_counter() - started
    summary = run_summary(scenario, result, preflight)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if result.write_bag is not None and bag_when is not None and bag_when(summary):
        _write_bag_after(result, out_dir / "bag")
    if report and result.bag_dir:
        from wires_bringup.report import write_report
        write_report(out_dir)
    return summary


def main(argv=None):
    args = parse_args(argv)
    overrides = list(args.overrides)
    if args.realtime:
        overrides.append("simulation.mode=realtime")
    try:
        scenario = load_scenario(args.scenario, overrides)
    except (ScenarioError, FileNotFoundError) as error:
        print(f"fly: bad scenario: {error}", file=sys.stderr)
        return 2
    try:
        _check_engine(args.engine, scenario, args.processes, (), not args.no_bag)
    except ValueError as error:
        print(f"fly: {error}", file=sys.stderr)
        return 2
    preflight = preflight_check(scenario)
    for warning in preflight["warnings"]:
        print(f"fly: WARNING pre-flight check ({preflight['status']}): {warning}", file=sys.stderr)
    out_dir = Path(args.out) if args.out else default_run_dir(args.scenario)
    layout = "bare loop" if args.engine == "bare" else (
        "processes" if args.processes else "one process")
    print(f"fly: scenario {scenario.source}, run folder {out_dir}, {layout}, "
          f"{scenario.simulation.mode}")
    summary = fly(scenario, out_dir, processes=args.processes, progress=not args.quiet,
                  report=not args.no_report, engine=args.engine, bag=not args.no_bag,
                  preflight=preflight)
    if summary["ros_domain_id"] is None:
        print(f"fly: {summary['mode']}, no ROS")
    else:
        print(f"fly: ROS domain {summary['ros_domain_id']}, {summary['mode']}")
    for key in ("terminated_reason", "flight_time_s", "wall_time_s", "real_time_factor",
                "miss_distance_m", "final_heading_error_deg", "max_load_factor"):
        value = summary.get(key)
        print(f"  {key}: {value:.4g}" if isinstance(value, float) else f"  {key}: {value}")
    if not summary["recording_complete"]:
        print("fly: the run is INCOMPLETE: the recorder did not close its recording "
              "(read back from its last flushed chunk)", file=sys.stderr)
    print(f"fly: summary {out_dir / 'summary.json'}")
    return 0 if summary["terminated_reason"] in ("ground", "timeout") else 1


if __name__ == "__main__":
    sys.exit(main())
