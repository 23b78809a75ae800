"""NAL TM-600 analyses on the table-1 aircraft (REFERENCE A.3): `./scripts/analyze tm600`.

Loop L(s) = -K_q (1 + T_q s) N_de^q / [Delta (1 + T_a s)], closed loop 1 + L = 0; phase margin =
smallest |180 deg + angle L| over all gain crossovers (K_q = 1). Gust responses use the extended
models (2.7)/(2.9), the Dryden covariances (2.15)/(2.16) with the closed loops (3.18), (3.23),
(4.6), (4.8), all built from the corrected B1 of REFERENCE A.2 (so a13, a23, a24, B5, h4, h6 come
out corrected). Servo: first-order lag T_a de' = -de + u, TM-600 (2.4); T_a = 0 means no servo.
`--fly` flies a scenario's SAS through the node graph in Dryden turbulence and compares sigma_q of
the recording with the Lyapunov sigma_q of the same airframe, K_q, T_q, T_a and turbulence.
"""
import math
from dataclasses import replace

import numpy as np
from scipy import optimize
from scipy.linalg import expm, solve_continuous_lyapunov
from scipy.signal import lsim

from wires_control.sas import PitchSAS
from wires_plant.gusts import OneMinusCosineGust
from wires_plant.short_period import load_tm600_table1
from wires_plant.turbulence import mil_f_8785c_parameters, noise_intensity, vertical_shaping_filter

Q_INDEX = 1   # q in x = [w, q, ...]
MARGIN_CASES = {"no_servo": (0.0, 0.0), "Ta0.1": (0.1, 0.0), "Ta0.2": (0.2, 0.0), "Ta0.5": (0.5, 0.0),
                "Ta0.2_Tq0.1": (0.2, 0.1), "Ta0.2_Tq0.2": (0.2, 0.2), "Ta0.2_Tq0.5": (0.2, 0.5)}
GUST_GAIN = 0.6
GUST_CASES = {"Ta0.2": (0.2, 0.0), "Ta0.5": (0.5, 0.0), "Ta0.5_Tq0.2": (0.5, 0.2), "Ta0.5_Tq0.5": (0.5, 0.5)}
DRYDEN_CASES = {"no_servo": (0.0, 0.0), "Ta0.2": (0.2, 0.0), "Ta0.5": (0.5, 0.0),
                "Ta0.2_Tq0.2": (0.2, 0.2), "Ta0.5_Tq0.5": (0.5, 0.5),          # figures 8, 13
                "Ta0.2_Tq0.05": (0.2, 0.05), "Ta0.2_Tq0.5": (0.2, 0.5),
                "Ta0.5_Tq0.1": (0.5, 0.1), "Ta0.5_Tq1.0": (0.5, 1.0)}
DRYDEN_GAINS = np.linspace(0.0, 1.0, 11)
NOISE_CONVENTION = ("two-sided white-noise intensity N = sigma_wg^2 L / U0 (E[n(t) n(t+tau)] = N delta(tau)) "
                    "in A X + X A^T + b N b^T = 0, giving sigma_wg in the time domain; the paper's "
                    "N = sigma_wg^2 L / (pi U0) is the one-sided PSD level and scales every sigma by 1/sqrt(pi)")


# ---------------------------------------------------------------- transfer functions
def loop_polynomials(derivatives, sas, servo_time_constant):
    """(num, den) of L(s) = -C(s) N_de^q / [Delta (1 + T_a s)] with C(s) = K_q (1 + T_q s)."""
    num = -np.polymul(sas.feedback_polynomial(), derivatives.elevator_numerator())
    den = np.polymul(derivatives.characteristic_polynomial(), [servo_time_constant, 1.0])
    return np.trim_zeros(num, "f"), np.trim_zeros(den, "f")


def closed_loop_poles(derivatives, sas, servo_time_constant):
    """Roots of den + num = 0 (1 + L = 0)."""
    num, den = loop_polynomials(derivatives, sas, servo_time_constant)
    return np.roots(np.polyadd(den, num))


