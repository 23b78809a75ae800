"""TM-600 analyses against REFERENCE.md A.3 (tolerances from its table) and python-control."""
import contextlib
import io
import json
import math

import control
import numpy as np
import pytest
from scipy import integrate

from wires_control.analysis import cli, tm600
from wires_control.sas import PitchSAS
from wires_plant.short_period import load_tm600_table1


@pytest.fixture(scope="module")
def case():
    return load_tm600_table1()


@pytest.fixture(scope="module")
def result():
    return tm600.analyze()


def test_open_loop_against_paper(result):
    ol = result["open_loop"]
    upper = max(ol["poles"], key=lambda p: p[1])
    assert abs(upper[0] - (-1.12)) <= 0.01 and abs(upper[1] - 2.60) <= 0.01
    assert abs(ol["omega_n"] - 2.83) <= 0.01
    assert abs(ol["zeta"] - 0.394) <= 0.002
    assert abs(ol["zero"] - (-0.944)) <= 0.003 and abs(ol["zero"] - (-0.946)) <= 0.003
    # REFERENCE A.1 corrected derivatives
    assert ol["M_w_prime"] == pytest.approx(-0.169, abs=5e-4)
    assert ol["M_q_prime"] == pytest.approx(-1.13, abs=5e-4)
    assert ol["M_delta_e_prime"] == pytest.approx(-4.558, abs=5e-4)
    assert ol["M_w_double_prime"] == pytest.approx(0.00825, abs=5e-6)


def test_open_loop_poles_match_python_control(case):
    d = case.derivatives
    system = control.tf(d.elevator_numerator(), d.characteristic_polynomial())
    expected = np.sort_complex(np.roots(d.characteristic_polynomial()))
    assert np.sort_complex(control.poles(system)) == pytest.approx(expected, abs=1e-12)
    A1, B1 = d.state_matrices()
    assert np.sort_complex(np.linalg.eigvals(A1)) == pytest.approx(np.sort_complex(control.poles(system)), abs=1e-12)


PAPER_MARGINS = {"no_servo": 109, "Ta0.1": 85, "Ta0.2": 76, "Ta0.5": 82,
                 "Ta0.2_Tq0.1": 97, "Ta0.2_Tq0.2": 109, "Ta0.2_Tq0.5": 111}


@pytest.mark.parametrize("name", PAPER_MARGINS)
def test_phase_margin(result, case, name):
    margin = result["phase_margin_deg"][name]
    assert abs(margin - PAPER_MARGINS[name]) <= 1.0
    t_a, t_q = tm600.MARGIN_CASES[name]
    num, den = tm600.loop_polynomials(case.derivatives, PitchSAS(1.0, t_q), t_a)
    _, pm_all, _, _, wpc_all, _ = control.stability_margins(control.tf(num, den), returnall=True)
    assert min(abs(np.asarray(pm_all))) == pytest.approx(margin, abs=1e-6)
    assert len(wpc_all) == len(tm600.gain_crossovers(num, den))


def test_damping_with_rate_feedback_only(result, case):
    assert result["max_damping_q_only"]["Ta0.1"] < 0.8
    assert result["max_damping_q_only"]["Ta0.1"] > result["max_damping_q_only"]["Ta0.2"]
    assert result["max_damping_q_only"]["Ta0.5"] >= result["open_loop"]["zeta"] - 1e-12
    # without servo the locus reaches the real axis (damping 1)
    assert tm600.max_short_period_damping(case.derivatives, 0.0) == 1.0


@pytest.mark.parametrize("t_a", [0.1, 0.2, 0.5])
def test_closed_loop_poles_polynomial_vs_state_space_and_control(case, t_a):
    d = case.derivatives
    A, b_de, b_v = tm600.gust_1cos_model(d)
    for k in (0.3, 1.0, 4.0):
        sas = PitchSAS(k, 0.1)
        poly = np.sort_complex(tm600.closed_loop_poles(d, sas, t_a))
        Acl, _, _, _ = tm600.closed_loop(A, b_de, b_v, sas, t_a)
        eig = np.linalg.eigvals(Acl)
        eig = np.sort_complex(eig[np.abs(eig) > 1e-9])       # drop the w_g integrator of (2.7)
        num, den = tm600.loop_polynomials(d, sas, t_a)
        ctl = np.sort_complex(control.poles(control.feedback(control.tf(num, den), 1)))
        assert eig == pytest.approx(poly, abs=1e-9)
        assert ctl == pytest.approx(poly, abs=1e-9)


