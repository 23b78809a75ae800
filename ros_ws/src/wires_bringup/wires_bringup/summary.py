"""Figures of merit of a run, computed from its recording (summary.json)."""
from dataclasses import dataclass
import math

import numpy as np

from wires_plant.frames import local_north_east, quat_to_euler

STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class FlightGoal:
    """What the flight was asked to do (from the scenario), SI units and radians."""
    origin_latitude: float
    origin_longitude: float
    target_latitude: float
    target_longitude: float
    target_heading: float
    surface_limit: float
    settle_time_s: float


def target_north_east(goal: FlightGoal) -> tuple:
    return local_north_east(goal.target_latitude, goal.target_longitude,
                            goal.origin_latitude, goal.origin_longitude)


def wrap_angle(angle):
    """Angle wrapped to [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def settled_mask(t, events, settle_time_s):
    """True where no event (start, re-plan) happened within the last settle_time_s."""
    mask = np.ones_like(t, dtype=bool)
    for event in events:
        mask &= ~((t >= event) & (t < event + settle_time_s))
    return mask


def _error_stats(error):
    if error.size == 0:
        return {"rms_deg": None, "max_deg": None}
    return {"rms_deg": math.degrees(float(np.sqrt(np.mean(error**2)))),
            "max_deg": math.degrees(float(np.max(np.abs(error))))}


def tracking(recording, goal: FlightGoal, replan_times):
    """RMS and max alpha/beta/bank error once each command has settled."""
    command, air, odometry = (recording.series.get(k) for k in
                              ("attitude_command", "air_data", "odometry"))
    if command is None or air is None or odometry is None or len(command) == 0:
        return {}
    roll = np.array([quat_to_euler(q)[0] for q in odometry["quaternion_wxyz"].tolist()])
    actual = {"alpha": np.interp(command.t, air.t, air["alpha"]),
              "beta": np.interp(command.t, air.t, air["beta"]),
              "bank": np.interp(command.t, odometry.t, np.unwrap(roll))}
    mask = settled_mask(command.t, [command.t[0], *replan_times], goal.settle_time_s)
    result = {"settle_time_s": goal.settle_time_s, "samples": int(mask.sum())}
    for axis in ("alpha", "beta", "bank"):
        error = wrap_angle(actual[axis] - command[axis])
        result[axis] = _error_stats(error[mask])
    return result


def saturation_fractions(recording, goal: FlightGoal):
    """Fraction of surface commands at the command limit, per surface."""
    commands = recording.series.get("surface_command")
    if commands is None or len(commands) == 0:
        return {}
    return {name: float(np.mean(np.abs(values) >= goal.surface_limit * (1.0 - 1e-9)))
            for name, values in commands.columns.items() if not name.endswith("_rate")}


def load_factors(recording):
    accel = recording.series.get("accel")
    if accel is None or len(accel) == 0:
        return {"max_load_factor": None, "max_axial_load_factor": None}
    force = accel["specific_force_body"]
    return {"max_load_factor": float(np.max(np.linalg.norm(force, axis=1)) / STANDARD_GRAVITY),
            "max_axial_load_factor": float(np.max(np.abs(force[:, 0])) / STANDARD_GRAVITY)}


def terminal_errors(recording, goal: FlightGoal):
    """Miss distance (horizontal, to the target) and heading error at the last recorded state."""
    navsat, air = recording.series.get("navsat"), recording.series.get("air_data")
    if navsat is None or len(navsat) == 0:
        return {"miss_distance_m": None, "final_heading_error_deg": None}
    last = -1
    here = np.array(local_north_east(math.radians(navsat["latitude_deg"][last]),
                                     math.radians(navsat["longitude_deg"][last]),
                                     goal.origin_latitude, goal.origin_longitude))
    target = np.array(target_north_east(goal))
    result = {"miss_distance_m": float(np.hypot(*(here - target))),
              "final_north_east_m": here.tolist(), "target_north_east_m": target.tolist(),
              "final_heading_error_deg": None}
    if air is not None and len(air):
        result["final_heading_error_deg"] = math.degrees(
            float(wrap_angle(air["course"][last] - goal.target_heading)))
    return result


def guidance_figures(recording):
    """Re-plan count and re-plan wall times from the guidance diagnostics; the plans flagged
    out of reach (count and start times), the best-reach plans, the time of the first plan at
    the range alpha (None: never) and the learned polar scale, as the node last counted."""
    entries = recording.diagnostics.get("guidance", [])
    walls = {}                                  # plan start time -> its wall time
    counts = {}
    for _t, values in entries:
        if "plan_start_s" in values and "replan_wall_time_s" in values:
            walls[values["plan_start_s"]] = float(values["replan_wall_time_s"])
        if "out_of_reach_plans" in values:
            counts = values
    times = np.array(list(walls.values()))
    flagged = counts.get("out_of_reach_times_s", "")
    return {"replans": len(recording.plans),
            "replan_wall_s": {"median": float(np.median(times)) if times.size else None,
                              "max": float(np.max(times)) if times.size else None},
            "out_of_reach_plans": int(counts["out_of_reach_plans"]) if counts else None,
            "out_of_reach_times_s": [float(v) for v in flagged.split(",") if v],
            "best_reach_plans": int(counts["best_reach_plans"]) if counts else None,
            "node_fallback_plans": (int(counts["node_fallback_plans"])
                                    if "node_fallback_plans" in counts else None),
            "range_alpha_from_s": (float(counts["range_alpha_from_s"])
                                   if "range_alpha_from_s" in counts else None),
            "polar_scale": ({"lift": float(counts["polar_scale_lift"]),
                             "drag": float(counts["polar_scale_drag"])}
                            if "polar_scale_lift" in counts else None)}


TERMINATION = {"terminal_altitude": "ground", "duration": "timeout"}


def termination(plant_reason: str) -> str:
    """The summary's terminated_reason (ground, timeout, diverged, error) of the plant's reason."""
    head = plant_reason.split(":", 1)[0].strip()
    if head in TERMINATION:
        return TERMINATION[head]
    return head if head in ("diverged", "error") else "error"


def summarize(recording, goal: FlightGoal, plant_reason: str, wall_time_s: float) -> dict:
    odometry = recording.series.get("odometry")
    flight_time = float(odometry.t[-1] - odometry.t[0]) if odometry is not None and len(odometry) else 0.0
    replan_times = [stamp for stamp, _, _ in recording.plans]
    summary = {
        "terminated_reason": termination(plant_reason),
        "plant_reason": plant_reason,
        "recording_complete": recording.complete,
        "flight_time_s": flight_time,
        "wall_time_s": wall_time_s,
        "real_time_factor": flight_time / wall_time_s if wall_time_s > 0 else None,
    }
    summary.update(terminal_errors(recording, goal))
    summary["guidance"] = guidance_figures(recording)
    summary["tracking"] = tracking(recording, goal, replan_times)
    summary["saturation_fraction"] = saturation_fractions(recording, goal)
    summary.update(load_factors(recording))
    summary["message_counts"] = dict(sorted(recording.counts.items()))
    return summary
