"""The guidance robustness scenarios of issue 15 (scenarios/robust/), flown by the bare loop
(the graph's flight bit for bit, tests/test_bare.py), each shortened to the part that makes its
point (a whole flight costs 20-30 s here; the whole flights' numbers are in README's
robustness table, `./scripts/fly --engine bare --scenario scenarios/robust/<name>.yaml`):

- downdraft (3 m/s from 100 s): the plans keep the 500 m energy reserve until the sink is
  learned, then spend it and still reach the target with its heading (none flagged out of
  reach);
- updraft (10 m/s from 60 s): the guidance learns the updraft and plans to burn the energy;
- downdraft_out_of_reach (10 m/s from 60 s): out of reach at the schedule's 12 deg within 20 s
  of the onset, reached at the range alpha (9 deg); without the range alpha flagged out of
  reach, and the nearest plan found is flown;
- aero_error, cg_aft (truth vs model): the guidance learns the truth's lift and drag per mass
  from the accelerometers (polar estimate), as the plant's own aerodynamics give them.
"""
import math

import numpy as np
import pytest

from wires_bringup.bare import run_bare
from wires_bringup.fly import run_summary
from wires_msgs.scenario import SCENARIO_DIR, load_scenario
from wires_plant.configure import model_aero_database, model_vehicle, true_aero_database

TOLERANCE = {"miss_m": 500.0, "heading_deg": 5.0}


def _fly(name, duration_s, overrides=()):
    scenario = load_scenario(SCENARIO_DIR / "robust" / f"{name}.yaml",
                             [f"simulation.duration_s={duration_s}", *overrides])
    result = run_bare(scenario)
    assert result.terminated_reason == "duration", result.terminated_reason
    return scenario, run_summary(scenario, result), result.recording


def _plans(diagnostics):
    """{plan start [s]: the guidance's last diagnostics of that plan}."""
    return {float(v["plan_start_s"]): v for _, v in diagnostics if "plan_start_s" in v}


def _bias_at(diagnostics, time_s):
    return [float(x) for x in next(v for t, v in diagnostics if t >= time_s)
            ["wind_bias_ned_mps"].split(",")]


def test_downdraft_spends_the_reserve_and_stays_on_target():
    scenario, summary, recording = _fly("downdraft", 121.0)   # the periodic plan at 120 s
    onset = scenario.environment.gusts[0].start_s
    diagnostics = recording.diagnostics["guidance"]
    plans = _plans(diagnostics)
    before = [v for t, v in plans.items() if t < onset]
    after = [v for t, v in plans.items() if t > onset]
    assert all(float(v["plan_reserve_m"]) == scenario.guidance.energy_reserve_m for v in before[1:])
    reserve = scenario.guidance.energy_reserve_m    # once the sink is learned (3 time constants
    settled = [v for t, v in plans.items() if t > onset + 10.0]  # and more): half or all spent
    assert settled and all(float(v["plan_reserve_m"]) <= 0.5 * reserve for v in settled), \
        [v["plan_reserve_m"] for v in settled]
    assert float(after[0]["plan_start_s"]) < onset + 5.0        # early: the bias moved
    last = after[-1]
    assert last["plan_status"] == "ok", last["plan_message"]
    assert float(last["predicted_miss_m"]) < TOLERANCE["miss_m"]
    assert _bias_at(diagnostics, 120.0)[2] == pytest.approx(3.0, abs=0.1)        # learned
    assert all(t < onset for t in summary["guidance"]["out_of_reach_times_s"])


def test_updraft_is_learned_and_the_plans_burn_its_energy():
    scenario, summary, recording = _fly("updraft", 81.0)      # the periodic plan at 80 s
    onset = scenario.environment.gusts[0].start_s
    diagnostics = recording.diagnostics["guidance"]
    assert _bias_at(diagnostics, 80.0)[2] == pytest.approx(-10.0, abs=0.2)
    after = [v for t, v in _plans(diagnostics).items() if t > onset]
    assert len(after) >= 3                              # early re-plans as the bias moved
    assert all(v["plan_status"] == "ok" for v in after), [v["plan_message"] for v in after]
    assert float(after[-1]["predicted_landing_time_s"]) > 360.0   # stretched (default: 324 s)
    assert summary["guidance"]["best_reach_plans"] == 0


def test_out_of_reach_at_12_deg_is_found_within_20_s_and_reached_at_the_range_alpha():
    """The first plan at the range alpha (the 12 deg plan out of reach) comes within 20 s of the
    onset; from then on the plans fly the low band at 9 deg and reach the target (predicted)."""
    scenario, summary, recording = _fly("downdraft_out_of_reach", 81.0)
    onset = scenario.environment.gusts[0].start_s
    assert onset < summary["guidance"]["range_alpha_from_s"] <= onset + 20.0, summary["guidance"]
    plans = _plans(recording.diagnostics["guidance"])
    last = plans[max(plans)]
    assert last["plan_message"].startswith("range alpha: ") and last["plan_status"] == "ok", \
        last["plan_message"]


