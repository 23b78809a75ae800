"""`./scripts/report RUN_DIR`: post-flight figures (PNG) and report.md from the recording alone.

Figures follow the thesis's figure 5.4-2: ground track with the target and the successive GA
plans, time histories, aerodynamic forces and moments (from the recorded specific force and
angular acceleration with the recorded scenario's vehicle), a zoom on the first seconds, and the
closed-loop eigenvalues along the flight (section 5.3).
"""
import argparse
import json
import math
from pathlib import Path
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from wires_bringup.run_context import RunContext  # noqa: E402
from wires_control.analysis.linearize import (along_flight, flight_from_recording,  # noqa: E402
                                              plot_eigenvalues)
from wires_msgs.recording import load_recording  # noqa: E402
from wires_plant.frames import quat_to_euler  # noqa: E402

ZOOM_WINDOW_S = 30.0
EIGENVALUE_EVERY_S = 2.0     # [s] sampling of the along-flight linearization


def _deg(values):
    return np.degrees(values)


def euler_history(odometry):
    return np.array([quat_to_euler(q) for q in odometry["quaternion_wxyz"]])


def plot_ground_track(recording, target_ne, path):
    odometry = recording.series["odometry"]
    fig, ax = plt.subplots(figsize=(8, 7))
    for index, (_stamp, _times, positions) in enumerate(recording.plans):
        ax.plot(positions[:, 1] / 1e3, positions[:, 0] / 1e3, color="0.6", lw=0.8,
                label="GA plans" if index == 0 else None)
    position = odometry["position_ned"]
    ax.plot(position[:, 1] / 1e3, position[:, 0] / 1e3, color="C0", lw=2, label="flight")
    ax.plot(position[0, 1] / 1e3, position[0, 0] / 1e3, "o", color="C2", label="start")
    if target_ne is not None:
        ax.plot(target_ne[1] / 1e3, target_ne[0] / 1e3, "*", color="C3", ms=14, label="target")
    ax.set(xlabel="east [km]", ylabel="north [km]", title="Ground track")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _time_history_panels(recording):
    """(title, unit, [(t, values, label), ...]) for each panel of the time histories."""
    air, odo = recording.series["air_data"], recording.series["odometry"]
    cmd = recording.series.get("attitude_command")
    surf = recording.series.get("surface_state")
    euler = euler_history(odo)
    panels = [
        ("altitude", "km", [(air.t, air["altitude"] / 1e3, None)]),
        ("dynamic pressure", "kPa", [(air.t, air["dynamic_pressure"] / 1e3, None)]),
        ("airspeed", "m/s", [(air.t, air["airspeed"], None)]),
        ("Mach", "-", [(air.t, air["mach"], None)]),
    ]
    for name, title in (("alpha", "alpha"), ("beta", "beta")):
        lines = [(air.t, _deg(air[name]), "actual")]
        if cmd is not None:
            lines.append((cmd.t, _deg(cmd[name]), "command"))
        panels.append((title, "deg", lines))
    roll_lines = [(odo.t, _deg(euler[:, 0]), "actual")]
    if cmd is not None:
        roll_lines.append((cmd.t, _deg(cmd["bank"]), "command"))
    panels += [("roll (bank)", "deg", roll_lines),
               ("pitch", "deg", [(odo.t, _deg(euler[:, 1]), None)]),
               ("yaw", "deg", [(odo.t, _deg(euler[:, 2]), None)]),
               ("flight-path angle", "deg", [(air.t, _deg(air["flight_path_angle"]), None)]),
               ("course", "deg", [(air.t, _deg(air["course"]), None)])]
    if surf is not None:
        left, right = surf["elevon_left"], surf["elevon_right"]
        panels += [("aileron (eR - eL)/2", "deg", [(surf.t, _deg((right - left) / 2), None)]),
                   ("elevator (eL + eR)/2", "deg", [(surf.t, _deg((left + right) / 2), None)]),
                   ("rudder", "deg", [(surf.t, _deg(surf["rudder"]), None)]),
                   ("elevons", "deg", [(surf.t, _deg(left), "left"), (surf.t, _deg(right), "right")])]
    return panels