def gain_crossovers(num, den, omega_min=1e-3, omega_max=1e3):
    """All omega [rad/s] with |num/den (j omega)| = 1 (log-grid bracketing, Brent refinement)."""
    def log_gain(w):
        return math.log(abs(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)))
    grid = np.logspace(math.log10(omega_min), math.log10(omega_max), 4001)
    values = np.array([log_gain(w) for w in grid])
    brackets = np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]
    return [optimize.brentq(log_gain, grid[i], grid[i + 1], xtol=1e-13) for i in brackets]


def phase_margin_deg(num, den):
    """Smallest |180 + angle L(j omega_c)| over the gain crossovers [deg] (REFERENCE A.3)."""
    margins = [abs(_wrap_deg(180.0 + math.degrees(np.angle(np.polyval(num, 1j * w) / np.polyval(den, 1j * w)))))
               for w in gain_crossovers(num, den)]
    if not margins:
        raise ValueError("loop has no gain crossover in 1e-3..1e3 rad/s")
    return min(margins)


def _wrap_deg(angle):
    return (angle + 180.0) % 360.0 - 180.0


def short_period_damping(poles):
    """Damping of the complex pair (1 if every pole is real)."""
    complex_poles = [p for p in poles if p.imag > 1e-9]
    if not complex_poles:
        return 1.0
    return min(-p.real / abs(p) for p in complex_poles)


def max_short_period_damping(derivatives, servo_time_constant, gain_max=100.0):
    """Largest short-period damping over K_q in [0, gain_max] with rate feedback only."""
    def damping(gain):
        return short_period_damping(closed_loop_poles(derivatives, PitchSAS(gain), servo_time_constant))
    gains = np.concatenate([[0.0], np.logspace(-3, math.log10(gain_max), 600)])
    values = np.array([damping(k) for k in gains])
    i = int(np.argmax(values))
    lo, hi = gains[max(i - 1, 0)], gains[min(i + 1, len(gains) - 1)]
    best = optimize.minimize_scalar(lambda k: -damping(k), bounds=(lo, hi), method="bounded",
                                    options={"xatol": 1e-10})
    return max(values[i], -best.fun)


def bode_asymptotes(derivatives, servo_time_constant=0.0, lead_time_s=0.0):
    """Static gains and corner frequencies of the factors of L (TM-600 3.2, 4.2), K_q = 1."""
    numerator, delta = derivatives.elevator_numerator(), derivatives.characteristic_polynomial()
    result = {"minus_N_static_gain": -numerator[1], "minus_N_corner_rad_s": abs(numerator[1] / numerator[0]),
              "inv_Delta_static_gain": 1.0 / delta[2], "inv_Delta_corner_rad_s": math.sqrt(delta[2])}
    if servo_time_constant > 0.0:
        result["servo_corner_rad_s"] = 1.0 / servo_time_constant
    if lead_time_s > 0.0:
        result["lead_corner_rad_s"] = 1.0 / lead_time_s
    return result


# ---------------------------------------------------------------- state space
def gust_1cos_model(derivatives):
    """TM-600 (2.7): x3 = [w, q, w_g], (A3, b_de, b_v) with v = w_g' as input (corrected B3)."""
    A1, B1 = derivatives.state_matrices()
    A = np.zeros((3, 3))
    A[:2, :2], A[:2, 2] = A1, B1[:, 1]
    return A, np.r_[B1[:, 0], 0.0], np.r_[B1[:, 2], 1.0]


