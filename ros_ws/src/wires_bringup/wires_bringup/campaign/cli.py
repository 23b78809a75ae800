"""`./scripts/campaign CAMPAIGN.yaml`: fly a dispersion campaign on Ray and write its folder.

The folder (default runs/campaign_<time>_<name>): campaign.yaml (as run), runs/<i>/ (each
run's scenario.yaml, summary.json, log, bag of a failed run), runs.csv, summary.json,
report.md and its figures. Exit code 0 when every run finished, 2 on a bad campaign file,
130 when interrupted.
"""
from __future__ import annotations

import argparse
from datetime import datetime
from pathlib import Path
import signal
import sys

from wires_bringup.campaign.engine import DEFAULT_ENGINE, ENGINES, KEEP_BAGS
from wires_bringup.campaign.fields import CampaignError
from wires_bringup.campaign.spec import load_campaign
from wires_msgs.scenario import DEFAULT_SCENARIO

def parse_args(argv):
    parser = argparse.ArgumentParser(prog="campaign", description=__doc__.splitlines()[0])
    parser.add_argument("campaign", help="campaign YAML (e.g. scenarios/campaign_dispersed.yaml)")
    parser.add_argument("--runs", type=int, help="number of runs (default: the file's)")
    parser.add_argument("--out", help="output folder (default runs/campaign_<time>_<name>)")
    parser.add_argument("--workers", type=int, help="runs in parallel (default: one per core; "
                        "with --address, the cluster's CPUs)")
    parser.add_argument("--address", help="join a running Ray cluster (e.g. 10.0.0.5:6379); "
                        "default: an embedded local Ray")
    parser.add_argument("--resume", action="store_true",
                        help="continue the campaign in --out, skipping finished runs")
    parser.add_argument("--keep-bags", choices=KEEP_BAGS, default="failed",
                        help="recordings kept in runs/<i>/bag (default: failed runs)")
    parser.add_argument("--engine", choices=ENGINES, default=DEFAULT_ENGINE,
                        help="graph: the node graph in one process (lockstep, the reference); "
                        "bare: the same core objects without ROS")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser.parse_args(argv)


def _fmt(value, scale=1.0) -> str:
    return "-" if value is None else f"{scale * value:.1f}"


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        if args.workers is not None and args.workers < 1:
            raise CampaignError(f"--workers: {args.workers} must be >= 1")
        spec = load_campaign(args.campaign, runs=args.runs)
        from wires_bringup.campaign.sampling import plan_runs
        plan_runs(spec)                # every run's scenario is valid before anything starts
    except CampaignError as error:
        print(f"campaign: bad campaign: {error}", file=sys.stderr)
        return 2
    stamp = datetime.now().strftime("%Y%m%d_%H%M%S")
    out_dir = Path(args.out) if args.out else (
        DEFAULT_SCENARIO.parents[1] / "runs" / f"campaign_{stamp}_{Path(args.campaign).stem}")
    from wires_bringup.campaign.orchestrate import run_campaign
    signal.signal(signal.SIGTERM, _interrupt)
    print(f"campaign: {spec.source.name}: {spec.runs} runs of {spec.scenario_file.name}, "
          f"{len(spec.dispersions)} dispersed fields, engine {args.engine}, folder {out_dir}",
          file=sys.stderr)
    try:
        summary = run_campaign(spec, out_dir, workers=args.workers, address=args.address,
                               resume=args.resume, keep_bags=args.keep_bags, engine=args.engine,
                               progress=not args.quiet)
    except CampaignError as error:
        print(f"campaign: {error}", file=sys.stderr)
        return 2
    miss = summary["miss_distance_m"]
    low, high = summary["success_rate_wilson95"]
    rate = summary["success_rate"]
    print(f"campaign: {summary['runs']} runs, success {_fmt(rate, 100)} % (95 % Wilson "
          f"{100 * low:.1f}..{100 * high:.1f} %), CEP50 {_fmt(summary['cep50_m'])} m, "
          f"P90 miss {_fmt(miss['p90'])} m, "
          f"{_fmt(summary['throughput']['flights_per_hour'])} flights/h")
    print(f"campaign: {out_dir / 'summary.json'}, {out_dir / 'report.md'}")
    if summary.get("interrupted"):
        print("campaign: interrupted; --resume continues it", file=sys.stderr)
        return 130
    return 0
