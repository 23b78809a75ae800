"""Chapter-4 experiment: alpha step 5 -> 12 deg under HDI with a second-order elevator servo.

The nonlinear longitudinal model (wires_plant.longitudinal), the law (4.2-22) with a PD (4.2-23)
or PID (D-47) pseudo-input and the servo (A-83-a) are integrated together in continuous time
(solve_ivp, tight tolerances), from the glide trim at the start angle of attack (4.4-1..4.4-6,
wires_plant.trim.chapter4_trim; the models share data/chapter4.yaml).
At each sampled instant the closed loop is linearised two ways:
  * the thesis's form (4.3-41/42, D-51/52) with the errata of REFERENCE B.1 (K_P, not K_I, in
    the alpha column (4.3-39); J24' = d(L_f^2 h)/dTheta (4.3-26-d); J34 without the minus;
    z_dot = alpha - alpha_com for "K_I/s alpha0" (D-51-f)) and P_de realised by the servo's own
    states; like the thesis it takes delta_e0 = P delta_e,com0 (4.3-19/20), exact only at an
    equilibrium. Its poles are those of G_lon = C (sI - A)^-1 B;
  * the exact (numerical, central-difference) Jacobian of the whole loop's right-hand side.
`simulate_discrete` flies the same law objects in a sampled loop (ServoBank, zero-order-held
command, airframe integrated between samples with the surface extrapolated by its rate), as the
ROS node graph does, for comparison with the continuous reference.
"""
from dataclasses import dataclass, replace
import math

import numpy as np
from scipy import integrate, signal

from wires_control.analysis.atf import chapter4_atf, pole_summary
from wires_control.chapter4_experiment import DEG, ZETA_DEFAULT, Experiment
from wires_control.servo import ServoBank
from wires_plant.longitudinal import LongitudinalModel
from wires_plant.trim import chapter4_trim

SETTLING_BAND = 0.02
_JACOBIAN_STEPS = np.array([1e-4, 1e-6, 1e-5, 1e-6, 1e-7, 1e-5, 1e-7])  # V, alpha, Q, Theta, de, de_dot, z


@dataclass
class Run:
    t: np.ndarray              # [s]
    states: np.ndarray         # rows: V, alpha, Q, Theta, delta_e, delta_e_dot (, z) per sample
    delta_e_com: np.ndarray    # [rad] (discrete runs; None for continuous ones: see command_history)
    diverged: bool


def initial_state(experiment):
    """Glide trim at the start angle of attack (4.4-1..4.4-6), servo at rest."""
    trim = chapter4_trim(experiment.alpha_start_deg * DEG)
    airspeed, pitch, delta_e = trim.airspeed_mps, trim.pitch_rad, trim.elevator_rad
    state = [airspeed, experiment.alpha_start_deg * DEG, 0.0, pitch, delta_e, 0.0]
    return np.array(state + [0.0] if experiment.pid else state)


def closed_loop_rhs(experiment, model, law, servo_a, servo_b):
    """Right-hand side of the whole loop: x1 (4), servo [delta_e, delta_e_dot], PID integral."""
    alpha_com = experiment.alpha_end_deg * DEG

    def rhs(_t, state):
        x1 = state[:4]
        integral = state[6] if experiment.pid else None
        delta_e_com, v, v_achieved, drift, gain = law.evaluate(x1, alpha_com, integral)
        derivative = np.empty_like(state)
        derivative[:4] = drift
        derivative[2] += gain * state[4]                                           # (4.2-5)
        derivative[4:6] = servo_a @ state[4:6] + servo_b * delta_e_com            # (A-83-a)
        if experiment.pid:
            derivative[6] = law.pseudo_input.integral_derivative(
                x1[1], alpha_com, integral, v, v_achieved if law.anti_windup else None)
        return derivative
    return rhs


def _diverged(_t, state):
    """Terminal event: alpha beyond 60 deg or airspeed below 20 m/s."""
    return min(60.0 * DEG - abs(state[1]), state[0] - 20.0)


_diverged.terminal = True


