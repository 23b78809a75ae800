"""Chapter-4 HDI law (4.2-22) and experiment: trims, 1:1 / 2:1 / 4:1 / 10:1 behaviour, eigenvalues."""
import io
import json
import math
from contextlib import redirect_stdout

import numpy as np
import pytest

from wires_control.analysis import cli
from wires_control.analysis.atf import chapter4_atf
from wires_control.analysis.hdi_longitudinal import (analyse, eigenvalue_history,
                                                     simulate_continuous, simulate_discrete,
                                                     step_metrics, sweep)
from wires_control.chapter4_experiment import Experiment
from wires_control.hdi_longitudinal import LongitudinalHDI
from wires_control.pseudo_inputs import PDPseudoInput
from wires_plant.longitudinal import LongitudinalModel

DEG = math.pi / 180
W = 2 * math.pi
IDEAL_OVERSHOOT, IDEAL_SETTLING = 100 * math.exp(-math.pi), 0.949   # (4.3-7), zeta 1/sqrt(2), 1 Hz


@pytest.fixture(scope="module")
def model():
    return LongitudinalModel()


@pytest.fixture(scope="module")
def law(model):
    return LongitudinalHDI(model, PDPseudoInput(W, 1 / math.sqrt(2)))


@pytest.fixture(scope="module")
def runs(model):
    """Continuous runs of table 4.4-1 (PD), shared by the tests below."""
    return {ratio: simulate_continuous(Experiment(omega_act_hz=ratio), model) for ratio in (1, 2, 4, 10)}


STATES = [np.array([161.0, 5 * DEG, 0.1, -16.8 * DEG]), np.array([110.0, 11 * DEG, -0.2, -4 * DEG])]


@pytest.mark.parametrize("x", STATES)
def test_lie_derivatives_against_closed_forms(model, law, x):
    lf_h, lf2_h, lg_lf_h = law.lie_derivatives(x)
    drift, gain = model.drift_and_gain(x)
    assert lf_h == drift[1]                                                     # (4.2-14)
    assert lg_lf_h == pytest.approx(gain, rel=1e-12)                            # (4.2-16): d f12/dQ = 1
    np.testing.assert_allclose(model.alpha_dot_gradient(x), model.jacobian(x)[1], rtol=1e-15)
    h = 1e-6                                      # L_f^2 h = derivative of f12 along the flow of f1
    directional = (model.drift(x + h * drift)[1] - model.drift(x - h * drift)[1]) / (2 * h)
    assert lf2_h == pytest.approx(directional, rel=1e-6)                        # (4.2-20)


@pytest.mark.parametrize("x", STATES)
def test_unlimited_inversion_gives_alpha_ddot_equal_v(model, x):
    law = LongitudinalHDI(model, PDPseudoInput(W, 1 / math.sqrt(2)), command_limit_rad=math.pi)
    delta_e, v, achieved = law.command(x, 8 * DEG)
    x_dot = model.derivative(x, delta_e)
    alpha_ddot = model.jacobian(x, delta_e)[1] @ x_dot
    assert alpha_ddot == pytest.approx(v, rel=1e-9, abs=1e-9)
    assert achieved == pytest.approx(v, rel=1e-12)


def test_command_limit_and_trim_command(law):
    from wires_plant.trim import chapter4_trim
    trim = chapter4_trim(5 * DEG)
    x = np.array([trim.airspeed_mps, trim.alpha_rad, 0.0, trim.pitch_rad])
    assert law.command(x, trim.alpha_rad)[0] == pytest.approx(trim.elevator_rad, abs=1e-12)
    delta_e, v, achieved = law.command(x, 12 * DEG)          # the step asks about -23.6 deg
    assert delta_e == -20 * DEG and achieved < v


def test_1_to_1_diverges_and_oscillates_under_the_20_deg_limit(model, runs):
    assert runs[1].diverged and runs[1].t[-1] < 10.0                            # alpha beyond 60 deg
    assert not step_metrics(Experiment(omega_act_hz=1), runs[1])["stable"]
    limited = Experiment(omega_act_hz=1, command_limit_deg=20.0, duration_s=8.0)
    run = simulate_continuous(limited, model)
    metrics = step_metrics(limited, run)
    assert not run.diverged and not metrics["stable"]
    assert metrics["oscillation_growth"] > 0.5                                 # sustained limit cycle


