"""Time-varying closed-loop linearization of the three-axis HDI loop along a flight, thesis 5.3.

At every recorded state the closed loop (airframe + HDI law (5.2-16) + pseudo-inputs (5.2-19) +
second-order actuators (5.2-23), or ideal actuators) is linearized numerically, split as the
thesis does into
  longitudinal  dx = [Vc, alpha, Q, Theta] (+ delta_e servo), input alpha_com      (5.3-7, 5.3-8)
  lateral       dx = [beta, P, R, Phi] (+ delta_a, delta_r servos), inputs beta_com, Phi_com
                                                                                    (5.3-10, 5.3-11)
with the other subsystem's states and surfaces frozen (5.3-7-f, 5.3-10-f); G = C (sI - A)^-1 B
(5.3-9, 5.3-14). `coupled` keeps every state (no split). The thesis's closed forms (5.3-8-f ..
5.3-13) are not transcribed: the Jacobian of the same model and law is taken by central
differences, which is what those forms approximate. A PID pseudo-input adds its integrator
states. Surface limits are not part of the linearization.

Also returned: the ideal poles of the pseudo-inputs alone (5.3-3) and the ATF poles with the
actuators (5.3-6, wires_control.analysis.atf).
"""
from dataclasses import dataclass

import numpy as np

from wires_msgs.contract import SURFACE_NAMES
from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import AirframeOptions, AirPoint, airframe_derivative
from wires_plant.atmosphere import G0, MAX_ALTITUDE_M, MIN_ALTITUDE_M, us1976
from wires_plant.frames import quat_to_euler
from wires_plant.surfaces import unmix
from wires_plant.vehicle import VehicleParameters
from wires_control.analysis import atf
from wires_control.hdi import OUTPUT_INDICES, STATE_SCALE, AttitudeController
from wires_control.pseudo_inputs import PIDPseudoInput

X1_NAMES = ("airspeed", "alpha", "beta", "p", "q", "r", "roll", "pitch")
CHANNEL_NAMES = ("delta_a", "delta_e", "delta_r")
AXIS_NAMES = ("alpha", "beta", "bank")
JACOBIAN_STEP = 1.0e-4       # scaled outer difference step (the law itself uses 1e-5 inside)
SURFACE_SCALE = 1.0          # rad, rad/s, rad s: scale of the servo and integrator states


@dataclass(frozen=True)
class Subsystem:
    name: str
    states: tuple        # indices in x1
    channels: tuple      # surfaces (delta_a, delta_e, delta_r) that respond
    axes: tuple          # outputs / commands (alpha, beta, bank)


LONGITUDINAL = Subsystem("longitudinal", (0, 1, 4, 7), (1,), (0,))          # (5.3-7), (5.3-8)
LATERAL = Subsystem("lateral", (2, 3, 5, 6), (0, 2), (1, 2))                # (5.3-10), (5.3-11)
COUPLED = Subsystem("coupled", tuple(range(8)), (0, 1, 2), (0, 1, 2))
SUBSYSTEMS = {s.name: s for s in (LONGITUDINAL, LATERAL, COUPLED)}


