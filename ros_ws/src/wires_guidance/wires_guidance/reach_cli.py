"""`./scripts/analyze reach`: best achievable miss and footprint from a state (wires_guidance.reach).

The state is a scenario's start, or a recorded flight's at time --at (from its odometry and air
data). The glide is the guidance's point-mass model flying the truth (the plant's vehicle on
the polar it can trim, its CG and elevon travel included, database and steady wind; --wind
model: the guidance's forecast instead) plus a constant wind:
--bias, or else the scenario's gusts that have started by the state's time, at their full
amplitude (the 1-cosine gust rises over length_m and stays: wires_plant.gusts). The heading
aimed at is the guidance's (planner.landing_target: the ground course's with
guidance.target.heading_reference ground). The alpha schedule is the guidance's; with
guidance.alpha_schedule.range_alpha_deg its range schedule (the low band at the range alpha:
the farthest the flight software's alpha commands reach), or with --schedule nominal the
schedule's own low band.
"""
import math
from pathlib import Path

import numpy as np

from wires_guidance.configure import guidance_config, point_mass_model
from wires_guidance.planner import landing_target
from wires_guidance.point_mass import GlideState
from wires_guidance.reach import ReachProblem, reach
from wires_guidance.wind_estimate import measured_wind_ned
from wires_plant.environment import GUST_AXES_NED
from wires_plant.frames import quat_from_euler, velocity_from_air_angles


