"""Start-up at release (issue 15 item 4, docs/DESIGN.md "Start-up"): with
actuators.initial_deflection trim the servos (real and the controller's model) start at the
moment trim of table 5.4-1's release state, which zeroes the true plant's angular accelerations
there; with control.authority_error_deg the first 15 s no longer bang the elevons between their
stops, for both three-axis laws and through both engines; with both off (the default) the
thesis's start is today's to the last bit."""
import math
from pathlib import Path

import numpy as np
import pytest

from wires_bringup.bare import run_bare
from wires_bringup.graph import NODE_NAMES, run_graph
from wires_control.configure import attitude_controller, initial_deflection, servo_bank
from wires_control.controller_loop import ControllerLoop
from wires_msgs.recording import load_recording
from wires_msgs.scenario import ScenarioError, load_scenario
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import G0
from wires_plant.configure import build_plant

ROBUST = Path(__file__).resolve().parents[1] / "scenarios" / "robust"
ON = ("actuators.initial_deflection=trim", "control.authority_error_deg=6")
THESIS_GUIDANCE = ("guidance.wind_estimate.enabled=false", "guidance.polar_estimate.enabled=false",
                   "guidance.energy_reserve_m=0", "guidance.best_reach=false",
                   "guidance.heading_band.band_deg=0", "guidance.node_fallback.enabled=false",
                   "guidance.target.heading_reference=air", "guidance.bank_rate_limit_dps=null",
                   "guidance.alpha_schedule.range_alpha_deg=null")
WINDOW_S = 15.0
ELEVONS = ("elevon_left", "elevon_right")
SATURATION_BOUND = 0.10       # elevon commands at the 20 deg limit in the first 15 s (thesis: 0.84)
RATE_LIMITED_SATURATION_BOUND = 0.15   # the same for rate_limit_60 (without the option: 0.97)
ALPHA_SETTLED_DEG = 1.0       # |alpha - command| at 15 s


def _start(recording, limit_rad):
    """(saturated fraction per elevon, peak |rate| [deg/s] per elevon) over the window."""
    commands, state = recording.series["surface_command"], recording.series["surface_state"]
    saturated = {name: float(np.mean(np.abs(commands[name]) >= limit_rad * (1.0 - 1e-9)))
                 for name in ELEVONS}
    peak = {name: math.degrees(float(np.max(np.abs(state[f"{name}_rate"])))) for name in ELEVONS}
    return saturated, peak


def _window(overrides=(), path=None):
    scenario = load_scenario(path, (*overrides, f"simulation.duration_s={WINDOW_S - 0.01}"))
    return scenario, run_bare(scenario).recording


def test_trim_deflection_zeroes_the_release_angular_accelerations():
    scenario = load_scenario(None, ON)
    trim = initial_deflection(scenario)
    accelerations = {}
    for name, surfaces in (("zero", np.zeros(3)), ("trim", trim),
                           ("trim + 1 deg", trim + np.radians([1.0, 1.0, 0.0]))):
        plant, _ = build_plant(scenario)                  # the truth: 6-DOF plant, moderate wind
        plant.state_derivative(surfaces=surfaces)
        accelerations[name] = plant.outputs().angular_accel_body
    per_degree = abs(accelerations["trim + 1 deg"][1] - accelerations["trim"][1])
    assert per_degree > 1e-3                              # 2.05e-3 rad/s^2 of Q_dot per deg
    assert np.max(np.abs(accelerations["trim"])) < 1e-9   # rad/s^2, residual of the trim
    assert abs(accelerations["zero"][1]) > 1e5 * 1e-9     # zero is not the trim (1.5e-4)
    # table 5.4-1's release: alpha 5 deg, where Cm ~ 0, so the trim is small (-0.072 deg)
    assert np.degrees(trim) == pytest.approx([-0.0722, -0.0722, 0.0], abs=1e-3)
    assert np.array_equal(servo_bank(scenario).state.position, trim)
    indi = attitude_controller(load_scenario(None, (*ON, "control.law=indi")))
    assert np.array_equal(indi.incremental.servos.state.position, trim)
    indi.reset()                                          # the servo model rests at the trim
    assert np.array_equal(indi.incremental.servos.state.position, trim)