class ClosedLoop:
    """Closed-loop vector field z_dot = F(z, y_com) of plant + HDI law (+ servos, + integrators).

    z = [x1 (8), servo states (n per surface: [delta, delta_dot] or [delta]) x 3, integral (3)];
    with ideal actuators (actuator None) there are no servo states and the responding surfaces
    equal the law's command. The servo is wires_control.servo's linear model, the same on the
    three surfaces (5.2-23), (A-83-a).
    """

    def __init__(self, controller, air, actuator=None, plant_neglect=frozenset()):
        self.controller = controller
        self.air = air
        self.plant_options = AirframeOptions(neglect=frozenset(plant_neglect))
        self.pid = isinstance(controller.pseudo_input, PIDPseudoInput)
        if actuator is None:
            self.servo_size = 0
        else:
            self.servo_a, self.servo_b = actuator.continuous_matrices()
            self.servo_size = self.servo_a.shape[0]
        self.size = 8 + 3 * self.servo_size + 3

    def law(self, x1, command, integral):
        """(unlimited [da, de, dr] of (5.2-16), inversion terms) at the given integrator state."""
        y2_com, terms = self.controller.law(x1, self.air, command, integral)[:2]
        return y2_com, terms

    def initial_state(self, x1, surfaces_ade, integral=None):
        """z at x1 with the servos at rest at the given surfaces."""
        z = np.zeros(self.size)
        z[:8] = x1
        if self.servo_size:
            z[8:8 + 3 * self.servo_size:self.servo_size] = surfaces_ade
        if integral is not None:
            z[-3:] = integral
        return z

    def rate(self, z, command, subsystem, held_surfaces):
        n = self.servo_size
        x1, servo, integral = z[:8], z[8:8 + 3 * n].reshape(3, n), z[-3:]
        command_ade, terms = self.law(x1, command, integral)
        follows = np.zeros(3, dtype=bool)
        follows[list(subsystem.channels)] = True
        rate = np.zeros_like(z)
        if n == 0:
            surfaces = np.where(follows, command_ade, held_surfaces)
        else:
            surfaces = np.where(follows, servo[:, 0], held_surfaces)
            servo_rate = servo @ self.servo_a.T + np.outer(command_ade, self.servo_b)
            rate[8:8 + 3 * n] = servo_rate.ravel()
        rate[:8] = airframe_derivative(x1, surfaces, self.air, self.controller.vehicle,
                                       self.controller.db, self.plant_options)
        if self.pid:
            rate[-3:] = self.controller.pseudo_input.integral_derivative(terms.y, command, integral)
        return rate

    def indices(self, subsystem):
        """Indices of the subsystem's states in z."""
        n = self.servo_size
        chosen = list(subsystem.states)
        chosen += [8 + n * c + j for c in subsystem.channels for j in range(n)]
        if self.pid:
            chosen += [self.size - 3 + a for a in subsystem.axes]
        return np.array(chosen)

    def scale(self):
        return np.r_[STATE_SCALE, np.full(self.size - 8, SURFACE_SCALE)]

    def state_name(self, i):
        n = self.servo_size
        if i < 8:
            return X1_NAMES[i]
        if i < 8 + 3 * n:
            channel, j = divmod(i - 8, n)
            return CHANNEL_NAMES[channel] + ("", "_rate")[j]
        return "integral_" + AXIS_NAMES[i - (self.size - 3)]


def linearize(closed_loop, x1, command, surfaces_ade, subsystem, integral=None):
    """(A, B, C, state_names) of one subsystem at one state, dz = A z + B dy_com, dy = C z
    (5.3-8, 5.3-11), by central differences of the closed-loop vector field."""
    z0 = closed_loop.initial_state(x1, surfaces_ade, integral)
    command = np.asarray(command, dtype=float)
    index = closed_loop.indices(subsystem)
    scale = closed_loop.scale()
    held = np.asarray(surfaces_ade, dtype=float)

    def difference(z_plus, z_minus, c_plus, c_minus, h):
        return (closed_loop.rate(z_plus, c_plus, subsystem, held)[index]
                - closed_loop.rate(z_minus, c_minus, subsystem, held)[index]) / (2.0 * h)

    a = np.empty((index.size, index.size))
    for k, i in enumerate(index):
        h = JACOBIAN_STEP * scale[i]
        plus, minus = z0.copy(), z0.copy()
        plus[i] += h
        minus[i] -= h
        a[:, k] = difference(plus, minus, command, command, h)
    b = np.empty((index.size, len(subsystem.axes)))
    for k, axis in enumerate(subsystem.axes):
        plus, minus = command.copy(), command.copy()
        plus[axis] += JACOBIAN_STEP
        minus[axis] -= JACOBIAN_STEP
        b[:, k] = difference(z0, z0, plus, minus, JACOBIAN_STEP)
    names = [closed_loop.state_name(i) for i in index]
    c = np.zeros((len(subsystem.axes), index.size))
    for k, axis in enumerate(subsystem.axes):
        c[k, names.index(X1_NAMES[OUTPUT_INDICES[axis]])] = 1.0                     # (5.3-8-h)
    return a, b, c, names