def simulate_continuous(experiment, model=None):
    """Continuous-time reference run (solve_ivp, DOP853, rtol 1e-10)."""
    model = LongitudinalModel() if model is None else model
    law = experiment.law(model)
    servo_a, servo_b = experiment.servo_config().continuous_matrices()
    rhs = closed_loop_rhs(experiment, model, law, servo_a, servo_b)
    samples = np.arange(0.0, experiment.duration_s + 1e-9, experiment.output_interval_s)
    solution = integrate.solve_ivp(rhs, (0.0, experiment.duration_s), initial_state(experiment),
                                   method="DOP853", t_eval=samples, rtol=1e-10, atol=1e-12,
                                   events=_diverged)
    return Run(solution.t, solution.y.T, None, diverged=solution.status == 1 or not solution.success)


def command_history(experiment, model, run):
    """The limited elevator command at each sample of a continuous run."""
    law = experiment.law(model)
    alpha_com = experiment.alpha_end_deg * DEG
    return np.array([law.command(s[:4], alpha_com, s[6] if experiment.pid else None)[0]
                     for s in run.states])


def simulate_discrete(experiment, loop_rate_hz=100.0, model=None, substeps=4):
    """Sampled loop with the same law objects: at t_k the law computes the command from the
    state, the ServoBank advances to t_k+1 under it (zero-order hold) and the airframe is
    integrated over the interval (RK4, `substeps`) with delta_e extrapolated by its rate from
    t_k and clipped to the travel limit, as the plant node does. Returns a Run."""
    if not loop_rate_hz > 0.0:
        raise ValueError(f"loop_rate_hz must be > 0, got {loop_rate_hz}")
    model = LongitudinalModel() if model is None else model
    law = experiment.law(model)
    config = experiment.servo_config()
    servo = ServoBank([config])
    dt = 1.0 / loop_rate_hz
    steps = int(round(experiment.duration_s / dt))
    state = initial_state(experiment)
    x1 = state[:4].copy()
    servo.reset([state[4]])
    alpha_com = experiment.alpha_end_deg * DEG
    t, rows, commands = [], [], []
    h = dt / substeps
    for k in range(steps + 1):
        surface = servo.state
        integral = [float(np.ravel(law.pseudo_input.integral)[0])] if experiment.pid else []
        t.append(k * dt)
        rows.append(np.r_[x1, surface.position[0], surface.rate[0], integral])
        if not (abs(x1[1]) < 60.0 * DEG and x1[0] > 20.0):
            return Run(np.array(t), np.array(rows), np.array(commands + [np.nan]), diverged=True)
        command = law.step(dt, x1, alpha_com)
        commands.append(command)
        if k == steps:
            break
        position, rate = surface.position[0], surface.rate[0]
        servo.step(dt, [command])
        for j in range(substeps):                       # RK4 with delta_e(t) = position + rate t
            def deflection(tau):
                return min(max(position + rate * tau, -config.travel_limit_rad), config.travel_limit_rad)
            tau = j * h
            k1 = model.derivative(x1, deflection(tau))
            k2 = model.derivative(x1 + 0.5 * h * k1, deflection(tau + 0.5 * h))
            k3 = model.derivative(x1 + 0.5 * h * k2, deflection(tau + 0.5 * h))
            k4 = model.derivative(x1 + h * k3, deflection(tau + h))
            x1 = x1 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return Run(np.array(t), np.array(rows), np.array(commands), diverged=False)


def step_metrics(experiment, run):
    """Metrics of the alpha step of a run (see response_metrics)."""
    start, end = experiment.alpha_start_deg * DEG, experiment.alpha_end_deg * DEG
    return response_metrics(run.t, (run.states[:, 1] - start) / (end - start), run.diverged)


