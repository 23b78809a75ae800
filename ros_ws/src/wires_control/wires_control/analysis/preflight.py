"""Pre-flight stability check of a scenario's attitude loop on its servos: `fly` runs it before
every flight and records it in summary.json (`preflight`); `./scripts/analyze preflight`.

1. ATF (thesis 3.2-51: (4.3-6) for the PD law on a second-order servo, (D-50) for PID) of each
   axis's pseudo-input law (its omega and zeta, PD, PID or model following) over the servo model
   of the `actuators` section: second order (A-83-a), or first order with T_a, a layer of relative
   degree 1 (atf.servo_layer; its bandwidth 1/T_a is reported as the ratio to the law's
   frequency). Unstable: a pole with Re >= 0; marginal: a pole damped less than
   MARGINAL_DAMPING. INDI has the ATF of HDI (equal for an exact model).
2. Rate limit. The ATF is linear; the servo's rate limit makes it amplitude dependent. The loop
   that holds the servo, L(s) = n_fb / (s^2 d) e^(-s tau) (the feedback part of the law, tau =
   one loop step: the command of step k moves the surfaces the plant integrates from step k+1,
   docs/DESIGN.md section 4), is closed over the servo's describing function N(U, omega) (the
   first harmonic of the servo model's response to a command U sin(omega t), simulated with
   wires_control.servo, limits included) for command amplitudes U up to the command limit. Where
   |N L| reaches 1 at the phase crossover the describing function predicts a limit cycle; a gain
   margin below MIN_GAIN_MARGIN_DB is marginal.
"""
import math

import numpy as np

from wires_control.analysis.atf import layered_transfer, pole_summary, servo_layer
from wires_control.analysis.cli import add_common_options
from wires_control.configure import THREE_AXIS_LAWS, attitude_controller_config, servo_model
from wires_control.servo import ServoBank

AXES = ("alpha", "beta", "bank")
# MIL-F-8785C 3.2.2.1.2 (table IV): the Level-1 minimum short-period damping of flight phase
# categories A and C; the ATF's attitude modes play the augmented short period's part
MARGINAL_DAMPING = 0.35
# MIL-F-9490D 3.1.3.6 (table III): 6 dB gain margin of the loops at rigid-body frequencies
MIN_GAIN_MARGIN_DB = 6.0
AMPLITUDE_FRACTIONS = (0.25, 0.5, 1.0)     # command amplitudes U / command limit
FREQUENCY_SPAN = (0.3, 30.0)               # search band of the phase crossover / omega_feedback
GRID_POINTS = 16
BISECTIONS = 8
STEPS_PER_CYCLE = 120
CYCLES = 5                                  # the last two are analysed


def preflight_check(scenario) -> dict:
    """The check of a scenario: status (ok, marginal, unstable or not_applicable), warnings
    (each names the fields), the servo, per-axis ATF poles and the rate-limit margins."""
    c, a = scenario.control, scenario.actuators
    if c.law not in THREE_AXIS_LAWS + ("hdi_longitudinal",):
        return {"status": "not_applicable", "warnings": [],
                "reason": f"control.law {c.law!r} is not a dynamic-inversion law"}
    servo = servo_model(scenario).configs[0]            # the elevons' servo (all equal)
    config = attitude_controller_config(scenario)
    polynomials = config.make_pseudo_input().polynomials()
    axes = AXES[:1] if c.law == "hdi_longitudinal" else AXES
    omegas = config.omega if config.feedback_omega is None else config.feedback_omega
    servo_fields = _servo_fields(a)
    servo_omega = servo.omega if servo.order == 2 else 1.0 / servo.time_constant_s
    result = {"status": "ok", "warnings": [], "servo": _servo_summary(servo, a),
              "marginal_damping": MARGINAL_DAMPING, "min_gain_margin_db": MIN_GAIN_MARGIN_DB,
              "axes": {}, "rate_limit": {"loop_delay_s": 1.0 / scenario.simulation.loop_rate_hz}}
    law_fields = _law_fields(c)
    margins = {}
    for i, axis in enumerate(axes):
        num, den = layered_transfer([(polynomials[i], 2), servo_layer(servo)])
        poles = pole_summary(den)
        poles["min_damping"] = min(poles["damping"])
        poles["servo_ratio"] = float(servo_omega / omegas[i])
        result["axes"][axis] = poles
        key = tuple(np.concatenate(polynomials[i]).round(12))
        if key not in margins:
            margins[key] = rate_limit_margin(servo, polynomials[i],
                                             result["rate_limit"]["loop_delay_s"], omegas[i])
        result["rate_limit"][axis] = margins[key]
    _judge(result, axes, law_fields, servo_fields)
    return result