def ideal_poles(pseudo_input):
    """Poles of y/y_com with the pseudo-input alone (5.3-3), per axis (alpha, beta, bank)."""
    return {name: np.sort_complex(np.roots(den))
            for name, (_, den) in zip(AXIS_NAMES, pseudo_input.ideal_transfer())}


def atf_poles(pseudo_input, actuator):
    """Poles of the ATF with the actuators (5.3-6) per axis: the servo (A-83-a) as the lowest layer."""
    num, den = actuator.transfer()
    servo_layer = ((np.asarray(num) / den[0], np.asarray(den[1:]) / den[0], np.array([1.0])),
                   len(den) - 1)
    return {name: np.sort_complex(np.roots(atf.layered_transfer([(law, 2), servo_layer])[1]))
            for name, law in zip(AXIS_NAMES, pseudo_input.polynomials())}


def closed_loop_eigenvalues(states_x1, air, controller_config=None, *, vehicle=None, db=None,
                            commands=None, surfaces=None, actuator=None, times=None,
                            plant_neglect=frozenset(), subsystems=("longitudinal", "lateral")):
    """Closed-loop eigenvalues along a flight (5.3-9, 5.3-14) with the ideal (5.3-3) and ATF (5.3-6) poles.

    states_x1: (N, 8) x1 samples; air: one AirPoint or N of them; commands: (N, 3) (alpha, beta,
    bank) commands (default: the states' own outputs); surfaces: (N, 3) physical surfaces
    [eL, eR, rudder] at the samples (default: the law's command there); actuator: a
    wires_control.servo.SurfaceConfig (the same servo on every surface) or None (ideal);
    plant_neglect: terms the plant drops (default none: the true airframe). A PID integrator is
    linearized about zero. controller_config may also be an AttitudeController.
    Returns {"t", subsystem name: complex (N, n) eigenvalues sorted, "ideal": {axis: poles},
    "atf": {axis: poles} (with actuators), "state_names": {subsystem: [...]}}.
    """
    states = np.atleast_2d(np.asarray(states_x1, dtype=float))
    if states.ndim != 2 or states.shape[1] != 8 or not np.all(np.isfinite(states)):
        raise ValueError(f"states_x1 must be an (N, 8) finite array of x1, got shape {states.shape}")
    count = states.shape[0]
    airs = [air] * count if isinstance(air, AirPoint) else list(air)
    if len(airs) != count:
        raise ValueError(f"air must be one AirPoint or {count} of them, got {len(airs)}")
    commands = states[:, (1, 2, 6)] if commands is None else np.atleast_2d(np.asarray(commands, float))
    if commands.shape != (count, 3):
        raise ValueError(f"commands must have shape ({count}, 3), got {commands.shape}")
    if surfaces is not None:
        surfaces = np.atleast_2d(np.asarray(surfaces, dtype=float))
        if surfaces.shape != (count, 3):
            raise ValueError(f"surfaces must have shape ({count}, 3), got {surfaces.shape}")
    unknown = set(subsystems) - set(SUBSYSTEMS)
    if unknown:
        raise ValueError(f"subsystems: unknown {sorted(unknown)}, allowed {sorted(SUBSYSTEMS)}")
    controller = (controller_config if isinstance(controller_config, AttitudeController)
                  else AttitudeController(controller_config, vehicle, db))
    times = np.arange(count, dtype=float) if times is None else np.asarray(times, dtype=float)
    if times.shape != (count,):
        raise ValueError(f"times must have shape ({count},), got {times.shape}")
    result = {"t": times}
    eigen = {name: [] for name in subsystems}
    names = {}
    for k in range(count):
        loop = ClosedLoop(controller, airs[k], actuator, plant_neglect)
        if surfaces is None:
            operating = loop.law(states[k], commands[k], np.zeros(3))[0]
        else:
            operating = np.asarray(unmix(surfaces[k]))
        for name in subsystems:
            a, _, _, names[name] = linearize(loop, states[k], commands[k], operating, SUBSYSTEMS[name])
            eigen[name].append(np.sort_complex(np.linalg.eigvals(a)))
    for name in subsystems:
        result[name] = np.array(eigen[name])
    result["state_names"] = names
    result["ideal"] = ideal_poles(controller.pseudo_input)
    if actuator is not None:
        result["atf"] = atf_poles(controller.pseudo_input, actuator)
    return result