def test_frequency_limit_follows_the_control_power():
    controller = ControllerLoop(load_scenario(None, ON)).controller
    config = controller.config
    plant, _ = build_plant(load_scenario(None, ON))
    release = plant.outputs()
    x1 = np.array([release.airspeed, release.alpha, release.beta, *release.rates_body,
                   release.euler[0], release.euler[1]])
    air = AirPoint(release.density, release.airspeed / release.mach, G0)
    terms = controller.inversion_terms(x1, air)
    omega_max = controller.frequency_limit(terms)
    span = config.surface_limit * np.abs(terms.decoupling).sum(axis=1)
    # an error of authority_error asks for the whole acceleration span, exactly
    assert omega_max ** 2 * config.authority_error == pytest.approx(span, rel=1e-12)
    assert omega_max[0] < 0.2 * config.omega[0]          # pitch power at 285 Pa: 0.10 of 1 Hz
    fast = x1.copy()
    fast[0] = 3.0 * x1[0]                                 # 9x the dynamic pressure
    ratio = controller.frequency_limit(controller.inversion_terms(fast, air)) / omega_max
    assert ratio == pytest.approx(3.0, rel=0.1)           # span ~ dynamic pressure


def test_thesis_start_is_unchanged_by_default():
    scenario, recording = _window()
    saturated, peak = _start(recording, math.radians(scenario.control.command_limit_deg))
    # the thesis law's first 15 s: 1266 and 1264 of 1500 commands at the stop, 455 deg/s
    assert saturated == {"elevon_left": 1266 / 1500, "elevon_right": 1264 / 1500}
    assert peak["elevon_left"] == pytest.approx(455.194, abs=1e-3)
    assert peak["elevon_right"] == pytest.approx(455.383, abs=1e-3)
    assert np.all(recording.series["surface_state"]["elevon_left"][:1] == 0.0)


@pytest.mark.parametrize("law", ["hdi", "indi"])
def test_start_without_banging(law):
    scenario, recording = _window((*ON, f"control.law={law}"))
    saturated, peak = _start(recording, math.radians(scenario.control.command_limit_deg))
    assert max(saturated.values()) < SATURATION_BOUND, saturated
    assert max(peak.values()) < 0.6 * 455.0, peak         # no full-stroke reversals
    command, air = recording.series["attitude_command"], recording.series["air_data"]
    assert abs(math.degrees(air["alpha"][-1] - command["alpha"][-1])) < ALPHA_SETTLED_DEG


def test_start_of_the_rate_limited_model_following_law():
    """rate_limit_60's servo and law (indi, 0.6 Hz feedback, 60 deg/s) under the thesis's
    guidance: the limit applies to the reference model and the feedback; 97 % of the first 15 s
    at the stops without it, 6-12 % with it. (Under the robust guidance's first plan the same
    start stays at the stops 85-89 % of the time: docs/DESIGN.md "Start-up".)"""
    scenario, recording = _window((*ON, *THESIS_GUIDANCE), ROBUST / "rate_limit_60.yaml")
    saturated, _ = _start(recording, math.radians(scenario.control.command_limit_deg))
    assert max(saturated.values()) < RATE_LIMITED_SATURATION_BOUND, saturated


def test_graph_flies_the_bare_start(tmp_path):
    """indi with the 0.6 Hz model following (its slowed reference and feedback, the servo
    model at the trim): the same surface commands through the node graph."""
    scenario = load_scenario(ROBUST / "rate_limit_60.yaml", (*ON, "simulation.duration_s=2"))
    graph = run_graph(scenario, nodes=NODE_NAMES, out_dir=tmp_path)
    graph_commands = load_recording(graph.bag_dir).series["surface_command"]
    bare_commands = run_bare(scenario).recording.series["surface_command"]
    assert len(graph_commands) == len(bare_commands) > 100
    for name in (*ELEVONS, "rudder"):
        assert np.array_equal(graph_commands[name], bare_commands[name])


@pytest.mark.parametrize("override, field", [
    ("actuators.initial_deflection=neutral", "actuators.initial_deflection"),
    ("control.authority_error_deg=0", "control.authority_error_deg"),
    ("control.pseudo_input=pid", "control.authority_error_deg"),
    ("control.law=sas", "control.authority_error_deg"),
])
def test_bad_start_options_name_the_field(override, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario(None, ("control.authority_error_deg=6", override))