def dryden_model(derivatives, scale_length_m, sigma_mps):
    """TM-600 (2.15): x5 = [w, q, z1, z2], (A5, b_de, b_n, N) with the shaping filter (2.11)-(2.14).

    w_g = c z and w_g' = c F z + (c g) n substituted into (2.3): gives the corrected a13, a14,
    a23, a24 and B5(2,2) of REFERENCE A.2 items 3-5.
    """
    A1, B1 = derivatives.state_matrices()
    F, g, c, intensity = vertical_shaping_filter(derivatives.airspeed, scale_length_m, sigma_mps)
    A = np.zeros((4, 4))
    A[:2, :2] = A1
    A[:2, 2:] = np.outer(B1[:, 1], c) + np.outer(B1[:, 2], c @ F)
    A[2:, 2:] = F
    return A, np.r_[B1[:, 0], 0.0, 0.0], np.r_[B1[:, 2] * (c @ g), g], intensity


def closed_loop(A, b_de, b_d, sas, servo_time_constant):
    """Closed loop x' = Acl x + bcl d with u = K_q (q + T_q q'); returns (Acl, bcl, C, D).

    Rows of C, D: q and de. T_a > 0 appends de as a state (TM-600 (2.5), (2.9), (2.16));
    q' is taken from the state equation including the disturbance d (h4, h6 of (4.5), (4.7)).
    """
    n = A.shape[0]
    e_q = np.zeros(n)
    e_q[Q_INDEX] = 1.0
    k, t_q = sas.gain_q, sas.lead_time_s
    if servo_time_constant > 0.0:
        Aa = np.zeros((n + 1, n + 1))
        Aa[:n, :n], Aa[:n, n], Aa[n, n] = A, b_de, -1.0 / servo_time_constant
        ba = np.r_[b_d, 0.0]
        e_qa = np.r_[e_q, 0.0]
        b_u = np.zeros(n + 1)
        b_u[n] = 1.0 / servo_time_constant
        k_x = k * (e_qa + t_q * e_qa @ Aa)               # K_q T H'
        k_d = k * t_q * (e_qa @ ba)                      # K_q T h
        Acl = Aa + np.outer(b_u, k_x)
        bcl = ba + b_u * k_d
        C = np.vstack([e_qa, np.eye(n + 1)[n]])
        return Acl, bcl, C, np.zeros(2)
    loop = 1.0 - k * t_q * (e_q @ b_de)
    if abs(loop) < 1e-12:
        raise ValueError("algebraic loop 1 - K_q T_q M'_de is singular")
    k_x = k * (e_q + t_q * e_q @ A) / loop
    k_d = k * t_q * (e_q @ b_d) / loop
    Acl = A + np.outer(b_de, k_x)
    bcl = b_d + b_de * k_d
    return Acl, bcl, np.vstack([e_q, k_x]), np.array([0.0, k_d])


def gust_response(case, sas, servo_time_constant, duration_s=8.0, dt=1e-3):
    """1-cosine gust (2.6)/(2.8) response of the closed loop (3.14)/(3.16)/(4.6): (t, q, de)."""
    gust = OneMinusCosineGust(case.gust_amplitude_mps, case.gust_length_m)
    U0 = case.derivatives.airspeed
    t = np.arange(0.0, duration_s + 0.5 * dt, dt)
    v = np.array([gust.rate(ti, U0) for ti in t])
    Acl, bcl, C, D = closed_loop(*gust_1cos_model(case.derivatives), sas, servo_time_constant)
    _, y, _ = lsim((Acl, bcl[:, None], C, D[:, None]), v, t, interp=True)
    return t, y[:, 0], y[:, 1]


def dryden_covariance(case, sas, servo_time_constant):
    """Steady-state (sigma_q [rad/s], sigma_de [rad]) by the Lyapunov equation (3.20), (3.25)."""
    A, b_de, b_n, intensity = dryden_model(case.derivatives, case.dryden_scale_length_m, case.dryden_sigma_mps)
    Acl, bcl, C, D = closed_loop(A, b_de, b_n, sas, servo_time_constant)
    if np.any(D != 0.0):
        raise ValueError("white noise feeds the elevator directly: sigma_de is unbounded")
    X = solve_continuous_lyapunov(Acl, -intensity * np.outer(bcl, bcl))
    return tuple(math.sqrt(c @ X @ c) for c in C)


