"""`./scripts/bench plant|guidance|fly|campaign [--json]`: rates and ratios, never pass/fail."""
import argparse
import statistics
import sys
import time

import numpy as np

from wires_control.analysis.cli import print_result
from wires_msgs.scenario import ScenarioError


def bench_plant(args) -> dict:
    """Steps per second of the plant (step + outputs as the plant loop calls them), in process,
    at the scenario's loop rate; and, side by side in this run, the plant and JSBSim on the
    WIRES#015 aircraft and the rotating WGS-84 Earth, each step with its outputs
    (jsbsim_steps_per_s, ratio = ours / JSBSim's) and step only (jsbsim_aircraft:
    wires_plant.jsbsim_check.step_rates)."""
    from wires_plant.configure import build_plant
    from wires_plant.plant_loop import advance_of
    from wires_msgs.scenario import load_scenario
    scenario = load_scenario(args.scenario, args.overrides)
    dt = 1.0 / scenario.simulation.loop_rate_hz
    plant, _environment = build_plant(scenario)
    advance = advance_of(plant)
    surfaces = (np.zeros(3), np.zeros(3))
    rates = []
    for _repeat in range(args.repeats):
        started = time.perf_counter()
        for _ in range(args.steps):
            advance(dt, surfaces)
        rates.append(args.steps / (time.perf_counter() - started))
    steps_per_s = statistics.median(rates)
    result = {"steps_per_s": steps_per_s, "step_us": 1e6 / steps_per_s,
              "real_time_factor_plant_only": steps_per_s * dt,
              "loop_rate_hz": scenario.simulation.loop_rate_hz,
              "substeps": scenario.plant.integrator_substeps}
    from wires_plant.jsbsim_check import step_rates
    versus = step_rates(steps=args.steps, repeats=args.repeats)
    result.update({"jsbsim_steps_per_s": versus["jsbsim_steps_per_s"], "ratio": versus["ratio"],
                   "jsbsim_aircraft": {key: value for key, value in versus.items()}})
    return result


def bench_guidance(args) -> dict:
    """Re-plan wall time with the scenario's GA settings (default: the thesis's) and the
    predicted miss per plan; then the same re-plans with the GA stopped at --fitness-limit
    (guidance.fitness_limit), its figures under "fitness_limit" with the median's speed-up."""
    import dataclasses
    from wires_guidance.bench import run_benchmark
    from wires_guidance.configure import guidance_config
    from wires_msgs.scenario import load_scenario
    config = guidance_config(load_scenario(args.scenario, args.overrides))
    result = run_benchmark(n_replans=args.replans, config=config)
    limited = run_benchmark(n_replans=args.replans,
                            config=dataclasses.replace(config, fitness_limit=args.fitness_limit))
    limited = {key: limited[key] for key in ("replan_s", "predicted_miss_m", "heading_error_deg",
                                              "replan_each_s")}
    limited["value"] = args.fitness_limit
    limited["speedup"] = result["replan_s"]["median"] / limited["replan_s"]["median"]
    result["fitness_limit"] = limited
    return result


def _run_figures(run) -> dict:
    return {"real_time_factor": run.real_time_factor, "flight_time_s": run.final_time_s,
            "wall_time_s": run.wall_time_s, "steps_per_s": run.steps_per_s,
            "terminated_reason": run.terminated_reason, "mode": run.mode, "steps": run.steps,
            "step_us": 1e6 * run.wall_time_s / run.steps if run.steps else None,
            "step_cpu_us": (1e6 * run.cpu_time_s / run.steps
                            if run.steps and run.cpu_time_s is not None else None)}


def _flown(run, what: str) -> dict:
    """_run_figures of a run that flew; a failed run raises, naming it (its figures would mean
    nothing)."""
    if not run.ok or not run.steps:
        raise RuntimeError(f"bench fly: the {what} run failed: {run.terminated_reason!r}")
    if not run.wall_time_s > 0.0:
        raise RuntimeError(f"bench fly: the {what} run has no wall time (as processes: fewer "
                           "than two of the plant's diagnostics reached the harness)")
    return _run_figures(run)


def glue_ratio(graph_us: float, bare_us: float, floor_us: float) -> float:
    """What our own per-message code costs above rclpy's floor (the speed issue's measure)."""
    return (graph_us - bare_us) / floor_us


