"""Compile (or load from numba's cache) every kernel of the default scenario's nodes once, so
that the first flight, and every node process of a multi-process run, starts without a
compile pause. `./scripts/setup` runs it: `python -m wires_bringup.warm_up [PART ...]`, one
part per process in parallel on a fresh clone (plant, controller, guidance: their kernels are
compiled independently and numba's cache takes concurrent writers)."""
import sys
import time

import numpy as np

PARTS = ("plant", "controller", "guidance")


def warm_up(parts=PARTS) -> float:
    """Seconds spent building the kernels of `parts` (plant, controller, guidance)."""
    from wires_msgs.scenario import load_scenario
    started = time.perf_counter()
    scenario = load_scenario()
    if "plant" in parts:
        from wires_plant.configure import build_plant, initial_condition
        from wires_plant.earth import EarthModel
        from wires_plant.sixdof import SixDofPlant
        plant, environment = build_plant(scenario)
        plant.step(0.01, (np.zeros(3), np.zeros(3)))
        plant.outputs()
        plant.advance(0.01, (np.zeros(3), np.zeros(3)))    # what the plant loop calls per step
        # the round Earth's per-stage path (a wind callable): its own specialisations
        round_earth = SixDofPlant(plant.vehicle, plant.db, initial_condition(scenario),
                                  earth=EarthModel.load("wgs84"), wind_ned=environment.wind_ned)
        round_earth.step(0.01, (np.zeros(3), np.zeros(3)))
        round_earth.outputs()
    if "controller" in parts:
        from wires_control.configure import attitude_controller_config
        from wires_control.hdi import AttitudeController
        from wires_plant.airframe import AirPoint
        controller = AttitudeController(attitude_controller_config(scenario))
        # x1 = [V, alpha, beta, p, q, r, roll, pitch] of a glide at 20 km (any flyable state)
        x1 = np.array([600.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1])
        controller.compute(x1, AirPoint(0.088, 295.0, 9.80665), (0.2, 0.0, 0.0), 0.01)
        from wires_control.servo import ServoBank
        ServoBank.default().step(0.01, np.zeros(3))     # the servo kernel (actuators, servo model)
        # the loop's compiled state's part and step (ControllerLoop.prepare, .compute)
        from wires_control.controller_loop import ControllerLoop
        from wires_msgs.contract import OdometryData
        loop = ControllerLoop(scenario)
        odometry = OdometryData(0, np.zeros(3), np.array([np.cos(0.05), 0.0, np.sin(0.05), 0.0]),
                                np.zeros(3), np.zeros(3))
        air = np.array([600.0, 0.2, 0.0, 2.0, 0.0, 0.088, 20000.0, 0.0, 0.0])
        loop.compute(0, odometry, air, None, np.array([0.2, 0.0, 0.0]), False)
    if "guidance" in parts:
        from wires_guidance.bench import START
        from wires_guidance.guidance_loop import GuidanceLoop
        # the node's core: its model samples the forecast wind (the profile kernel) and
        # compiles the population glide; one re-plan the GA's own kernels (fitness,
        # selection, offspring: about 4 s cold); the plan's command the bank series
        planner = GuidanceLoop(scenario).planner
        planner.replan(START, 0.0).command(0.0)
    return time.perf_counter() - started


if __name__ == "__main__":
    parts = tuple(sys.argv[1:]) or PARTS
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        sys.exit(f"warm_up: unknown part(s) {unknown} (known: {list(PARTS)})")
    print(f"[setup] numba kernels of {', '.join(parts)} ready in {warm_up(parts):.1f} s")