@dataclass(frozen=True)
class Flight:
    """A recorded flight as arrays (what `closed_loop_eigenvalues` needs)."""
    times: np.ndarray                 # (N,) s
    states_x1: np.ndarray             # (N, 8) x1 of (5.2-1)
    air: list                         # N wires_plant.airframe.AirPoint
    commands: np.ndarray              # (N, 3) alpha, beta, bank commands [rad]
    surfaces: np.ndarray              # (N, 3) eL, eR, rudder positions [rad]
    controller_config: object         # AttitudeController, its config, or a mapping for it
    actuator: object = None           # wires_control.servo.SurfaceConfig of the flight's servos


def flight_from_recording(recording) -> Flight:
    """A recorded 6-DOF flight (wires_msgs.recording.Recording) and its scenario as a Flight:
    x1 from odometry (body rates, Euler roll and pitch) and air data (airspeed, alpha, beta),
    the air point from the US-1976 atmosphere at the recorded altitude, the attitude commands
    (the flown states' own outputs where no guidance ran), the servo states, and the
    controller and servos the scenario configured."""
    from wires_control.configure import attitude_controller_config, servo_bank
    from wires_msgs.recording import recorded_scenario
    scenario = recorded_scenario(recording)
    if scenario.control.feedback_omega_hz is not None:
        raise ValueError("control.feedback_omega_hz: the linearization (5.3) holds the state-"
                         "feedback laws (PD, PID); model following adds reference-model states")
    vehicle = VehicleParameters.load(scenario.resolve_path(scenario.plant.vehicle_file))
    db = AeroDatabase.load(scenario.resolve_path(scenario.plant.aero_database_dir))
    odometry, air_data = recording.series["odometry"], recording.series["air_data"]
    times = odometry.t

    def at(series, column):
        return np.interp(times, series.t, series[column])

    euler = np.array([quat_to_euler(q) for q in odometry["quaternion_wxyz"]])
    states = np.column_stack([at(air_data, "airspeed"), at(air_data, "alpha"),
                              at(air_data, "beta"), odometry["rates_body"], euler[:, 0],
                              euler[:, 1]])
    atmosphere = us1976(np.clip(at(air_data, "altitude"), MIN_ALTITUDE_M, MAX_ALTITUDE_M))
    air = [AirPoint(float(rho), float(a), G0)
           for rho, a in zip(atmosphere.density_kgm3, atmosphere.speed_of_sound_mps)]
    command = recording.series.get("attitude_command")
    commands = (np.column_stack([at(command, name) for name in ("alpha", "beta", "bank")])
                if command is not None and len(command) else states[:, (1, 2, 6)])
    servo = recording.series["surface_state"]
    surfaces = np.column_stack([at(servo, name) for name in SURFACE_NAMES])
    controller = AttitudeController(attitude_controller_config(scenario), vehicle, db)
    return Flight(times, states, air, commands, surfaces, controller,
                  servo_bank(scenario).configs[0])


def load_flight(run_dir) -> Flight:
    """The Flight of a run folder written by ./scripts/fly (its `bag/`) or of a bag folder."""
    from pathlib import Path
    from wires_msgs.recording import load_recording
    run_dir = Path(run_dir)
    return flight_from_recording(load_recording(run_dir / "bag" if (run_dir / "bag").is_dir()
                                                else run_dir))