def layout_figures(rounds: list, pattern: dict) -> dict:
    """One layout's figures from its rounds [(bare, graph, floor) run figures]: those of the
    round with the median glue_ratio (`round`, its index; the lower middle of an even count),
    so that glue_ratio = (graph_us - bare_us) / floor_us holds for them, and every round's
    ratio (glue_ratio_runs)."""
    ratios = [glue_ratio(graph["step_us"], bare["step_us"], floor["step_us"])
              for bare, graph, floor in rounds]
    median = sorted(range(len(ratios)), key=ratios.__getitem__)[(len(ratios) - 1) // 2]
    bare, graph, floor = rounds[median]
    figures = dict(graph)
    figures.update({"graph_us": graph["step_us"], "bare_us": bare["step_us"],
                    "floor_us": floor["step_us"], "glue_ratio": ratios[median],
                    "glue_ratio_runs": ratios, "round": median, "floor": floor,
                    "pattern": pattern})
    if graph["step_cpu_us"] is not None:    # one process: its CPU time too (steadier when busy)
        figures["glue_ratio_cpu"] = glue_ratio(graph["step_cpu_us"], bare["step_cpu_us"],
                                               floor["step_cpu_us"])
    return figures


FLY_LAYOUTS = (("in_process", False), ("processes", True))


def bench_fly(args) -> dict:
    """The default flight through the graph in one process and as separate processes, through
    the bare loop, and rclpy's floor for the same message pattern in both layouts (run_graph's
    floor=True: the same topics, sizes, QoS, executor and processes, callbacks that only
    answer, for as many steps as the flight took). Per step [us]: graph_us, bare_us, floor_us
    and glue_ratio = (graph_us - bare_us) / floor_us, what our own per-message code costs above
    what rclpy costs anyway (in one process also glue_ratio_cpu, of the CPU time per step).

    --repeats rounds, each the bare loop, then graph and floor in one process, then as
    processes (this machine's speed drifts within minutes): each layout reports its median
    round (layout_figures), `bare` the bare run of the one-process median round. --breakdown:
    in_process.breakdown, the parts of the one-process step (wires_bringup.glue_breakdown)
    against the median round's floor."""
    import tempfile
    from wires_bringup.bare import run_bare
    from wires_bringup.graph import NODE_NAMES, message_pattern, run_graph
    from wires_msgs.scenario import load_scenario
    overrides = list(args.overrides)
    if args.duration_s:
        overrides.append(f"simulation.duration_s={args.duration_s}")
    scenario = load_scenario(args.scenario, overrides)
    if args.breakdown:
        from wires_bringup.glue_breakdown import check_scenario
        check_scenario(scenario)                 # before the rounds, not after
    count = max(1, args.repeats)
    rounds = {label: [] for label, _ in FLY_LAYOUTS}
    floor_scenario = None
    for repeat in range(count):
        _progress(f"round {repeat + 1}/{count}: bare loop")
        bare_run = run_bare(scenario)
        bare = _flown(bare_run, "bare")
        if floor_scenario is None:                    # as many steps as the flight
            floor_scenario = load_scenario(args.scenario, overrides + [
                f"simulation.duration_s={bare_run.final_time_s}"])
        for label, processes in FLY_LAYOUTS:
            _progress(f"round {repeat + 1}/{count}: graph and floor, {label}")
            flown = []
            for what, run_scenario, floor in (("graph", scenario, False),
                                              ("floor", floor_scenario, True)):
                with tempfile.TemporaryDirectory(prefix="wires_bench_") as out:
                    flown.append(_flown(run_graph(run_scenario, nodes=NODE_NAMES,
                                                  processes=processes, out_dir=out,
                                                  floor=floor), f"{label} {what}"))
            rounds[label].append((bare, *flown))
    result = {label: layout_figures(rounds[label],
                                    message_pattern(scenario, NODE_NAMES, not processes))
              for label, processes in FLY_LAYOUTS}
    bare = rounds["in_process"][result["in_process"]["round"]][0]
    if args.breakdown:
        from wires_bringup.glue_breakdown import breakdown
        _progress("breakdown: bare loop and graph in one process, with clocks")
        result["in_process"]["breakdown"] = breakdown(scenario,
                                                      result["in_process"]["floor_us"])
    return {"bare": bare, "steps": bare["steps"], "repeats": count, **result}


def _progress(text: str):
    print(f"bench: {text}", file=sys.stderr, flush=True)


def _campaign_throughput(spec, window, engine) -> tuple:
    """(flights per hour, CPU share, CPU seconds per flight) of one campaign of `spec` on the
    caller's Ray session; CPU share = the workers' CPU time / (wall time x runs in flight):
    below 1 when the machine's other load takes the cores from the workers."""
    import tempfile
    from pathlib import Path
    from wires_bringup.campaign.orchestrate import run_campaign
    from wires_bringup.campaign.results import read_csv
    with tempfile.TemporaryDirectory(prefix="wires_bench_campaign_") as out:
        summary = run_campaign(spec, Path(out) / "campaign", keep_bags="none", engine=engine,
                               progress=False, window=window)
        cpu = sum(float(r["run_cpu_time_s"]) for r in read_csv(Path(out) / "campaign" / "runs.csv"))
    throughput = summary["throughput"]
    return (throughput["flights_per_hour"], cpu / (throughput["wall_time_s"] * window),
            cpu / throughput["flights"])


def bench_campaign(args) -> dict:
    """Flights per hour of the same short flights (campaign_nominal.yaml shortened) one at a
    time and one per core at a time, on one local Ray session, per engine: serial, parallel,
    serial again (the serial figure is the mean of the two, which cancels a drift of the
    machine's load), after one flight per worker to warm the workers up. The CPU shares say
    how much of a core each worker got: the speed-up is bounded by what the machine's other
    load leaves."""
    import os
    import yaml
    from wires_bringup.campaign.engine import ENGINES
    from wires_bringup.campaign.orchestrate import ray_session
    from wires_bringup.campaign.spec import parse_campaign
    from wires_msgs.scenario import SCENARIO_DIR
    path = SCENARIO_DIR / "campaign_nominal.yaml"
    data = yaml.safe_load(path.read_text())
    data["set"]["simulation.duration_s"] = args.duration_s or 60.0
    workers = os.cpu_count() or 1
    spec = parse_campaign(data, path, runs=args.flights)
    result = {"flights": args.flights, "flight_duration_s": data["set"]["simulation.duration_s"],
              "workers": workers, "load_average_1min_before": os.getloadavg()[0], "engines": {}}
    with ray_session(workers=workers) as window:
        for engine in ENGINES:
            _campaign_throughput(parse_campaign(data, path, runs=window), window, engine)
            serial = [_campaign_throughput(spec, 1, engine)]
            parallel, parallel_share, parallel_cpu = _campaign_throughput(spec, window, engine)
            serial.append(_campaign_throughput(spec, 1, engine))
            serial_fph = statistics.mean(fph for fph, _, _ in serial)
            result["engines"][engine] = {
                "serial_flights_per_hour": serial_fph,
                "serial_flights_per_hour_runs": [fph for fph, _, _ in serial],
                "parallel_flights_per_hour": parallel, "speedup": parallel / serial_fph,
                "serial_cpu_share": statistics.mean(share for _, share, _ in serial),
                "parallel_cpu_share": parallel_share,
                "serial_cpu_s_per_flight": statistics.mean(cpu for _, _, cpu in serial),
                "parallel_cpu_s_per_flight": parallel_cpu}
    reference = result["engines"]["graph"]
    result.update({key: reference[key] for key in ("serial_flights_per_hour",
                                                   "parallel_flights_per_hour", "speedup")})
    result["load_average_1min_after"] = os.getloadavg()[0]
    return result


BENCHES = {"plant": bench_plant, "guidance": bench_guidance, "fly": bench_fly,
           "campaign": bench_campaign}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="bench", description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=sorted(BENCHES))
    parser.add_argument("--json", action="store_true", help="print JSON only")
    parser.add_argument("--scenario", default=None, help="scenario YAML (default return flight)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field")
    parser.add_argument("--steps", type=int, default=5000, help="plant: steps per repeat")
    parser.add_argument("--repeats", type=int, default=3,
                        help="plant: repeats (median); fly: rounds (the median one)")
    parser.add_argument("--replans", type=int, default=10, help="guidance: re-plans")
    parser.add_argument("--fitness-limit", type=float, default=10.0,
                        help="guidance: the GA's fitness limit of the second measurement")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="fly: shorten the flight to this simulated time; campaign: the "
                        "flights' simulated time (default 60 s)")
    parser.add_argument("--flights", type=int, default=4,
                        help="campaign: flights per measurement (serial, parallel)")
    parser.add_argument("--breakdown", action="store_true",
                        help="fly: also where the one-process graph's time per step goes "
                        "(in_process.breakdown: one more bare and graph flight, with clocks)")
    args = parser.parse_args(argv)
    try:
        result = BENCHES[args.what](args)
    except ScenarioError as error:           # a missing file too
        print(f"bench: bad scenario: {error}", file=sys.stderr)
        return 2
    print_result(result, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