def response_metrics(t, response, diverged=False):
    """Of a unit-step response: overshoot [%], 2 % settling time [s] (None if it does not settle
    within the record), stable (settled in the band at the end, not diverged) and the oscillation
    growth (largest |error| in the last quarter of the record over that in the first quarter:
    about 0 when it converges, >= 1 for a sustained or growing oscillation)."""
    error = np.asarray(response) - 1.0
    overshoot = float(max(0.0, np.max(error)) * 100.0)
    outside = np.nonzero(np.abs(error) > SETTLING_BAND)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] + 1 < len(t):
        settling = _band_crossing(t, error, outside[-1])
    else:
        settling = None
    quarter = max(len(t) // 4, 1)
    growth = float(np.max(np.abs(error[-quarter:])) / max(np.max(np.abs(error[:quarter])), 1e-12))
    stable = (not diverged) and settling is not None
    return {"overshoot_pct": overshoot, "settling_time_s": settling, "stable": bool(stable),
            "oscillation_growth": growth}


def linear_step_metrics(num, den, duration_s, interval_s):
    """response_metrics of a transfer function's unit-step response (normalised by its DC gain)."""
    t = np.arange(0.0, duration_s + 1e-9, interval_s)
    _, y = signal.step((num, den), T=t)
    return response_metrics(t, y / (np.polyval(num, 0.0) / np.polyval(den, 0.0)))


def _band_crossing(t, error, index):
    """Time of the last entry into the band between samples index and index + 1 (linear)."""
    e0, e1 = abs(error[index]), abs(error[index + 1])
    fraction = (e0 - SETTLING_BAND) / (e0 - e1) if e0 != e1 else 0.0
    return float(t[index] + fraction * (t[index + 1] - t[index]))


def thesis_linearization(experiment, model, law, state):
    """State matrix of (4.3-41) (PD) or (D-51) (PID) at one instant, with P_de realised by the
    servo's states: [v_c, alpha, q, theta, (z), eta, eta_dot], eta = P_de (c dx + ...), where
    c = -(J2' + K_D J2 + K_P e_alpha) (- K_I for z), J2 = grad f12, J2' = grad L_f^2 h."""
    x1 = state[:4]
    pseudo = law.pseudo_input
    kp, kd = float(pseudo.kp), float(pseudo.kd)
    jac = model.jacobian(x1)                         # J of f1 alone: rows 1, 2, 4 and J3 of (4.3-25)
    grad_lf2h = _gradient(lambda x: law.lie_derivatives(x)[1], x1, _JACOBIAN_STEPS[:4])   # J2'
    feedback = -(grad_lf2h + kd * jac[1])
    feedback[1] -= kp                                # K_P in the alpha column (errata 4.3-39)
    omega, zeta = 2.0 * math.pi * experiment.omega_act_hz, experiment.zeta_act
    n_int = 1 if experiment.pid else 0
    size = 6 + n_int
    a = np.zeros((size, size))
    a[:4, :4] = jac
    eta = 4 + n_int
    a[2, eta] = 1.0                                  # q_dot = J3 dx + eta
    if experiment.pid:
        a[4, 1] = 1.0                                # z_dot = alpha - alpha_com (D-51-f, REFERENCE B.1)
        a[eta + 1, 4] = -omega ** 2 * float(pseudo.ki)
    a[eta, eta + 1] = 1.0
    a[eta + 1, :4] = omega ** 2 * feedback
    a[eta + 1, eta] = -omega ** 2
    a[eta + 1, eta + 1] = -2.0 * zeta * omega
    return a


def loop_jacobian(rhs, state):
    """Exact (central-difference) Jacobian of the whole loop's right-hand side."""
    return np.column_stack([
        (rhs(0.0, state + e) - rhs(0.0, state - e)) / (2.0 * e[i])
        for i, e in enumerate(np.diag(_JACOBIAN_STEPS[:state.size]))])


def _gradient(function, x, steps):
    grad = np.empty(x.size)
    for i, h in enumerate(steps):
        e = np.zeros(x.size)
        e[i] = h
        grad[i] = (function(x + e) - function(x - e)) / (2.0 * h)
    return grad


def eigen_sample_indices(experiment, run):
    every = max(int(round(experiment.sample_interval_s / experiment.output_interval_s)), 1)
    return np.arange(0, len(run.t), every)


def eigenvalue_history(experiment, model, run):
    """Eigenvalues of the thesis linearization and of the exact loop Jacobian every
    sample_interval_s: (t, thesis[n_t, n], exact[n_t, n])."""
    indices = eigen_sample_indices(experiment, run)
    law = experiment.law(model)
    servo_a, servo_b = experiment.servo_config().continuous_matrices()
    rhs = closed_loop_rhs(experiment, model, law, servo_a, servo_b)
    thesis, exact = [], []
    for state in run.states[indices]:
        thesis.append(_sorted(np.linalg.eigvals(thesis_linearization(experiment, model, law, state))))
        exact.append(_sorted(np.linalg.eigvals(loop_jacobian(rhs, state))))
    return run.t[indices], np.array(thesis), np.array(exact)


def _sorted(values):
    return values[np.lexsort((values.imag, values.real))]


def _eigen_json(t, values):
    return {"t": [float(x) for x in t], "re": values.real.tolist(), "im": values.imag.tolist()}


def _trim_json(alpha_deg):
    trim = chapter4_trim(alpha_deg * DEG)
    return {"airspeed_mps": trim.airspeed_mps, "pitch_deg": trim.pitch_rad / DEG,
            "elevator_deg": trim.elevator_rad / DEG, "residual_norm": trim.residual_norm}


def analyse(experiment, model=None, eigenvalues=True):
    """The JSON-ready result of one experiment (REFERENCE B.2 keys and more) and the run."""
    model = LongitudinalModel() if model is None else model
    run = simulate_continuous(experiment, model)
    metrics = step_metrics(experiment, run)
    omega_att = 2.0 * math.pi * experiment.omega_att_hz
    atf_num, atf_den = chapter4_atf(omega_att, 2.0 * math.pi * experiment.omega_act_hz,
                                    experiment.zeta_att, experiment.zeta_act, experiment.pid)
    ideal_num, ideal_den = experiment.law(model).pseudo_input.ideal_transfer()
    atf = pole_summary(atf_den)
    result = {
        "trim_start": _trim_json(experiment.alpha_start_deg),
        "trim_end": _trim_json(experiment.alpha_end_deg),
        **metrics,
        "diverged": run.diverged,
        "command_limit_deg": (experiment.command_limit_deg if math.isfinite(experiment.command_limit_deg)
                              else None),
        "atf_poles": atf["poles"],
        "atf_stable": atf["stable"],
        "ideal_poles": pole_summary(ideal_den)["poles"],
        "atf_step": linear_step_metrics(atf_num, atf_den, experiment.duration_s,
                                        experiment.output_interval_s),
        "ideal_step": linear_step_metrics(ideal_num, ideal_den, experiment.duration_s,
                                          experiment.output_interval_s),
    }
    if eigenvalues:
        t, thesis, exact = eigenvalue_history(experiment, model, run)
        result["closed_loop_eigenvalues"] = _eigen_json(t, thesis)
        result["loop_jacobian_eigenvalues"] = _eigen_json(t, exact)
    return result, run


def sweep(experiment, frequencies_hz, model=None):
    """Stability, overshoot, settling, ATF poles and the thesis-linearization eigenvalues at the
    end of the run, against the actuator frequency (figure 4.4-12)."""
    model = LongitudinalModel() if model is None else model
    keys = ("overshoot_pct", "settling_time_s", "stable", "oscillation_growth")
    rows = {"omega_act_hz": [], "frequency_ratio": [], **{k: [] for k in keys},
            "atf_poles": [], "final_eigenvalues": []}
    for frequency in frequencies_hz:
        case = replace(experiment, omega_act_hz=float(frequency))
        run = simulate_continuous(case, model)
        metrics = step_metrics(case, run)
        rows["omega_act_hz"].append(float(frequency))
        rows["frequency_ratio"].append(float(frequency) / experiment.omega_att_hz)
        for key in keys:
            rows[key].append(metrics[key])
        rows["atf_poles"].append(pole_summary(chapter4_atf(
            2.0 * math.pi * case.omega_att_hz, 2.0 * math.pi * case.omega_act_hz, case.zeta_att,
            case.zeta_act, case.pid)[1])["poles"])
        final = np.linalg.eigvals(thesis_linearization(case, model, case.law(model), run.states[-1]))
        rows["final_eigenvalues"].append([[float(v.real), float(v.imag)] for v in _sorted(final)])
    return rows


# --- CLI ----------------------------------------------------------------------------------------
def register(subparsers):
    from wires_control.analysis.cli import add_common_options
    parser = subparsers.add_parser("hdi-longitudinal",
                                   help="chapter-4 alpha step under HDI with a second-order servo")
    parser.add_argument("--omega-act-hz", type=float, required=True, help="actuator natural frequency [Hz]")
    parser.add_argument("--omega-att-hz", type=float, default=1.0, help="alpha natural frequency [Hz]")
    parser.add_argument("--zeta-att", type=float, default=ZETA_DEFAULT)
    parser.add_argument("--zeta-act", type=float, default=ZETA_DEFAULT)
    parser.add_argument("--pid", action="store_true", help="PID pseudo-input (appendix D)")
    parser.add_argument("--integrator-limit", type=float, default=math.inf,
                        help="PID integrator clamp [rad s] (default none)")
    parser.add_argument("--no-anti-windup", action="store_true",
                        help="PID without back-calculation (the thesis's diverging run)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--command-limit-deg", type=float, default=math.inf,
                        help="elevator command limit [deg] (default none, as table 4.4-1; chapter 5: 20)")
    parser.add_argument("--sweep", action="store_true",
                        help="also sweep the actuator frequency 2..10 Hz in 0.1 Hz steps")
    add_common_options(parser)
    parser.set_defaults(func=run_cli)


def run_cli(args):
    experiment = Experiment(omega_act_hz=args.omega_act_hz, omega_att_hz=args.omega_att_hz,
                            zeta_att=args.zeta_att, zeta_act=args.zeta_act, pid=args.pid,
                            integrator_limit_rad_s=args.integrator_limit,
                            anti_windup=not args.no_anti_windup, duration_s=args.duration,
                            command_limit_deg=args.command_limit_deg)
    model = LongitudinalModel()
    result, run = analyse(experiment, model)
    sweep_rows = None
    if args.sweep:
        sweep_rows = sweep(experiment, np.round(np.arange(2.0, 10.0 + 1e-9, 0.1), 10), model)
        result["sweep"] = sweep_rows
    if args.plot:
        write_plots(args.plot, experiment, model, run, result, sweep_rows)
    return result


def write_plots(directory, experiment, model, run, result, sweep_rows=None):
    """PNG figures like thesis figures 4.4-1..4.4-12 (D-6..D-15 with --pid)."""
    import os
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(directory, exist_ok=True)
    tag = (f"act{experiment.omega_act_hz:g}hz_att{experiment.omega_att_hz:g}hz"
           + ("_pid" if experiment.pid else ""))
    start, end = experiment.alpha_start_deg, experiment.alpha_end_deg
    atf = chapter4_atf(2.0 * math.pi * experiment.omega_att_hz, 2.0 * math.pi * experiment.omega_act_hz,
                       experiment.zeta_att, experiment.zeta_act, experiment.pid)
    ideal = experiment.law(model).pseudo_input.ideal_transfer()
    linear = {name: start + (end - start) * signal.step(tf, T=run.t)[1]
              for name, tf in (("ATF (4.3-6)" if not experiment.pid else "ATF (D-50)", atf),
                               ("pseudo-input only", ideal))}
    # time histories (figures 4.4-1..4.4-5)
    fig, axes = plt.subplots(3, 2, figsize=(10, 9))
    panels = [(0, 1.0, "airspeed [m/s]"), (1, 1 / DEG, "alpha [deg]"), (2, 1 / DEG, "Q [deg/s]"),
              (3, 1 / DEG, "pitch [deg]"), (4, 1 / DEG, "delta_e [deg]")]
    for ax, (column, scale, label) in zip(axes.flat, panels):
        ax.plot(run.t, run.states[:, column] * scale, label="nonlinear loop")
        if column == 1:
            for name, values in linear.items():
                ax.plot(run.t, values, "--", label=name)
            ax.legend(fontsize=8)
        if column == 4:
            commands = (run.delta_e_com if run.delta_e_com is not None
                        else command_history(experiment, model, run))
            ax.plot(run.t, commands / DEG, ":", label="command")
            ax.legend(fontsize=8)
        ax.set_ylabel(label)
        ax.grid(True)
    axes.flat[5].plot(run.t, run.states[:, 1] / DEG, label="nonlinear loop")
    for name, values in linear.items():
        axes.flat[5].plot(run.t, values, "--", label=name)
    axes.flat[5].set_xlim(0.0, 1.0)
    axes.flat[5].set_ylabel("alpha [deg], 0-1 s (fig. 4.4-6)")
    axes.flat[5].grid(True)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"alpha step {start:g} -> {end:g} deg, actuator {experiment.omega_act_hz:g} Hz, "
                 f"alpha {experiment.omega_att_hz:g} Hz" + (" (PID)" if experiment.pid else ""))
    fig.tight_layout()
    fig.savefig(os.path.join(directory, f"response_{tag}.png"), dpi=110)
    plt.close(fig)
    # eigenvalues (figures 4.4-7..4.4-11)
    if "closed_loop_eigenvalues" in result:
        fig, ax = plt.subplots(figsize=(7, 6))
        for key, marker, label in (("closed_loop_eigenvalues", "o", "closed loop (4.3-42), each instant"),
                                   ("loop_jacobian_eigenvalues", ".", "exact loop Jacobian, each instant")):
            data = result[key]
            ax.plot(np.ravel(data["re"]), np.ravel(data["im"]), marker, markersize=4, fillstyle="none",
                    linestyle="none", label=label, alpha=0.6)
        for poles, marker, label in ((result["atf_poles"], "x", "ATF"),
                                     (result["ideal_poles"], "+", "ideal")):
            poles = np.array(poles)
            ax.plot(poles[:, 0], poles[:, 1], marker, markersize=11, label=label)
        ax.axvline(0.0, color="k", linewidth=0.5)
        ax.set_xlabel("Re [rad/s]")
        ax.set_ylabel("Im [rad/s]")
        ax.legend(fontsize=8)
        ax.grid(True)
        fig.tight_layout()
        fig.savefig(os.path.join(directory, f"eigenvalues_{tag}.png"), dpi=110)
        plt.close(fig)
    if sweep_rows is not None:
        _plot_sweep(plt, os.path.join(directory, "sweep"), sweep_rows, experiment)


