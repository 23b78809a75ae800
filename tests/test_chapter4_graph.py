"""Thesis chapter 4 through the node graph: the chapter-4 plant, the servo and the single-input
HDI (law hdi_longitudinal) in lockstep at 200 Hz reproduce the continuous-time experiment
(simulate_continuous of the same scenario's Experiment): actuator:alpha frequency 1:1 diverges
(the thesis case, table 4.4-1 with no elevator limit), 2:1 converges, 4:1 reaches the design
damping. The graph's servo starts at 0 rad, the continuous one at the trim elevator (-0.75 deg):
the tolerances below include that difference."""
import math

import numpy as np
import pytest
from scipy import signal

from wires_bringup.graph import run_graph
from wires_control.analysis.hdi_longitudinal import (DEG, response_metrics, simulate_continuous,
                                                     step_metrics)
from wires_control.configure import longitudinal_experiment, longitudinal_hdi
from wires_msgs.recording import load_recording
from wires_msgs.scenario import SCENARIO_DIR, load_scenario
from wires_plant.configure import build_plant
from wires_plant.trim import chapter4_trim

SCENARIO = SCENARIO_DIR / "chapter4_step.yaml"
NODES = ("plant", "actuators", "controller", "recorder")
DURATION_S = {1.0: 4.0, 2.0: 6.0, 4.0: 3.0}      # actuator frequency [Hz] -> simulated time [s]


def _scenario(actuator_hz, *overrides):
    return load_scenario(SCENARIO, [f"actuators.omega_hz={actuator_hz}",
                                    f"simulation.duration_s={DURATION_S[actuator_hz]}", *overrides])


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """actuator Hz -> (t, recorded alpha, experiment, continuous run, recorded air data)."""
    result = {}
    for actuator_hz in DURATION_S:
        scenario = _scenario(actuator_hz)
        run = run_graph(scenario, nodes=NODES, out_dir=tmp_path_factory.mktemp(f"act{actuator_hz:g}"))
        assert run.ok and run.terminated_reason == "duration", run.terminated_reason
        air = load_recording(run.bag_dir).series["air_data"]
        experiment = longitudinal_experiment(scenario)
        result[actuator_hz] = (air.t, air["alpha"], experiment, simulate_continuous(experiment), air)
    return result


def _normalised(experiment, alpha):
    start, end = experiment.alpha_start_deg * DEG, experiment.alpha_end_deg * DEG
    return (np.asarray(alpha) - start) / (end - start)


def _max_difference_deg(t, alpha, continuous, until_s=math.inf):
    reference = np.interp(t, continuous.t, continuous.states[:, 1])
    inside = t <= until_s
    return math.degrees(np.max(np.abs(alpha[inside] - reference[inside])))


def _error_envelope_deg(t, alpha, experiment, start_s, end_s):
    inside = (t >= start_s) & (t < end_s)
    return math.degrees(np.max(np.abs(alpha[inside] - experiment.alpha_end_deg * DEG)))


def test_the_graph_starts_at_the_chapter4_glide_trim(flights):
    _, alpha, experiment, _, air = flights[4.0]
    trim = chapter4_trim(experiment.alpha_start_deg * DEG)
    assert air["airspeed"][0] == pytest.approx(trim.airspeed_mps, rel=1e-12)
    assert alpha[0] == pytest.approx(5.0 * DEG, rel=1e-12)
    assert air["density"][0] == pytest.approx(0.736, rel=1e-12)            # table 4.4-3
    assert air["flight_path_angle"][0] == pytest.approx(trim.flight_path_rad, rel=1e-9)


def test_4_to_1_reaches_the_design_damping(flights):
    t, alpha, experiment, continuous, _ = flights[4.0]
    graph = response_metrics(t, _normalised(experiment, alpha))
    reference = step_metrics(experiment, continuous)
    assert graph["stable"] and reference["stable"]
    # measured: overshoot 2.68 % vs 2.63 %, settling 0.648 s vs 0.668 s, alpha within 0.05 deg
    assert graph["overshoot_pct"] == pytest.approx(reference["overshoot_pct"], abs=0.5)
    assert graph["settling_time_s"] == pytest.approx(reference["settling_time_s"], abs=0.05)
    assert _max_difference_deg(t, alpha, continuous) < 0.1
    # the continuous loop is close to the design second order (zeta 0.707, 1 Hz: 4.3 %
    # overshoot): measured 2.6 % overshoot, largest deviation 12 % of the step (servo lag)
    num, den = longitudinal_hdi(_scenario(4.0)).pseudo_input.ideal_transfer()
    _, design = signal.step((num, den), T=continuous.t)
    assert reference["overshoot_pct"] == pytest.approx(4.32, abs=2.0)
    assert np.max(np.abs(_normalised(experiment, continuous.states[:, 1]) - design)) < 0.15


def test_2_to_1_converges(flights):
    t, alpha, experiment, continuous, _ = flights[2.0]
    graph = response_metrics(t, _normalised(experiment, alpha))
    reference = step_metrics(experiment, continuous)
    assert graph["stable"] and reference["stable"]        # settled in the 2 % band within 6 s
    # measured: overshoot 25.5 % vs 23.7 %, settling 3.33 s vs 2.97 s, alpha within 0.15 deg
    assert graph["overshoot_pct"] == pytest.approx(reference["overshoot_pct"], abs=3.0)
    assert graph["settling_time_s"] == pytest.approx(reference["settling_time_s"], abs=0.6)
    assert _max_difference_deg(t, alpha, continuous) < 0.3


def test_1_to_1_diverges(flights):
    """Without an elevator limit (table 4.4-1) the 1:1 oscillation grows: its error envelope
    doubles every second (measured 9.2 -> 39 deg from the 2nd to the 4th second)."""
    t, alpha, experiment, continuous, _ = flights[1.0]
    for times, values in ((t, alpha), (continuous.t, continuous.states[:, 1])):
        second = _error_envelope_deg(times, values, experiment, 1.0, 2.0)
        fourth = _error_envelope_deg(times, values, experiment, 3.0, 4.0)
        assert fourth > 3.0 * second > 3.0 * 7.0           # 7 deg = the step itself
    # the unstable loop amplifies the sampling difference: measured 1.1 deg by 2 s
    assert _max_difference_deg(t, alpha, continuous, until_s=2.0) < 1.5


def test_the_chapter4_plant_refuses_wind():
    scenario = load_scenario(SCENARIO, ["environment.wind.profile=moderate",
                                        "environment.wind.scale=1"])
    with pytest.raises(ValueError, match="environment.wind"):
        build_plant(scenario)


def test_a_diverging_loop_ends_the_run_as_diverged():
    """1:1 beyond a 30 deg divergence angle: the plant stops the run; the summary says so."""
    from wires_bringup.summary import termination
    run = run_graph(_scenario(1.0, "simulation.divergence_angle_deg=30", "simulation.duration_s=10"),
                    nodes=("plant", "actuators", "controller"))
    assert run.terminated_reason.startswith("diverged: |alpha|"), run.terminated_reason
    assert run.final_time_s < 10.0
    assert termination(run.terminated_reason) == "diverged"
