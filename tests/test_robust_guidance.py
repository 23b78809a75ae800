"""The guidance robustness scenarios of issue 15 (scenarios/robust/), flown by the bare loop
(the graph's flight bit for bit, tests/test_bare.py), each shortened to the part that makes its
point (a whole flight costs 20-30 s here; the whole flights' numbers are in README's
robustness table, `./scripts/fly --engine bare --scenario scenarios/robust/<name>.yaml`):

- downdraft (3 m/s from 100 s): the plans keep the 500 m energy reserve until the sink is
  learned, then spend it and still reach the target with its heading (none flagged out of
  reach);
- updraft (10 m/s from 60 s): the guidance learns the updraft and plans to burn the energy;
- downdraft_out_of_reach (10 m/s from 60 s): flagged out of reach within 20 s of the onset,
  and the best-reach plan is flown.
"""
import pytest

from wires_bringup.bare import run_bare
from wires_bringup.fly import run_summary
from wires_msgs.scenario import SCENARIO_DIR, load_scenario

TOLERANCE = {"miss_m": 500.0, "heading_deg": 5.0}


def _fly(name, duration_s):
    scenario = load_scenario(SCENARIO_DIR / "robust" / f"{name}.yaml",
                             [f"simulation.duration_s={duration_s}"])
    result = run_bare(scenario)
    assert result.terminated_reason == "duration", result.terminated_reason
    return scenario, run_summary(scenario, result), result.recording.diagnostics["guidance"]


def _plans(diagnostics):
    """{plan start [s]: the guidance's last diagnostics of that plan}."""
    return {float(v["plan_start_s"]): v for _, v in diagnostics if "plan_start_s" in v}


def _bias_at(diagnostics, time_s):
    return [float(x) for x in next(v for t, v in diagnostics if t >= time_s)
            ["wind_bias_ned_mps"].split(",")]


def test_downdraft_spends_the_reserve_and_stays_on_target():
    scenario, summary, diagnostics = _fly("downdraft", 121.0)   # the periodic plan at 120 s
    onset = scenario.environment.gusts[0].start_s
    plans = _plans(diagnostics)
    before = [v for t, v in plans.items() if t < onset]
    after = [v for t, v in plans.items() if t > onset]
    assert all(float(v["plan_reserve_m"]) == scenario.guidance.energy_reserve_m for v in before[1:])
    assert after and all(float(v["plan_reserve_m"]) == 0.0 for v in after)     # spent on the sink
    assert float(after[0]["plan_start_s"]) < onset + 5.0        # early: the bias moved
    last = after[-1]
    assert last["plan_status"] == "ok", last["plan_message"]
    assert float(last["predicted_miss_m"]) < TOLERANCE["miss_m"]
    assert _bias_at(diagnostics, 120.0)[2] == pytest.approx(3.0, abs=0.1)        # learned
    assert all(t < onset for t in summary["guidance"]["out_of_reach_times_s"])


def test_updraft_is_learned_and_the_plans_burn_its_energy():
    scenario, summary, diagnostics = _fly("updraft", 81.0)      # the periodic plan at 80 s
    onset = scenario.environment.gusts[0].start_s
    assert _bias_at(diagnostics, 80.0)[2] == pytest.approx(-10.0, abs=0.2)
    after = [v for t, v in _plans(diagnostics).items() if t > onset]
    assert len(after) >= 3                              # early re-plans as the bias moved
    assert all(v["plan_status"] == "ok" for v in after), [v["plan_message"] for v in after]
    assert float(after[-1]["predicted_landing_time_s"]) > 360.0   # stretched (default: 324 s)
    assert summary["guidance"]["best_reach_plans"] == 0


def test_out_of_reach_is_flagged_within_20_s_and_the_best_reach_flown():
    scenario, summary, diagnostics = _fly("downdraft_out_of_reach", 81.0)
    onset = scenario.environment.gusts[0].start_s
    flagged = [t for t in summary["guidance"]["out_of_reach_times_s"] if t > onset]
    assert flagged and flagged[0] <= onset + 20.0, summary["guidance"]
    assert summary["guidance"]["best_reach_plans"] >= 1
    last = _plans(diagnostics)[max(_plans(diagnostics))]
    assert last["plan_status"] == "out_of_reach" and "best reach" in last["plan_message"]
    assert float(last["predicted_miss_m"]) < 3000.0
