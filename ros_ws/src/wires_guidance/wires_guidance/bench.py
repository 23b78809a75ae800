"""Re-plan benchmark on the default return flight (the default scenario's start, target, wind).

The flight is flown by the point-mass model itself: plan, follow the plan for a while (fine-step
prediction), re-plan (warm-started) from the reached state, and so on, with the re-plan instants
spread evenly over the predicted glide so that the states are representative of the whole flight.
Steady wind: the scenario's `moderate` westerly profile (wires_plant.wind).
"""
import math
import time

import numpy as np

from wires_guidance.configure import default_guidance_config
from wires_guidance.kernels import kernel_threads
from wires_guidance.planner import Planner
from wires_guidance.point_mass import CHI, EAST, GAMMA, H, NORTH, V, GlideState

START = GlideState(north_m=0.0, east_m=0.0, altitude_m=20000.0, airspeed_mps=80.0,
                   flight_path_angle_rad=0.0, heading_rad=math.radians(-90.0))   # table 5.4-1
FOLLOW_STEP_S = 0.5   # [s] prediction step while following a plan between re-plans


def default_wind():
    """wind_ned(altitude) of the default scenario: `moderate` profile from 270 deg."""
    from wires_plant.wind import WindProfile
    return WindProfile.preset("moderate", from_deg=270.0).wind_ned


def follow(planner, plan, state, duration_s):
    """GlideState reached after following `plan` from `state` for duration_s (fine steps)."""
    with kernel_threads(planner.config.kernel_threads):   # as the re-plans: no spinning pool
        prediction = planner.model.predict_series(
            state, plan.genes, planner.series, planner.schedule, FOLLOW_STEP_S,
            terminal_altitude_m=planner.config.terminal_altitude_m, max_time_s=duration_s,
            bank_lag_s=planner.config.bank_lag_s)
    y = prediction.landing_state[:, 0]
    return GlideState(y[NORTH], y[EAST], y[H], y[V], y[GAMMA], y[CHI],
                      plan.bank(plan.start_time_s + prediction.landing_time_s[0]))


def run_benchmark(n_replans=10, config=None, wind_ned="default"):
    """Time n_replans re-plans along the default return flight.

    Returns {"replan_s": {"median", "min", "max"}, "predicted_miss_m": [...], "replan_each_s",
    "altitude_m", "time_s", "heading_error_deg" (predicted landing heading - target heading),
    "status", "settings", "warm_up_s" (kernel compile or cache load at Planner construction)}.
    """
    if not isinstance(n_replans, int) or n_replans < 1:
        raise ValueError("n_replans must be an integer >= 1")
    config = config if config is not None else default_guidance_config()
    planner = Planner(config, wind_ned=default_wind() if wind_ned == "default" else wind_ned)
    state, t = START, 0.0
    rows = []
    interval = None
    for _ in range(n_replans):
        clock = time.perf_counter()
        plan = planner.replan(state, t)
        elapsed = time.perf_counter() - clock
        rows.append((elapsed, plan.predicted_miss_m, state.altitude_m, t,
                     math.degrees(plan.heading_error_rad), plan.status))
        if interval is None:   # spread the re-plans over 90 % of the first predicted glide
            glide = plan.landing_time_s - t
            interval = FOLLOW_STEP_S * max(1, math.floor(0.9 * glide / n_replans / FOLLOW_STEP_S))
        if plan.landing_time_s - t <= interval:
            break
        state, t = follow(planner, plan, state, interval), t + interval
    times = np.array([r[0] for r in rows])
    c = planner.config
    return {
        "replan_s": {"median": float(np.median(times)), "min": float(times.min()),
                     "max": float(times.max())},
        "predicted_miss_m": [float(r[1]) for r in rows],
        "replan_each_s": times.tolist(),
        "altitude_m": [float(r[2]) for r in rows],
        "time_s": [float(r[3]) for r in rows],
        "heading_error_deg": [float(r[4]) for r in rows],
        "status": [r[5] for r in rows],
        "settings": {"population": c.population, "generations": c.generations,
                     "prediction_step_s": c.prediction_step_s, "seed": c.seed,
                     "azimuth_in_degrees": c.azimuth_in_degrees,
                     "kernel_threads": c.kernel_threads},
        "warm_up_s": planner.warm_up_s,
    }


if __name__ == "__main__":
    import json
    print(json.dumps(run_benchmark(), indent=1))