def test_out_of_reach_is_flagged_within_20_s_and_the_nearest_plan_flown():
    """Without the range alpha: the plans after the flag are out of reach and land within 3 km
    (predicted): neither the node fallback nor the heading-free best-reach plan reaches; the
    nearest one found is flown (the node program when nearer on the heading:
    node_fallback.nearest; the heading-free plan only where it lands nearer by more than the
    reach tolerance: planner.py)."""
    scenario, summary, recording = _fly("downdraft_out_of_reach", 81.0,
                                        ["guidance.alpha_schedule.range_alpha_deg=null"])
    onset = scenario.environment.gusts[0].start_s
    diagnostics = recording.diagnostics["guidance"]
    flagged = [t for t in summary["guidance"]["out_of_reach_times_s"] if t > onset]
    assert flagged and flagged[0] <= onset + 20.0, summary["guidance"]
    last = _plans(diagnostics)[max(_plans(diagnostics))]
    assert last["plan_status"] == "out_of_reach", last["plan_message"]
    assert float(last["predicted_miss_m"]) < 3000.0


def _window_means(recording, window, database):
    """Mean alpha, Mach, elevator (elevon mean) and the database's coefficients at the flown
    alpha and Mach."""
    air, surfaces = recording.series["air_data"], recording.series["surface_state"]
    mask = (air.t >= window[0]) & (air.t <= window[1])
    elevator = np.interp(air.t[mask], surfaces.t,
                         0.5 * (surfaces["elevon_left"] + surfaces["elevon_right"]))
    alpha, mach = float(np.mean(air["alpha"][mask])), float(np.mean(air["mach"][mask]))
    return alpha, mach, float(np.mean(elevator)), database.coefficients(alpha, mach)


def _learned_scale(recording, time_s):
    values = next(v for t, v in recording.diagnostics["guidance"] if t >= time_s)
    return float(values["polar_scale_lift"]), float(values["polar_scale_drag"])


def test_aero_error_learns_the_truths_drag():
    """CD 10 % high, Cm_de 15 % low (the elevator near its stop at alpha 20 deg): the learned drag
    scale is the truth's drag at the flown alpha, Mach and elevator (CD + CD_de |de| of the
    true database, (A-47-b)) over the model's trimmed drag at the flown alpha (the robust
    flight software's polar_estimate.reference: measured), to 1 % (the filter's lag and the
    window's spread)."""
    scenario, summary, recording = _fly("aero_error", 61.0)
    assert scenario.guidance.polar_estimate.reference == "measured"
    alpha, mach, elevator, truth = _window_means(recording, (45.0, 60.0),
                                                            true_aero_database(scenario))
    expected = (truth.CD + truth.CD_de * abs(elevator)) / model_aero_database(
        scenario).trimmed_lift_drag(alpha, mach)[1]
    assert expected > 1.10
    assert _learned_scale(recording, 60.0)[1] == pytest.approx(expected, rel=0.01)
    assert summary["guidance"]["polar_scale"]["drag"] == pytest.approx(expected, rel=0.01)


def test_cg_aft_learns_the_trim_lift_of_the_aft_cg():
    """CG 3 cm aft: the real vehicle trims alpha 20 deg with the elevator moved by about
    -(dx / cbar) C_N / Cm_de (A-49), and that elevator's lift CL_de de moves the trimmed CL: the
    learned lift scale is the truth's CL + CL_de de at the flown alpha, Mach and elevator
    ((A-47-a)) over the model's trimmed CL at the flown alpha, to 1 %."""
    scenario, summary, recording = _fly("cg_aft", 61.0)
    alpha, mach, elevator, model = _window_means(recording, (45.0, 60.0),
                                                            model_aero_database(scenario))
    trim = -model.Cm / model.Cm_de
    c_n = (model.CL + model.CL_de * trim) * math.cos(alpha) + model.CD * math.sin(alpha)
    shift = -(scenario.truth.cg_offset_m.dx / model_vehicle(scenario).mean_chord_m) * c_n / model.Cm_de
    assert elevator - trim == pytest.approx(shift, rel=0.15)
    expected = (model.CL + model.CL_de * elevator) / model_aero_database(
        scenario).trimmed_lift_drag(alpha, mach)[0]
    assert expected > 1.02                                   # less nose-down trim, more lift
    assert _learned_scale(recording, 60.0)[0] == pytest.approx(expected, rel=0.01)
