"""`./scripts/fly`: fly a scenario through the whole node graph, record it, summarize it.

Runs plant, actuators, controller, guidance and recorder in one process (lockstep, the default)
or as separate processes (--processes), shows a progress bar (simulated time, altitude, distance
to the target, real-time factor), and writes the run folder: `bag/` (rosbag2-style MCAP
recording of every contract topic), `summary.json`, node logs (processes) and `report/`.
"""
import argparse
import json
import math
from datetime import datetime
from pathlib import Path
import sys
import time

from tqdm import tqdm

from wires_bringup.graph import NODE_NAMES, run_graph
from wires_msgs.recording import load_recording
from wires_bringup.run_context import RunContext
from wires_bringup.summary import summarize
from wires_msgs.scenario import DEFAULT_SCENARIO, ScenarioError, load_scenario, scenario_text

REPO_ROOT = DEFAULT_SCENARIO.parents[1]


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


def fly(scenario, out_dir: Path, processes=False, progress=True, report=True, events=()) -> dict:
    """Run the full graph on a loaded scenario; returns the summary written to summary.json.
    events: node kills/restarts of a processes run (wires_bringup.graph.NodeEvent)."""
    context = RunContext.from_scenario(scenario)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "scenario.yaml").write_text(scenario_text(scenario))
    bar = ProgressBar(context, scenario.simulation.duration_s, progress)
    started = time.perf_counter()
    try:
        result = run_graph(scenario, nodes=NODE_NAMES, processes=processes, out_dir=out_dir,
                           progress=bar, events=events)
    finally:
        bar.close()
    wall = result.wall_time_s or (time.perf_counter() - started)
    recording = load_recording(result.bag_dir)
    summary = summarize(recording, context.goal, result.terminated_reason, wall)
    summary["mode"] = result.mode
    summary["ros_domain_id"] = result.domain_id
    summary["scenario"] = str(scenario.source)
    summary["overrides"] = list(scenario.overrides)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if report:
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
    out_dir = Path(args.out) if args.out else default_run_dir(args.scenario)
    print(f"fly: scenario {scenario.source}, run folder {out_dir}, "
          f"{'processes' if args.processes else 'one process'}, {scenario.simulation.mode}")
    summary = fly(scenario, out_dir, processes=args.processes, progress=not args.quiet,
                  report=not args.no_report)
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