@pytest.mark.parametrize("t_a", [0.1, 0.2, 0.5])
def test_lead_equal_to_servo_lag_gives_no_servo_locus(case, t_a):
    d = case.derivatives
    for k in np.linspace(0.0, 10.0, 41):
        with_servo = np.sort_complex(tm600.closed_loop_poles(d, PitchSAS(k, t_a), t_a))
        expected = np.sort_complex(np.r_[tm600.closed_loop_poles(d, PitchSAS(k), 0.0), -1.0 / t_a])
        assert np.max(np.abs(with_servo - expected)) < 1e-9


def test_gust_peak_ratios(result):
    ratios = result["gust_peak_q_ratio"]
    assert abs(ratios["Ta0.2"] - 1.08) <= 0.01
    assert abs(ratios["Ta0.5"] - 1.24) <= 0.01
    assert abs(ratios["Ta0.5_Tq0.5"] - 1.0) <= 1e-6
    assert 1.0 < ratios["Ta0.5_Tq0.2"] < ratios["Ta0.5"]          # figure 12: lead reduces the peak
    peak = math.radians(result["gust_peak_q_deg_s"]["no_servo"])
    assert result["gust_Tq_equals_Ta_max_deviation_rad_s"] <= 1e-6 * peak


def test_open_loop_gust_response_matches_corrected_gust_numerator(case):
    """(2.7) driven by v = w_g' equals N_wg^q / Delta driven by w_g (REFERENCE A.2 item 2 sign)."""
    d = case.derivatives
    t, q, _ = tm600.gust_response(case, PitchSAS(0.0), 0.0, duration_s=6.0, dt=2e-3)
    from wires_plant.gusts import OneMinusCosineGust
    gust = OneMinusCosineGust(case.gust_amplitude_mps, case.gust_length_m)
    w_g = np.array([gust.speed(ti, d.airspeed) for ti in t])
    num = np.trim_zeros(d.gust_numerator(), "f")
    response = control.forced_response(control.tf(num, d.characteristic_polynomial()), T=t, U=w_g)
    assert np.max(np.abs(response.outputs - q)) < 1e-4 * np.max(np.abs(q))


def test_dryden_model_has_corrected_entries(case):
    d = case.derivatives
    a = d.airspeed / case.dryden_scale_length_m
    r3 = math.sqrt(3.0)
    A5, _, b_n, _ = tm600.dryden_model(d, case.dryden_scale_length_m, case.dryden_sigma_mps)
    m1, m2, zw = d.M_w_prime, d.M_w_double_prime, d.Z_w
    assert A5[0, 2] == pytest.approx(-a * a * zw, rel=1e-12)                               # a13 (A.2-3)
    assert A5[0, 3] == pytest.approx(-r3 * a * zw, rel=1e-12)                              # a14
    assert A5[1, 2] == pytest.approx(a * a * (r3 * a * m2 - m1), rel=1e-12)                # a23 (A.2-4)
    assert A5[1, 3] == pytest.approx(a * ((2 * r3 - 1) * a * m2 - r3 * m1), rel=1e-12)     # a24
    assert b_n[1] == pytest.approx(-r3 * a * m2, rel=1e-12)                                # B5(2,2) (A.2-5)


def test_dryden_noise_convention_gives_configured_sigma_open_loop(case):
    """K_q = 0: Lyapunov sigma_q equals the frequency-domain integral of |N_wg/Delta|^2 Phi_wg."""
    d = case.derivatives
    sigma_q, _ = tm600.dryden_covariance(case, PitchSAS(0.0), 0.0)
    L, s = case.dryden_scale_length_m, case.dryden_sigma_mps
    def integrand(omega):   # one-sided Dryden (2.10) in temporal frequency: Phi(Omega)/U0
        x = L * omega / d.airspeed
        phi = s * s * L / (math.pi * d.airspeed) * (1 + 3 * x * x) / (1 + x * x) ** 2
        h = np.polyval(d.gust_numerator(), 1j * omega) / np.polyval(d.characteristic_polynomial(), 1j * omega)
        return abs(h) ** 2 * phi
    variance = integrate.quad(integrand, 0.0, np.inf, limit=400)[0]
    assert sigma_q == pytest.approx(math.sqrt(variance), rel=1e-6)


def test_dryden_lyapunov_against_monte_carlo(result):
    dryden = result["dryden"]
    assert "noise_intensity_convention" in dryden and "sigma_wg^2 L / U0" in dryden["noise_intensity_convention"]
    for name in tm600.DRYDEN_CASES:
        lyap = np.array([dryden[name]["sigma_q_deg_s"], dryden[name]["sigma_de_deg"]])
        mc = np.array([dryden[name]["mc_sigma_q_deg_s"], dryden[name]["mc_sigma_de_deg"]])
        nonzero = lyap > 0.0
        assert np.all(np.abs(mc[nonzero] / lyap[nonzero] - 1.0) < 0.02), name
        assert np.all(mc[~nonzero] == 0.0)
    assert dryden["mc_max_relative_error"] < 0.02