def rate_limit_margin(servo, law_polynomials, delay_s, omega_feedback) -> dict:
    """Smallest describing-function gain margin [dB] of the loop n_fb / (s^2 d) e^(-s delay)
    closed over the servo, over the command amplitudes AMPLITUDE_FRACTIONS x the command limit;
    with the phase-crossover frequency [Hz] and the amplitude [deg] where it occurs (None
    throughout when the phase does not cross -180 deg in the band)."""
    _, n_fb, d = law_polynomials

    def loop(omega, amplitude):
        s = 1j * omega
        law = np.polyval(n_fb, s) / (s * s * np.polyval(d, s)) * np.exp(-s * delay_s)
        return law * servo_describing_function(servo, amplitude, omega)

    worst = {"gain_margin_db": None, "crossover_hz": None, "amplitude_deg": None,
             "rate_limited": False}
    grid = omega_feedback * np.geomspace(*FREQUENCY_SPAN, GRID_POINTS)
    for fraction in AMPLITUDE_FRACTIONS:
        amplitude = fraction * servo.command_limit_rad
        phase = np.unwrap([np.angle(loop(w, amplitude)) for w in grid])
        turns = np.floor((phase + math.pi) / (2.0 * math.pi))     # phase = -180 deg mod 360
        down = np.nonzero(turns[1:] < turns[:-1])[0]
        if down.size == 0:
            continue                                     # no phase crossover in the band
        i = down[-1]                                     # the highest-frequency crossover
        level, low, high = 2.0 * math.pi * turns[i] - math.pi, grid[i], grid[i + 1]
        for _ in range(BISECTIONS):
            middle = math.sqrt(low * high)
            angle = phase[i] + np.angle(loop(middle, amplitude) * np.exp(-1j * phase[i]))
            low, high = (middle, high) if angle > level else (low, middle)
        crossover = math.sqrt(low * high)
        gain = abs(loop(crossover, amplitude))
        margin = -20.0 * math.log10(gain)
        if worst["gain_margin_db"] is None or margin < worst["gain_margin_db"]:
            worst = {"gain_margin_db": margin, "crossover_hz": crossover / (2.0 * math.pi),
                     "amplitude_deg": math.degrees(amplitude),
                     "rate_limited": _rate_limited(servo, amplitude, crossover)}
    return worst


def _linear_response(servo, omega) -> complex:
    num, den = servo.transfer()
    return complex(np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega))


def _rate_limited(servo, amplitude, omega) -> bool:
    """The linear response to amplitude sin(omega t) would exceed the servo's rate limit."""
    return abs(_linear_response(servo, omega)) * amplitude * omega >= servo.rate_limit_rps


def servo_describing_function(servo, amplitude, omega) -> complex:
    """First harmonic of the servo's response to the command amplitude sin(omega t), over the
    amplitude (complex; the linear transfer function while no limit is reached)."""
    if not _rate_limited(servo, amplitude, omega) and amplitude <= servo.command_limit_rad:
        return _linear_response(servo, omega)
    bank = ServoBank([servo])
    dt = 2.0 * math.pi / omega / STEPS_PER_CYCLE
    phase = omega * dt * (np.arange(CYCLES * STEPS_PER_CYCLE) + 0.5)   # mid-step: no ZOH lag
    positions = np.empty(phase.size)
    for k, angle in enumerate(phase):
        positions[k] = bank.step(dt, [amplitude * math.sin(angle)])[0][0]
    last = slice((CYCLES - 2) * STEPS_PER_CYCLE, None)
    at = omega * dt * (np.arange(phase.size) + 1.0)[last]            # the samples' times
    sine = 2.0 * np.mean(positions[last] * np.sin(at))
    cosine = 2.0 * np.mean(positions[last] * np.cos(at))
    return complex(sine, cosine) / amplitude