def discretize_with_noise(A, b, intensity, dt):
    """Exact (Phi, Qd) of x' = A x + b n, E[n n'] = N delta (Van Loan)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, intensity * np.outer(b, b), A.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    return Phi, Phi @ E[:n, n:]


def dryden_monte_carlo(case, configurations, seed=600, chains=64, duration_s=300.0, burn_in_s=30.0, dt=0.05):
    """Monte-Carlo (sigma_q, sigma_de) of the exactly discretised closed loops driven by sampled
    white noise of the same intensity; configurations = [(sas, T_a), ...], simulated as a batch."""
    A, b_de, b_n, intensity = dryden_model(case.derivatives, case.dryden_scale_length_m, case.dryden_sigma_mps)
    size = A.shape[0] + 1
    count = len(configurations)
    Phi = np.zeros((count, size, size))
    Lq = np.zeros((count, size, size))
    C = np.zeros((count, 2, size))
    for i, (sas, servo_time_constant) in enumerate(configurations):
        Acl, bcl, Ci, _ = closed_loop(A, b_de, b_n, sas, servo_time_constant)
        n = Acl.shape[0]
        Phi_i, Q_i = discretize_with_noise(Acl, bcl, intensity, dt)
        Phi[i, :n, :n], C[i, :, :n] = Phi_i, Ci
        eigenvalues, vectors = np.linalg.eigh(0.5 * (Q_i + Q_i.T))   # Qd may be singular (K_q = 0)
        Lq[i, :n, :n] = vectors * np.sqrt(np.clip(eigenvalues, 0.0, None))
    rng = np.random.default_rng(seed)
    x = np.zeros((count, chains, size))
    burn, steps = int(round(burn_in_s / dt)), int(round(duration_s / dt))
    sum_sq = np.zeros((count, 2))
    Phi_T, Lq_T, C_T = (np.ascontiguousarray(M.transpose(0, 2, 1)) for M in (Phi, Lq, C))
    noise = np.empty((count, chains, size))
    for k in range(steps):
        x = x @ Phi_T + rng.standard_normal(out=noise) @ Lq_T
        if k >= burn:
            y = x @ C_T
            sum_sq += np.einsum("sco,sco->so", y, y)
    return np.sqrt(sum_sq / ((steps - burn) * chains))


# ---------------------------------------------------------------- a flown scenario
FLY_BURN_IN_S = 5.0      # start transient left out of a recorded sigma (airframe starts at rest)


def scenario_loop(scenario):
    """(case, sas, T_a) a scenario flies: the table-1 airframe with the vertical Dryden sigma and
    scale length the plant's turbulence has at plant.initial.altitude_m (MIL-F-8785C times
    sigma_scale, wires_plant.turbulence), control.sas and the first-order servo time constant."""
    if scenario.plant.model != "short_period" or scenario.control.law != "sas":
        raise ValueError("plant.model / control.law: the TM-600 loop needs short_period and sas, "
                         f"got {scenario.plant.model} / {scenario.control.law}")
    if scenario.actuators.model != "first_order":
        raise ValueError(f"actuators.model: {scenario.actuators.model!r}; TM-600 (2.4) is first_order")
    turbulence = scenario.environment.turbulence
    if not turbulence.enabled:
        raise ValueError("environment.turbulence.enabled: false; sigma_q needs Dryden turbulence")
    sigma, length = mil_f_8785c_parameters(scenario.plant.initial.altitude_m, turbulence.intensity,
                                           turbulence.scale_length_m)
    case = replace(load_tm600_table1(), dryden_sigma_mps=turbulence.sigma_scale * sigma[2],
                   dryden_scale_length_m=length[2])
    sas = PitchSAS(scenario.control.sas.gain_kq, scenario.control.sas.lead_tq_s)
    return case, sas, scenario.actuators.time_constant_s


def rms_sampling_error(A, b, c, intensity, duration_s):
    """Relative standard deviation of the RMS over duration_s of y = c x, x' = A x + b n (white n
    of intensity N, stationary): var(s^2) = (4/T) int_0^inf R(tau)^2 dtau for a long Gaussian
    record, and with R(tau) = c e^{A tau} X c^T that integral is c Y c^T, where
    A X + X A^T + N b b^T = 0 and A Y + Y A^T + X c^T c X = 0."""
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"duration_s must be finite and > 0 s, got {duration_s}")
    X = solve_continuous_lyapunov(A, -intensity * np.outer(b, b))
    Y = solve_continuous_lyapunov(A, -np.outer(X @ c, X @ c))
    return math.sqrt(c @ Y @ c / duration_s) / (c @ X @ c)


def sigma_q_sampling_error(case, sas, servo_time_constant, duration_s):
    """rms_sampling_error of q in the closed loop (3.18)/(4.8) driven by the Dryden filter."""
    A, b_de, b_n, intensity = dryden_model(case.derivatives, case.dryden_scale_length_m, case.dryden_sigma_mps)
    Acl, bcl, C, _ = closed_loop(A, b_de, b_n, sas, servo_time_constant)
    return rms_sampling_error(Acl, bcl, C[0], intensity, duration_s)


def sigma_from_recording(recording, burn_in_s=FLY_BURN_IN_S):
    """(sigma_q [rad/s], record length [s]): RMS of the recorded pitch rate (odometry) after
    burn_in_s (the Lyapunov sigma is the RMS about the zero mean)."""
    odometry = recording.series.get("odometry")
    if odometry is None or len(odometry) == 0:
        raise ValueError("recording has no odometry")
    keep = odometry.t >= burn_in_s
    if np.count_nonzero(keep) < 2:
        raise ValueError(f"burn_in_s {burn_in_s} s leaves no record (record ends at {odometry.t[-1]} s)")
    q = odometry["rates_body"][keep, Q_INDEX]
    return float(np.sqrt(np.mean(q * q))), float(odometry.t[keep][-1] - odometry.t[keep][0])


def compare_recording(recording, scenario, burn_in_s=FLY_BURN_IN_S):
    """sigma_q of a recorded flight against the Lyapunov prediction (3.20) for the scenario."""
    case, sas, servo_time_constant = scenario_loop(scenario)
    measured, length = sigma_from_recording(recording, burn_in_s)
    predicted = dryden_covariance(case, sas, servo_time_constant)[0]
    error = sigma_q_sampling_error(case, sas, servo_time_constant, length)
    return {"Kq": sas.gain_q, "Tq_s": sas.lead_time_s, "Ta_s": servo_time_constant,
            "sigma_wg_mps": case.dryden_sigma_mps, "scale_length_m": case.dryden_scale_length_m,
            "record_s": length, "sigma_q_measured_deg_s": math.degrees(measured),
            "sigma_q_lyapunov_deg_s": math.degrees(predicted),
            "relative_difference": measured / predicted - 1.0,
            "relative_sampling_error_1sigma": float(error)}


# ---------------------------------------------------------------- the report
def analyze(case=None, monte_carlo=True):
    """Every number of REFERENCE A.3 (plus extras) as a JSON-ready dict."""
    case = case or load_tm600_table1()
    d = case.derivatives
    poles = np.roots(d.characteristic_polynomial())
    poles = sorted(poles, key=lambda p: -p.imag)
    omega_n = abs(poles[0])
    result = {"open_loop": {"poles": [[p.real, p.imag] for p in poles], "omega_n": omega_n,
                            "zeta": -poles[0].real / omega_n, "zero": float(np.roots(d.elevator_numerator())[0].real),
                            "M_w_prime": d.M_w_prime, "M_q_prime": d.M_q_prime,
                            "M_delta_e_prime": d.M_delta_e_prime, "M_w_double_prime": d.M_w_double_prime}}
    result["phase_margin_deg"] = {name: phase_margin_deg(*loop_polynomials(d, PitchSAS(1.0, t_q), t_a))
                                  for name, (t_a, t_q) in MARGIN_CASES.items()}
    result["max_damping_q_only"] = {f"Ta{t_a}": max_short_period_damping(d, t_a) for t_a in (0.1, 0.2, 0.5)}
    result["bode_asymptotes"] = {name: bode_asymptotes(d, t_a, t_q) for name, (t_a, t_q) in MARGIN_CASES.items()}

    _, q_ref, _ = gust_response(case, PitchSAS(GUST_GAIN), 0.0)
    peak_ref = np.max(np.abs(q_ref))
    peaks, ratios, deviation = {"no_servo": math.degrees(peak_ref)}, {}, {}
    for name, (t_a, t_q) in GUST_CASES.items():
        _, q, _ = gust_response(case, PitchSAS(GUST_GAIN, t_q), t_a)
        peaks[name] = math.degrees(np.max(np.abs(q)))
        ratios[name] = float(np.max(np.abs(q)) / peak_ref)
        deviation[name] = float(np.max(np.abs(q - q_ref)))
    result["gust_peak_q_ratio"] = ratios
    result["gust_peak_q_deg_s"] = peaks
    result["gust_Tq_equals_Ta_max_deviation_rad_s"] = deviation["Ta0.5_Tq0.5"]

    dryden = {"Kq": DRYDEN_GAINS.tolist()}
    configurations = [(PitchSAS(k, t_q), t_a) for (t_a, t_q) in DRYDEN_CASES.values() for k in DRYDEN_GAINS]
    mc = dryden_monte_carlo(case, configurations) if monte_carlo else None
    worst = 0.0
    for j, (name, (t_a, t_q)) in enumerate(DRYDEN_CASES.items()):
        sig = np.array([dryden_covariance(case, PitchSAS(k, t_q), t_a) for k in DRYDEN_GAINS])
        entry = {"sigma_q_deg_s": np.degrees(sig[:, 0]).tolist(), "sigma_de_deg": np.degrees(sig[:, 1]).tolist()}
        if mc is not None:
            mc_case = mc[j * len(DRYDEN_GAINS):(j + 1) * len(DRYDEN_GAINS)]
            entry["mc_sigma_q_deg_s"] = np.degrees(mc_case[:, 0]).tolist()
            entry["mc_sigma_de_deg"] = np.degrees(mc_case[:, 1]).tolist()
            nonzero = sig > 0.0
            worst = max(worst, float(np.max(np.abs(mc_case[nonzero] / sig[nonzero] - 1.0))))
        dryden[name] = entry
    dryden["noise_intensity_convention"] = NOISE_CONVENTION
    dryden["noise_intensity_m2_s"] = noise_intensity(d.airspeed, case.dryden_scale_length_m, case.dryden_sigma_mps)
    dryden["sigma_factor_to_paper_convention"] = 1.0 / math.sqrt(math.pi)   # multiply to compare with figs 8, 13
    if mc is not None:
        dryden["mc_max_relative_error"] = worst
    result["dryden"] = dryden
    return result


def register(subparsers):
    from wires_control.analysis.cli import add_common_options
    parser = subparsers.add_parser("tm600", help="TM-600 short-period SAS analyses (REFERENCE A.3)")
    add_common_options(parser)
    parser.add_argument("--no-monte-carlo", action="store_true", help="skip the Monte-Carlo check")
    parser.add_argument("--fly", action="store_true",
                        help="fly the SAS through the node graph in Dryden turbulence and compare "
                             "sigma_q of the recording with the Lyapunov sigma_q")
    parser.add_argument("--scenario", default=None,
                        help="scenario of --fly (default scenarios/tm600_dryden.yaml)")
    parser.add_argument("--duration-s", type=float, default=None,
                        help="simulated time of --fly [s] (default: the scenario's)")
    parser.set_defaults(func=_run)


def _fly(args):
    """Run plant, actuators, controller and recorder (ROS imported here only) and compare."""
    import tempfile
    from wires_bringup.graph import run_graph
    from wires_msgs.recording import load_recording
    from wires_msgs.scenario import SCENARIO_DIR, load_scenario
    overrides = [] if args.duration_s is None else [f"simulation.duration_s={args.duration_s}"]
    scenario = load_scenario(args.scenario or SCENARIO_DIR / "tm600_dryden.yaml", overrides)
    scenario_loop(scenario)                              # fail before flying
    run = run_graph(scenario, nodes=("plant", "actuators", "controller", "recorder"),
                    out_dir=tempfile.mkdtemp(prefix="wires_tm600_"))
    if not run.ok:
        raise RuntimeError(f"flight failed: {run.terminated_reason}")
    return {"bag_dir": run.bag_dir, **compare_recording(load_recording(run.bag_dir), scenario)}


def _run(args):
    if args.fly:
        return _fly(args)
    result = analyze(monte_carlo=not args.no_monte_carlo)
    if args.plot:
        result["plots"] = write_plots(args.plot, load_tm600_table1(), result)
    return result


# ---------------------------------------------------------------- figures
def asymptotic_bode(derivatives, omega, servo_time_constant=0.0, lead_time_s=0.0):
    """Straight-line gain [dB] and phase [deg] asymptotes of L (K_q = 1), phase tangents at the
    corner frequencies (TM-600 3.2, 4.2)."""
    numerator, delta = derivatives.elevator_numerator(), derivatives.characteristic_polynomial()
    tangent = math.degrees(0.5)          # d(phase)/d(ln omega) of a first-order factor at its corner
    omega_z, omega_sp = abs(numerator[1] / numerator[0]), math.sqrt(delta[2])
    zeta = delta[1] / (2.0 * omega_sp)
    def log_ratio(corner):
        return np.log(omega / corner)
    gain = (20 * np.log10(abs(numerator[1])) + 20 * np.log10(np.maximum(1.0, omega / omega_z))
            - 20 * np.log10(delta[2]) - 40 * np.log10(np.maximum(1.0, omega / omega_sp)))
    phase = (np.clip(45 + tangent * log_ratio(omega_z), 0, 90)
             - np.clip(90 + math.degrees(1.0 / zeta) * log_ratio(omega_sp), 0, 180))
    for time_constant, sign in ((servo_time_constant, -1.0), (lead_time_s, 1.0)):
        if time_constant > 0.0:
            gain = gain + sign * 20 * np.log10(np.maximum(1.0, omega * time_constant))
            phase = phase + sign * np.clip(45 + tangent * log_ratio(1.0 / time_constant), 0, 90)
    return gain, phase


def write_plots(directory, case, result):
    """PNG figures of root loci, Bode plots, gust responses and covariance curves; returns paths."""
    from pathlib import Path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    d = case.derivatives
    paths = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        paths.append(str(out / name))

    gains = np.concatenate([[0.0], np.logspace(-3, 1.7, 400)])
    loci = {"fig4_root_locus_q": [("no servo", 0.0, 0.0)] + [(f"Ta {ta}", ta, 0.0) for ta in (0.1, 0.2, 0.5)],
            "fig10a_root_locus_Ta0.2": [(f"Tq {tq}", 0.2, tq) for tq in (0.0, 0.1, 0.2, 0.5)],
            "fig10b_root_locus_Tq0.2": [(f"Ta {ta}", ta, 0.2) for ta in (0.1, 0.2, 0.5)]}
    for name, cases in loci.items():
        fig, ax = plt.subplots(figsize=(6, 5))
        for (label, t_a, t_q), color in zip(cases, plt.cm.tab10.colors):
            roots = np.array([closed_loop_poles(d, PitchSAS(k, t_q), t_a) for k in gains])
            ax.plot(roots.real.ravel(), roots.imag.ravel(), ".", ms=2, color=color, label=label)
            ax.plot(roots[0].real, roots[0].imag, "x", color=color, ms=8)
        ax.plot(np.roots(d.elevator_numerator()).real, [0.0], "ko", mfc="none", ms=8, label="zero z_B")
        ax.set(xlim=(-12, 1), ylim=(-8, 8), xlabel="Re [1/s]", ylabel="Im [rad/s]", title=name.replace("_", " "))
        ax.grid(True)
        ax.legend(fontsize=8)
        save(fig, name + ".png")

    omega = np.logspace(-2, 2, 800)
    for name, (t_a, t_q) in MARGIN_CASES.items():
        num, den = loop_polynomials(d, PitchSAS(1.0, t_q), t_a)
        response = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
        gain_asym, phase_asym = asymptotic_bode(d, omega, t_a, t_q)
        fig, (ax_g, ax_p) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        ax_g.semilogx(omega, 20 * np.log10(abs(response)), "k-", omega, gain_asym, "k--")
        ax_g.set(ylabel="gain [dB]", title=f"Bode {name}: PM {result['phase_margin_deg'][name]:.1f} deg")
        ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(response))), "k-", omega, phase_asym, "k--")
        ax_p.set(xlabel="omega [rad/s]", ylabel="phase [deg]")
        for ax in (ax_g, ax_p):
            ax.grid(True, which="both")
        save(fig, f"bode_{name}.png")

    gust_sets = {"fig7a_gust_no_servo": [(f"Kq {k}", PitchSAS(k), 0.0) for k in (0.0, 0.2, 0.4, 0.6)],
                 "fig7b_gust_Kq0.6": [("no servo", PitchSAS(0.6), 0.0), ("Ta 0.2", PitchSAS(0.6), 0.2),
                                      ("Ta 0.5", PitchSAS(0.6), 0.5)],
                 "fig12_gust_Ta0.5_Kq0.6": [(f"Tq {tq}", PitchSAS(0.6, tq), 0.5) for tq in (0.0, 0.2, 0.5)]}
    for name, cases in gust_sets.items():
        fig, (ax_e, ax_q) = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
        for label, sas, t_a in cases:
            t, q, de = gust_response(case, sas, t_a)
            ax_e.plot(t, np.degrees(de), label=label)
            ax_q.plot(t, np.degrees(q), label=label)
        ax_e.set(ylabel="delta_e [deg]", title=name.replace("_", " "))
        ax_q.set(xlabel="t [s]", ylabel="q [deg/s]")
        for ax in (ax_e, ax_q):
            ax.grid(True)
            ax.legend(fontsize=8)
        save(fig, name + ".png")

    dryden = result["dryden"]
    covariance_sets = {"fig8_dryden_q_feedback": ["no_servo", "Ta0.2", "Ta0.5"],
                       "fig13a_dryden_Ta0.2": ["no_servo", "Ta0.2", "Ta0.2_Tq0.05", "Ta0.2_Tq0.2", "Ta0.2_Tq0.5"],
                       "fig13b_dryden_Ta0.5": ["no_servo", "Ta0.5", "Ta0.5_Tq0.1", "Ta0.5_Tq0.5", "Ta0.5_Tq1.0"]}
    for name, keys in covariance_sets.items():
        fig, ax = plt.subplots(figsize=(6, 5))
        for key, color in zip(keys, plt.cm.tab10.colors):
            ax.plot(dryden[key]["sigma_de_deg"], dryden[key]["sigma_q_deg_s"], "-", color=color, label=key)
            if "mc_sigma_q_deg_s" in dryden[key]:
                ax.plot(dryden[key]["mc_sigma_de_deg"], dryden[key]["mc_sigma_q_deg_s"], "+", color=color)
        ax.set(xlabel="sigma delta_e [deg]", ylabel="sigma q [deg/s]",
               title=f"{name.replace('_', ' ')} (Kq 0..1; + Monte-Carlo)")
        ax.grid(True)
        ax.legend(fontsize=8)
        save(fig, name + ".png")
    return paths
