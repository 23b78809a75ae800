"""Compile (or load from numba's cache) every kernel of the default scenario's nodes once, so
that the first flight, and every node process of a multi-process run, starts without a
compile pause. `./scripts/setup` runs it."""
import time

import numpy as np


def warm_up() -> float:
    """Seconds spent building the plant, controller and planner kernels."""
    from wires_control.configure import attitude_controller_config
    from wires_control.hdi import AttitudeController
    from wires_guidance.configure import default_guidance_config
    from wires_guidance.planner import Planner
    from wires_msgs.scenario import load_scenario
    from wires_plant.airframe import AirPoint
    from wires_plant.configure import build_plant, initial_condition
    from wires_plant.earth import EarthModel
    from wires_plant.sixdof import SixDofPlant
    started = time.perf_counter()
    scenario = load_scenario()
    plant, _environment = build_plant(scenario)
    plant.step(0.01, (np.zeros(3), np.zeros(3)))
    out = plant.outputs()
    plant.advance(0.01, (np.zeros(3), np.zeros(3)))      # what the plant loop calls per step
    controller = AttitudeController(attitude_controller_config(scenario))
    x1 = np.array([out.airspeed, out.alpha, out.beta, *out.rates_body, *out.euler[:2]])
    controller.compute(x1, AirPoint(out.density, out.airspeed / out.mach, 9.80665),
                       (out.alpha, 0.0, 0.0), 0.01)
    Planner(default_guidance_config())
    # the round Earth's per-stage path (a wind callable, turbulence): its own specialisations
    round_earth = SixDofPlant(plant.vehicle, plant.db, initial_condition(scenario),
                              earth=EarthModel.load("wgs84"), wind_ned=_environment.wind_ned)
    round_earth.step(0.01, (np.zeros(3), np.zeros(3)))
    round_earth.outputs()
    return time.perf_counter() - started


if __name__ == "__main__":
    print(f"[setup] numba kernels ready in {warm_up():.1f} s")