def _servo_summary(servo, actuators) -> dict:
    summary = {"model": actuators.model, "rate_limit_dps": actuators.rate_limit_dps,
               "command_limit_deg": math.degrees(servo.command_limit_rad)}
    if servo.order == 2:
        summary.update(omega_hz=servo.frequency_hz, zeta=servo.damping)
    else:
        summary.update(time_constant_s=servo.time_constant_s,
                       bandwidth_hz=1.0 / (2.0 * math.pi * servo.time_constant_s))
    return summary


def _servo_fields(actuators) -> str:
    if actuators.model == "second_order":
        return f"actuators.omega_hz {actuators.omega_hz:g}, actuators.zeta {actuators.zeta:.3g}"
    return f"actuators.time_constant_s {actuators.time_constant_s:g} (first order)"


def _law_fields(control) -> str:
    text = f"control.omega_hz {control.omega_hz:g}, control.zeta {control.zeta:.3g}"
    if control.feedback_omega_hz is not None:
        text += f", control.feedback_omega_hz {control.feedback_omega_hz:g}"
    if control.pseudo_input == "pid":
        text += ", control.pseudo_input pid"
    return text


def _judge(result, axes, law_fields, servo_fields):
    """Status and warnings from the ATF poles and the rate-limit margins; axes with the same
    finding share one warning."""
    rank = {"ok": 0, "marginal": 1, "unstable": 2}
    findings = {}                                        # (status, text) -> axes

    def flag(axis, status, text):
        findings.setdefault((status, text), []).append(axis)

    for axis in axes:
        atf = result["axes"][axis]
        poles = ", ".join(f"{re:.3g}{im:+.3g}j" for re, im in atf["poles"])
        where = (f"ATF of {law_fields} on {servo_fields} (servo:law frequency ratio "
                 f"{atf['servo_ratio']:.2f})")
        if not atf["stable"]:
            flag(axis, "unstable", f"{where} is unstable: poles {poles} [rad/s]")
        elif atf["min_damping"] < MARGINAL_DAMPING:
            flag(axis, "marginal", f"{where} is marginal: damping {atf['min_damping']:.3f} < "
                                   f"{MARGINAL_DAMPING}, poles {poles} [rad/s]")
        margin = result["rate_limit"][axis]
        if margin["gain_margin_db"] is None or margin["gain_margin_db"] >= MIN_GAIN_MARGIN_DB:
            continue
        where = (f"{law_fields} on {servo_fields}, actuators.rate_limit_dps "
                 f"{result['servo']['rate_limit_dps']:g}")
        detail = (f"at {margin['crossover_hz']:.2f} Hz, command amplitude "
                  f"{margin['amplitude_deg']:.1f} deg")
        kind = "the rate-limited servo's describing function" if margin["rate_limited"] \
            else "the linear servo"
        if margin["gain_margin_db"] <= 0.0:
            flag(axis, "unstable", f"{where}: the loop (one step late) on {kind} has a limit "
                                   f"cycle {detail} (gain margin {margin['gain_margin_db']:.1f} dB); "
                                   "lower the feedback frequency (control.feedback_omega_hz)")
        else:
            flag(axis, "marginal", f"{where}: gain margin of the loop (one step late) on {kind} "
                                   f"{margin['gain_margin_db']:.1f} dB < {MIN_GAIN_MARGIN_DB:g} dB "
                                   f"{detail}")
    for (status, text), where in findings.items():
        result["warnings"].append(f"{', '.join(where)} {'axes' if len(where) > 1 else 'axis'}: "
                                  f"{text}")
        if rank[status] > rank[result["status"]]:
            result["status"] = status


def register(subparsers):
    parser = subparsers.add_parser("preflight", help="pre-flight stability check of a scenario "
                                   "(ATF poles, rate-limit describing function)")
    parser.add_argument("--scenario", default=None, help="scenario YAML (default: the default)")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="override a scenario field (repeatable)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def run(args):
    import sys
    from wires_msgs.scenario import ScenarioError, load_scenario
    try:
        scenario = load_scenario(args.scenario, args.overrides)
    except (ScenarioError, FileNotFoundError) as error:
        print(f"analyze preflight: bad scenario: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    return preflight_check(scenario)
