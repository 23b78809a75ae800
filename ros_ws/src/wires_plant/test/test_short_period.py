"""TM-600 short-period plant against the transfer functions of TM-600 (3.1) (corrected)."""
import math

import numpy as np
import pytest
from scipy.signal import lsim

from wires_plant.gusts import OneMinusCosineGust
from wires_plant.short_period import ShortPeriodDerivatives, ShortPeriodPlant, load_tm600_table1

CASE = load_tm600_table1()
D = CASE.derivatives
ZERO = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def run(plant, surface_of_t, dt, steps):
    t, q, w = [0.0], [plant.state[1]], [plant.state[0]]
    for _ in range(steps):
        plant.step(dt, surface_of_t(plant.time))
        t.append(plant.time)
        w.append(plant.state[0])
        q.append(plant.state[1])
    return np.array(t), np.array(w), np.array(q)


def test_table1_and_corrected_derivatives():
    assert D.airspeed == 40.0 and CASE.gust_amplitude_mps == 3.7 and CASE.dryden_scale_length_m == 50.0
    assert D.M_w_prime == pytest.approx(-0.169) and D.M_q_prime == pytest.approx(-1.13)
    assert D.M_delta_e_prime == pytest.approx(-4.558) and D.M_w_double_prime == pytest.approx(0.00825)
    with pytest.raises(ValueError, match="airspeed"):
        ShortPeriodDerivatives(0.0, -1.1, -4.2, -0.18, -0.01, -0.73, -4.6)


def test_elevator_ramp_is_exact_against_transfer_function():
    """Elevons moving at a constant rate: first-order hold makes the step exact (q = N_de/Delta de)."""
    plant = ShortPeriodPlant(D)
    rate = math.radians(2.0)
    t, _, q = run(plant, lambda t: ((rate * t, rate * t, 0.3), (rate, rate, 0.0)), 0.02, 200)
    _, q_ref, _ = lsim((D.elevator_numerator(), D.characteristic_polynomial()), rate * t, t)
    assert np.max(np.abs(q - q_ref)) < 1e-9


def test_only_mean_elevon_acts():
    a, b = ShortPeriodPlant(D), ShortPeriodPlant(D)
    run(a, lambda t: ((0.01, 0.01, 0.0), (0, 0, 0)), 0.01, 100)
    run(b, lambda t: ((-0.02, 0.04, 0.2), (0, 0, 0)), 0.01, 100)      # same mean, aileron + rudder
    assert a.state == pytest.approx(b.state, abs=1e-15)


def test_one_minus_cosine_gust_response_matches_gust_numerator():
    gust = OneMinusCosineGust(CASE.gust_amplitude_mps, CASE.gust_length_m, start_time_s=0.5)
    plant = ShortPeriodPlant(D, wind_ned=lambda t, p: gust.velocity_ned(t, D.airspeed))
    t, w, q = run(plant, lambda t: ZERO, 0.005, 1200)
    w_g = np.array([gust.speed(ti, D.airspeed) for ti in t])
    num = np.trim_zeros(D.gust_numerator(), "f")
    _, q_ref, _ = lsim((num, D.characteristic_polynomial()), w_g, t)
    assert np.max(np.abs(q - q_ref)) < 1e-3 * np.max(np.abs(q_ref))
    # steady state under the constant gust V_m: the air-relative alpha returns to zero
    out = plant.outputs()
    assert abs(out.alpha) < 0.01 * CASE.gust_amplitude_mps / D.airspeed
    assert out.wind_ned[2] == pytest.approx(CASE.gust_amplitude_mps)


def test_outputs_consistent_with_state_derivative():
    gust = OneMinusCosineGust(3.7, 55.0)
    plant = ShortPeriodPlant(D, wind_ned=lambda t, p: gust.velocity_ned(t, D.airspeed),
                             wind_rate_ned=lambda t, p: gust.rate(t, D.airspeed) * gust.direction_ned,
                             altitude_m=1000.0)
    dt = 1e-3
    for _ in range(500):
        plant.step(dt, ((0.01, 0.01, 0.0), (0.0, 0.0, 0.0)))
    q0 = plant.state[1]
    out = plant.outputs()
    plant.step(dt, ((0.01, 0.01, 0.0), (0.0, 0.0, 0.0)))
    assert out.angular_accel_body[1] == pytest.approx((plant.state[1] - q0) / dt, rel=2e-3)
    w, q, _ = plant.state
    assert out.rates_body[1] == q0 and out.airspeed == D.airspeed
    normal = D.Z_w * (out.velocity_body[2] - out.wind_ned[2]) + D.Z_delta_e * 0.01
    assert out.specific_force_body[2] == pytest.approx(normal)
    assert out.density == pytest.approx(1.1117, rel=1e-4) and out.altitude == 1000.0
    assert out.surfaces == pytest.approx([0.01, 0.01, 0.0])


def test_validation():
    plant = ShortPeriodPlant(D)
    with pytest.raises(ValueError, match="dt"):
        plant.step(0.0, ZERO)
    with pytest.raises(ValueError, match="surface_state"):
        plant.step(0.01, ((0.0, 0.0), (0.0, 0.0)))
    with pytest.raises(ValueError, match="surface_state"):
        plant.step(0.01, ((0.0, float("nan"), 0.0), (0.0, 0.0, 0.0)))


def test_dryden_turbulence_through_environment_gives_frequency_domain_sigma_q():
    """Open loop in TM-600 table-1 turbulence: sample sigma_q vs the integral of |N_wg/Delta|^2
    times the one-sided Dryden spectrum (2.10); 4000 s of data (standard error ~0.7 %)."""
    from scipy import integrate

    from wires_plant.environment import Environment
    from wires_plant.turbulence import DrydenParameters, DrydenTurbulence

    L, sigma, U0 = CASE.dryden_scale_length_m, CASE.dryden_sigma_mps, D.airspeed
    dt = 0.05
    env = Environment(turbulence=DrydenTurbulence(9, DrydenParameters((0.0, 0.0, sigma), (L, L, L))),
                      airspeed_mps=U0, sample_time_s=dt)
    plant = ShortPeriodPlant(D, wind_ned=env.wind_ned)
    _, _, q = run(plant, lambda t: ZERO, dt, 80_000)

    def integrand(omega):
        x = L * omega / U0
        phi = sigma ** 2 * L / (np.pi * U0) * (1 + 3 * x * x) / (1 + x * x) ** 2
        h = np.polyval(D.gust_numerator(), 1j * omega) / np.polyval(D.characteristic_polynomial(), 1j * omega)
        return abs(h) ** 2 * phi
    expected = math.sqrt(integrate.quad(integrand, 0.0, np.inf, limit=400)[0])
    assert np.std(q[200:]) == pytest.approx(expected, rel=0.03)