def decimate(flight, every_s):
    """The flight sampled about every `every_s` seconds (all samples if every_s <= 0)."""
    if every_s <= 0.0 or flight.times.size < 2:
        return flight
    step = max(1, int(round(every_s / float(np.median(np.diff(flight.times))))))
    pick = slice(None, None, step)
    return Flight(flight.times[pick], flight.states_x1[pick], list(flight.air)[pick],
                  flight.commands[pick], flight.surfaces[pick], flight.controller_config,
                  flight.actuator)


def register(subparsers):
    from wires_control.analysis.cli import add_common_options
    parser = subparsers.add_parser(
        "linearize", help="closed-loop eigenvalues along a recorded flight (thesis 5.3-9, 5.3-14)")
    parser.add_argument("run_dir", help="run folder written by ./scripts/fly")
    parser.add_argument("--every-s", type=float, default=1.0,
                        help="analyse one sample about every this many seconds (0: all)")
    parser.add_argument("--ideal-actuators", action="store_true",
                        help="linearize with ideal actuators instead of the flight's servos")
    parser.add_argument("--coupled", action="store_true",
                        help="also linearize the coupled 3-axis loop (no longitudinal/lateral split)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def along_flight(flight, every_s=1.0, ideal_actuators=False,
                 subsystems=("longitudinal", "lateral")):
    """closed_loop_eigenvalues of a Flight sampled about every `every_s` seconds."""
    flight = decimate(flight, every_s)
    return closed_loop_eigenvalues(
        flight.states_x1, flight.air, flight.controller_config, commands=flight.commands,
        surfaces=flight.surfaces, times=flight.times, subsystems=subsystems,
        actuator=None if ideal_actuators else flight.actuator)


def run(args):
    subsystems = ("longitudinal", "lateral") + (("coupled",) if args.coupled else ())
    result = along_flight(load_flight(args.run_dir), args.every_s, args.ideal_actuators,
                          subsystems)
    if args.plot:
        plot_eigenvalues(result, args.plot)
    return to_json(result)


def _pairs(values):
    return [[float(v.real), float(v.imag)] for v in np.ravel(values)]


def to_json(result):
    """JSON-ready form: per subsystem {"re": [[...] per sample], "im": [...]}, poles as [re, im]."""
    output = {"t": [float(t) for t in result["t"]]}
    for name in SUBSYSTEMS:
        if name in result:
            output[name] = {"re": result[name].real.tolist(), "im": result[name].imag.tolist(),
                            "states": result["state_names"][name]}
    for key in ("ideal", "atf"):
        if key in result:
            output[key] = {axis: _pairs(poles) for axis, poles in result[key].items()}
    return output


def plot_eigenvalues(result, directory):
    """linearize_<subsystem>.png: eigenvalues along the flight (colour = time) with the ATF and
    ideal poles of the subsystem's axes."""
    import os
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(directory, exist_ok=True)
    for name, subsystem in SUBSYSTEMS.items():
        if name not in result:
            continue
        values = result[name]
        fig, ax = plt.subplots(figsize=(6, 4.5))
        times = np.repeat(result["t"], values.shape[1])
        points = ax.scatter(values.real.ravel(), values.imag.ravel(), c=times, s=8, cmap="viridis",
                            label="closed loop (5.3-9/14)")
        for key, marker in (("atf", "x"), ("ideal", "o")):
            poles = np.concatenate([result[key][AXIS_NAMES[a]] for a in subsystem.axes]) \
                if key in result else np.array([])
            if poles.size:
                ax.plot(poles.real, poles.imag, marker, color="k", mfc="none", markersize=9,
                        label={"atf": "ATF (5.3-6)", "ideal": "ideal (5.3-3)"}[key])
        fig.colorbar(points, ax=ax, label="t [s]")
        ax.axvline(0.0, color="k", linewidth=0.5)
        ax.set_xlabel("Re [rad/s]")
        ax.set_ylabel("Im [rad/s]")
        ax.set_title(f"{name} closed-loop eigenvalues")
        ax.grid(True)
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(directory, f"linearize_{name}.png"), dpi=120)
        plt.close(fig)