def plot_panels(panels, path, title, t_max=None, columns=4):
    rows = math.ceil(len(panels) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 2.6 * rows), sharex=True)
    for ax, (name, unit, lines) in zip(axes.flat, panels):
        for t, values, label in lines:
            keep = t <= t_max if t_max is not None else slice(None)
            ax.plot(t[keep], values[keep], lw=1, label=label)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit, fontsize=8)
        ax.grid(True)
        if any(label for _, _, label in lines):
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def aero_forces_moments(recording, vehicle):
    """Body aerodynamic force m*f and moment I w_dot + w x I w (gravity is not sensed)."""
    accel, odo = recording.series["accel"], recording.series["odometry"]
    force = vehicle.mass_kg * accel["specific_force_body"]
    rates = np.array([np.interp(accel.t, odo.t, odo["rates_body"][:, i]) for i in range(3)]).T
    inertia = np.asarray(vehicle.inertia_kgm2)
    moment = accel["angular_accel_body"] @ inertia.T + np.cross(rates, rates @ inertia.T)
    return accel.t, force, moment


def plot_forces_moments(recording, vehicle, path):
    t, force, moment = aero_forces_moments(recording, vehicle)
    panels = [(f"aero force {axis}", "kN", [(t, force[:, i] / 1e3, None)])
              for i, axis in enumerate("XYZ")]
    panels += [(f"aero moment {axis}", "kN m", [(t, moment[:, i] / 1e3, None)])
               for i, axis in enumerate(("L (roll)", "M (pitch)", "N (yaw)"))]
    plot_panels(panels, path, "Aerodynamic forces and moments (body axes)", columns=3)


def write_report(run_dir, out_dir=None):
    run_dir = Path(run_dir)
    out_dir = Path(out_dir) if out_dir else run_dir / "report"
    out_dir.mkdir(parents=True, exist_ok=True)
    recording = load_recording(run_dir / "bag" if (run_dir / "bag").is_dir() else run_dir)
    context = RunContext.from_recording(recording)
    figures = {}
    figures["ground_track.png"] = "Ground track, target and GA plans"
    plot_ground_track(recording, context.target_ne, out_dir / "ground_track.png")
    panels = _time_history_panels(recording)
    figures["time_histories.png"] = "Time histories"
    plot_panels(panels, out_dir / "time_histories.png", "Time histories")
    figures["zoom.png"] = f"First {ZOOM_WINDOW_S:.0f} s"
    plot_panels(panels, out_dir / "zoom.png", f"First {ZOOM_WINDOW_S:.0f} s", t_max=ZOOM_WINDOW_S)
    figures["forces_moments.png"] = "Aerodynamic forces and moments"
    plot_forces_moments(recording, context.vehicle, out_dir / "forces_moments.png")
    control = context.scenario.control
    if control.law == "hdi" and control.feedback_omega_hz is None \
            and context.scenario.plant.model == "sixdof":
        eigen = along_flight(flight_from_recording(recording), EIGENVALUE_EVERY_S)
        plot_eigenvalues(eigen, out_dir)
        for channel in ("longitudinal", "lateral"):
            figures[f"linearize_{channel}.png"] = (f"{channel.capitalize()} closed-loop "
                                                   "eigenvalues along the flight (5.3)")
    summary_path = run_dir / "summary.json"
    lines = ["# Post-flight report", ""]
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
        lines += ["| figure of merit | value |", "|---|---|"]
        for key in ("terminated_reason", "flight_time_s", "real_time_factor", "miss_distance_m",
                    "final_heading_error_deg", "max_load_factor", "max_axial_load_factor"):
            value = summary.get(key)
            lines.append(f"| {key} | {value:.4g} |" if isinstance(value, float) else f"| {key} | {value} |")
        lines.append("")
    for name, caption in figures.items():
        lines += [f"## {caption}", "", f"![{caption}]({name})", ""]
    (out_dir / "report.md").write_text("\n".join(lines))
    return out_dir, list(figures)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="report", description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="run folder written by ./scripts/fly")
    parser.add_argument("--out", help="output folder (default RUN_DIR/report)")
    args = parser.parse_args(argv)
    out_dir, figures = write_report(args.run_dir, args.out)
    print(f"report: {out_dir / 'report.md'} ({len(figures)} figures)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