def register(subparsers):
    """Add the `reach` sub-command."""
    from wires_control.analysis.cli import add_common_options
    parser = subparsers.add_parser(
        "reach", help="best achievable miss (with and without the heading) and the footprint")
    parser.add_argument("run_dir", nargs="?", help="recorded run folder (default: a scenario's start)")
    parser.add_argument("--at", type=float, default=0.0, metavar="T",
                        help="with a run: the state's time [s] (latest sample at or before it)")
    parser.add_argument("--scenario", help="scenario file without a run (default: the default scenario)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="scenario override without a run (repeatable)")
    parser.add_argument("--wind", choices=("truth", "model"), default="truth",
                        help="steady wind profile: the plant's (truth) or the guidance's forecast")
    parser.add_argument("--bias", metavar="N,E,D",
                        help="constant wind NED [m/s] added to the profile (down > 0: downdraft); "
                             "default: the gusts started by the state's time")
    parser.add_argument("--schedule", choices=("flown", "nominal"), default="flown",
                        help="alpha schedule: the range schedule when the guidance has a range "
                             "alpha (flown), or the schedule's own low band (nominal)")
    parser.add_argument("--nodes", type=int, default=12, help="bank program nodes")
    parser.add_argument("--starts", type=int, default=3, help="local searches per objective")
    parser.add_argument("--step-s", type=float, help="RK4 step [s] (default guidance.prediction_step_s)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def scenario_start(scenario) -> GlideState:
    """The scenario's initial state (plant.initial): its air-relative velocity is the velocity
    of a zero wind."""
    i = scenario.plant.initial
    quaternion = quat_from_euler(*(math.radians(v) for v in (i.roll_deg, i.pitch_deg, i.yaw_deg)))
    air_body = velocity_from_air_angles(i.airspeed_mps, math.radians(i.alpha_deg),
                                        math.radians(i.beta_deg))
    return GlideState.from_odometry((0.0, 0.0), i.altitude_m, quaternion, air_body, np.zeros(3))


def recorded_state(recording, time_s) -> GlideState:
    """The recorded state at the latest odometry and air-data samples at or before time_s."""
    odometry, air = recording.series["odometry"], recording.series["air_data"]
    i = int(np.searchsorted(odometry.t, time_s + 1e-9)) - 1
    j = int(np.searchsorted(air.t, odometry.t[max(i, 0)] + 1e-9)) - 1
    if i < 0 or j < 0:
        raise ValueError(f"--at {time_s}: the recording starts at {odometry.t[0]} s")
    q, velocity = odometry["quaternion_wxyz"][i], odometry["velocity_body"][i]
    wind = measured_wind_ned(q, velocity, air["airspeed"][j], air["alpha"][j], air["beta"][j])
    return GlideState.from_odometry(odometry["position_ned"][i], air["altitude"][j], q, velocity,
                                    wind)


def gust_bias(scenario, time_s) -> np.ndarray:
    """Sum of the gusts started by time_s, at full amplitude (NED [m/s])."""
    bias = np.zeros(3)
    for gust in scenario.environment.gusts:
        if gust.start_s <= time_s:
            bias += gust.amplitude_mps * np.array(GUST_AXES_NED[gust.axis])
    return bias


def run(args):
    if args.run_dir:
        from wires_msgs.recording import load_recording, recorded_scenario
        run_dir = Path(args.run_dir)
        recording = load_recording(run_dir / "bag" if (run_dir / "bag").is_dir() else run_dir)
        scenario = recorded_scenario(recording)
        state, time_s = recorded_state(recording, args.at), args.at
    else:
        from wires_msgs.scenario import load_scenario
        scenario = load_scenario(args.scenario, args.overrides)
        state, time_s = scenario_start(scenario), 0.0
    if args.bias:
        bias = np.array([float(v) for v in args.bias.split(",")])
        if bias.shape != (3,):
            raise SystemExit("--bias takes three comma-separated values N,E,D [m/s]")
    else:
        bias = gust_bias(scenario, time_s)
    config = guidance_config(scenario)
    model = point_mass_model(scenario, truth=args.wind == "truth")
    schedule = config.alpha_schedule
    if args.schedule == "flown" and config.range_schedule is not None:
        schedule = config.range_schedule
    problem = ReachProblem(
        model, schedule, state,
        landing_target(config, model.with_wind_bias(bias), schedule), config.bank_limit_rad,
        config.heading_tolerance_rad,
        reach_tolerance_m=config.reach_tolerance_m, wind_bias_ned=tuple(bias),
        terminal_altitude_m=config.terminal_altitude_m,
        step_s=args.step_s or config.prediction_step_s, bank_lag_s=config.bank_lag_s,
        max_time_s=config.max_prediction_time_s, nodes=args.nodes, starts=args.starts)
    result = {"time_s": time_s, "wind": args.wind, "wind_bias_ned_mps": bias.tolist(),
              "low_alpha_deg": math.degrees(schedule.low_alpha_rad),
              "state": {"north_m": state.north_m, "east_m": state.east_m,
                        "altitude_m": state.altitude_m, "airspeed_mps": state.airspeed_mps,
                        "flight_path_angle_deg": math.degrees(state.flight_path_angle_rad),
                        "heading_deg": math.degrees(state.heading_rad)}}
    result.update(reach(problem))
    if args.plot:
        result["figures"] = plot(result, Path(args.plot))
    return result


def plot(result, out_dir) -> list:
    """Footprint and best paths (top view), altitude along the paths; returns the PNG paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir.mkdir(parents=True, exist_ok=True)
    figure, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    footprint = result["footprint"]
    top.fill(np.array(footprint["east_m"]) * 1e-3, np.array(footprint["north_m"]) * 1e-3,
             alpha=0.2, label="footprint (one-turn sweep)")
    for key, label in (("best", "best miss"), ("best_with_heading", "best miss, heading met")):
        path = result[key]["path"]
        text = f"{label}: {result[key]['miss_m']:.0f} m, {result[key]['heading_error_deg']:.1f} deg"
        top.plot(np.array(path["east_m"]) * 1e-3, np.array(path["north_m"]) * 1e-3, label=text)
        side.plot(path["time_s"], np.array(path["altitude_m"]) * 1e-3, label=label)
    target = result["target"]
    top.plot(target["east_m"] * 1e-3, target["north_m"] * 1e-3, "k*", markersize=12, label="target")
    top.plot(result["state"]["east_m"] * 1e-3, result["state"]["north_m"] * 1e-3, "ko", label="state")
    top.set(xlabel="east [km]", ylabel="north [km]", aspect="equal",
            title=f"reach from t = {result['time_s']:.0f} s, bias {result['wind_bias_ned_mps']} m/s")
    side.set(xlabel="time from the state [s]", ylabel="altitude [km]")
    for axes in (top, side):
        axes.grid(True)
        axes.legend(fontsize=8)
    path = out_dir / "reach.png"
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return [str(path)]
