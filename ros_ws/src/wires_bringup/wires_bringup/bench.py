"""`./scripts/bench plant|guidance|fly [--json]`: rates and ratios, never pass/fail."""
import argparse
import statistics
import sys
import time

import numpy as np

from wires_control.analysis.cli import print_result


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
    predicted miss per plan."""
    from wires_guidance.bench import run_benchmark
    from wires_guidance.configure import guidance_config
    from wires_msgs.scenario import load_scenario
    config = guidance_config(load_scenario(args.scenario, args.overrides))
    return run_benchmark(n_replans=args.replans, config=config)


def bench_fly(args) -> dict:
    """Real-time factor of the default flight in one process and as separate processes."""
    from wires_bringup.graph import NODE_NAMES, run_graph
    from wires_msgs.scenario import load_scenario
    overrides = list(args.overrides)
    if args.duration_s:
        overrides.append(f"simulation.duration_s={args.duration_s}")
    scenario = load_scenario(args.scenario, overrides)
    result = {}
    for label, processes in (("in_process", False), ("processes", True)):
        run = run_graph(scenario, nodes=NODE_NAMES, processes=processes)
        result[label] = {"real_time_factor": run.real_time_factor,
                         "flight_time_s": run.final_time_s, "wall_time_s": run.wall_time_s,
                         "steps_per_s": run.steps_per_s, "terminated_reason": run.terminated_reason,
                         "mode": run.mode}
    return result


BENCHES = {"plant": bench_plant, "guidance": bench_guidance, "fly": bench_fly}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="bench", description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=sorted(BENCHES))
    parser.add_argument("--json", action="store_true", help="print JSON only")
    parser.add_argument("--scenario", default=None, help="scenario YAML (default return flight)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field")
    parser.add_argument("--steps", type=int, default=5000, help="plant: steps per repeat")
    parser.add_argument("--repeats", type=int, default=3, help="plant: repeats (median)")
    parser.add_argument("--replans", type=int, default=10, help="guidance: re-plans")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="fly: shorten the flight to this simulated time")
    args = parser.parse_args(argv)
    print_result(BENCHES[args.what](args), args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