def test_dryden_trends_of_figures_8_and_13(result):
    dryden = result["dryden"]
    for name in ("no_servo", "Ta0.2", "Ta0.5"):
        assert np.all(np.diff(dryden[name]["sigma_q_deg_s"]) < 0.0)
        assert dryden[name]["sigma_de_deg"][0] == 0.0
    # at equal sigma_de the servo lag buys less sigma_q reduction (figure 8); T_q = T_a restores it
    for t_a in ("Ta0.2", "Ta0.5"):
        de_s, q_s = dryden[t_a]["sigma_de_deg"], dryden[t_a]["sigma_q_deg_s"]
        q_ref = np.interp(de_s, dryden["no_servo"]["sigma_de_deg"], dryden["no_servo"]["sigma_q_deg_s"])
        assert np.all(np.asarray(q_s[1:]) > q_ref[1:])
        restored = dryden[f"{t_a}_Tq{t_a[2:]}"]
        assert restored["sigma_q_deg_s"] == pytest.approx(dryden["no_servo"]["sigma_q_deg_s"], rel=1e-9)
        assert restored["sigma_de_deg"] == pytest.approx(dryden["no_servo"]["sigma_de_deg"], rel=1e-9, abs=1e-12)


def test_cli_prints_reference_keys():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        cli.main(["tm600", "--json", "--no-monte-carlo"])
    data = json.loads(out.getvalue())
    assert set(data["phase_margin_deg"]) >= set(PAPER_MARGINS)
    assert set(data["open_loop"]) >= {"poles", "omega_n", "zeta", "zero"}
    assert set(data["max_damping_q_only"]) >= {"Ta0.1", "Ta0.2", "Ta0.5"}
    assert set(data["gust_peak_q_ratio"]) >= {"Ta0.2", "Ta0.5", "Ta0.5_Tq0.2", "Ta0.5_Tq0.5"}
    assert set(data["dryden"]) >= {"Kq", "no_servo", "Ta0.2", "Ta0.5", "Ta0.2_Tq0.2", "Ta0.5_Tq0.5",
                                   "noise_intensity_convention"}
    assert set(data["dryden"]["Ta0.2"]) >= {"sigma_q_deg_s", "sigma_de_deg"}
    assert len(data["dryden"]["Kq"]) == len(data["dryden"]["Ta0.5"]["sigma_q_deg_s"])


def test_sas_law_and_validation():
    sas = PitchSAS(0.6, 0.2)
    assert sas.command(0.1, -0.5) == pytest.approx(0.6 * (0.1 + 0.2 * -0.5))
    assert list(sas.feedback_polynomial()) == pytest.approx([0.12, 0.6])
    with pytest.raises(ValueError, match="lead_time_s"):
        PitchSAS(0.6, -0.1)
    with pytest.raises(ValueError, match="gain_q"):
        PitchSAS(float("nan"))
    with pytest.raises(ValueError, match="q_dot"):
        sas.command(0.0, float("inf"))


@pytest.mark.parametrize("t_a, t_q", [(0.5, 0.0), (0.5, 0.2)])
def test_discrete_lockstep_loop_reproduces_continuous_gust_response(case, t_a, t_q):
    """ShortPeriodPlant + first-order ServoBank + PitchSAS stepped at 1 kHz as in the lockstep
    protocol (docs/DESIGN.md 4) follow the continuous closed loop (4.6) within 1 % of the peak."""
    from wires_control.servo import ServoBank, SurfaceConfig
    from wires_plant.environment import Environment
    from wires_plant.gusts import OneMinusCosineGust
    from wires_plant.short_period import ShortPeriodPlant

    d = case.derivatives
    env = Environment(gusts=[OneMinusCosineGust(case.gust_amplitude_mps, case.gust_length_m)], airspeed_mps=d.airspeed)
    plant = ShortPeriodPlant(d, wind_ned=env.wind_ned, wind_rate_ned=env.wind_rate_ned)
    servos = ServoBank([SurfaceConfig(name=n, order=1, time_constant_s=t_a) for n in ("eL", "eR", "rudder")])
    sas = PitchSAS(tm600.GUST_GAIN, t_q)
    dt, steps = 1e-3, 6000
    state = servos.state
    position, rate = state.position, state.rate
    q = []
    for _ in range(steps):
        out = plant.outputs()
        q.append(out.rates_body[1])
        u = sas.command(out.rates_body[1], out.angular_accel_body[1])
        plant.step(dt, (position, rate))
        position, rate = servos.step(dt, [u, u, 0.0])
    t_ref, q_ref, _ = tm600.gust_response(case, sas, t_a, duration_s=(steps - 1) * dt, dt=dt)
    assert np.max(np.abs(np.array(q) - q_ref)) < 0.003 * np.max(np.abs(q_ref))