def test_2_to_1_converges_although_the_atf_is_marginal(runs):
    metrics = step_metrics(Experiment(omega_act_hz=2), runs[2])
    assert metrics["stable"] and metrics["settling_time_s"] < 4.0             # measured 2.97 s, 23.7 %
    assert metrics["oscillation_growth"] < 0.01
    assert np.max(np.roots(chapter4_atf(W, 2 * W)[1]).real) > -1e-9


@pytest.mark.parametrize("ratio, overshoot_tol, settling_tol", [(4, 2.0, 0.3), (10, 1.0, 0.1)])
def test_4_to_1_and_above_close_to_the_ideal_second_order(runs, ratio, overshoot_tol, settling_tol):
    metrics = step_metrics(Experiment(omega_act_hz=ratio), runs[ratio])
    # measured: 4:1 2.63 % / 0.668 s; 10:1 3.74 % / 0.875 s (ideal 4.32 % / 0.949 s)
    assert metrics["stable"]
    assert metrics["overshoot_pct"] == pytest.approx(IDEAL_OVERSHOOT, abs=overshoot_tol)
    assert metrics["settling_time_s"] == pytest.approx(IDEAL_SETTLING, abs=settling_tol)


def test_closed_loop_eigenvalues_agree_and_approach_the_atf(model, runs):
    experiment = Experiment(omega_act_hz=10, sample_interval_s=0.5)
    t, thesis, exact = eigenvalue_history(experiment, model, runs[10])
    atf = np.roots(chapter4_atf(W, 10 * W)[1])
    for k in np.nonzero(t >= 0.5)[0]:                      # after the command left the limit
        for value in thesis[k]:                            # (4.3-42) vs exact loop Jacobian
            assert np.min(np.abs(exact[k] - value)) < 0.01 * max(abs(value), 1.0)
        for pole in atf:                                   # near the ATF poles at 10:1
            assert np.min(np.abs(thesis[k] - pole)) < 0.05 * abs(pole)
    assert np.all(thesis[:, :].real < 0.0)


def test_discrete_loop_converges_to_the_continuous_reference(model, runs):
    experiment = Experiment(omega_act_hz=4, duration_s=3.0, output_interval_s=0.01)
    reference = simulate_continuous(experiment, model)
    errors = []
    for rate, stride in ((100.0, 1), (400.0, 4)):
        run = simulate_discrete(experiment, rate, model)
        errors.append(np.max(np.abs(run.states[::stride, 1] - reference.states[:, 1])))
    assert errors[0] < 0.2 * DEG                           # measured 0.11 deg at 100 Hz
    assert errors[1] < 0.35 * errors[0]                    # first order in dt (measured 0.25)


def test_pid_experiment_with_integrator_and_anti_windup(model):
    """PID (D-47) at 4:1 with the 20 deg limit: the step saturates the elevator for a moment."""
    common = dict(omega_act_hz=4, pid=True, duration_s=6.0, command_limit_deg=20.0)
    experiment = Experiment(**common, integrator_limit_rad_s=0.5)
    result, run = analyse(experiment, model, eigenvalues=False)
    assert result["stable"] and 10.0 < result["overshoot_pct"] < 25.0          # measured 16.7 %
    assert np.all(np.abs(run.states[:, 6]) <= 0.5 + 1e-9)
    wound = simulate_continuous(Experiment(**common, anti_windup=False), model)
    assert step_metrics(experiment, wound)["overshoot_pct"] > result["overshoot_pct"] + 2.0   # 21.7 %


def test_cli_json_keys_and_trims():
    out = io.StringIO()
    with redirect_stdout(out):
        cli.main(["hdi-longitudinal", "--omega-act-hz", "4", "--duration", "3", "--json"])
    result = json.loads(out.getvalue())
    for key in ("trim_start", "trim_end", "stable", "overshoot_pct", "settling_time_s", "atf_poles",
                "closed_loop_eigenvalues"):
        assert key in result
    assert result["trim_start"]["airspeed_mps"] == pytest.approx(161.04, rel=5e-4)
    assert result["trim_end"]["elevator_deg"] == pytest.approx(-8.5046, rel=5e-4)
    eigen = result["closed_loop_eigenvalues"]
    assert len(eigen["t"]) == len(eigen["re"]) == len(eigen["im"]) and len(eigen["re"][0]) == 6
    assert result["stable"] is True


def test_sweep_rows(model):
    rows = sweep(Experiment(duration_s=4.0), [1.0, 3.0], model)
    assert rows["stable"] == [False, True] and rows["frequency_ratio"] == [1.0, 3.0]
    assert len(rows["final_eigenvalues"][1]) == 6