def _plot_sweep(plt, stem, rows, experiment):
    """Eigenvalue loci (figure 4.4-12) and stability / overshoot against the frequency ratio."""
    fig, ax = plt.subplots(figsize=(7, 6))
    colours = plt.cm.viridis(np.linspace(0.0, 1.0, len(rows["omega_act_hz"])))
    for colour, atf, final in zip(colours, rows["atf_poles"], rows["final_eigenvalues"]):
        atf, final = np.array(atf), np.array(final)
        ax.plot(atf[:, 0], atf[:, 1], "x", color=colour, markersize=5)
        ax.plot(final[:, 0], final[:, 1], "o", color=colour, markersize=3, fillstyle="none")
    ax.axvline(0.0, color="k", linewidth=0.5)
    ax.set_xlabel("Re [rad/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title(f"x ATF, o closed loop at the end; actuator {rows['omega_act_hz'][0]:g}-"
                 f"{rows['omega_act_hz'][-1]:g} Hz, alpha {experiment.omega_att_hz:g} Hz", fontsize=9)
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(stem + "_eigenvalues.png", dpi=110)
    plt.close(fig)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ratio = np.array(rows["frequency_ratio"])
    stable = np.array(rows["stable"])
    ax1.plot(ratio, rows["overshoot_pct"], "-")
    ax1.plot(ratio[~stable], np.array(rows["overshoot_pct"])[~stable], "rx", label="not settled")
    ax1.set_ylabel("overshoot [%]")
    ax1.legend(fontsize=8)
    ax1.grid(True)
    settling = [np.nan if s is None else s for s in rows["settling_time_s"]]
    ax2.plot(ratio, settling, "-")
    ax2.set_ylabel("2 % settling time [s]")
    ax2.set_xlabel("actuator / alpha natural frequency")
    ax2.grid(True)
    fig.tight_layout()
    fig.savefig(stem + "_metrics.png", dpi=110)
    plt.close(fig)
