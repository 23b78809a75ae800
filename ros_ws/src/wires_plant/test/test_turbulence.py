"""Dryden turbulence: exact discretisation, time-domain sigma, spectrum, MIL-F-8785C parameters."""
import math

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov
from scipy.signal import welch

from wires_plant.turbulence import (FT, HIGH_ALTITUDE_SCALE_M, WIND_20FT_MPS, DrydenParameters,
                                    DrydenTurbulence, mil_f_8785c_parameters, noise_intensity,
                                    second_order_step_matrices, vertical_shaping_filter)

U0, L, SIGMA = 40.0, 50.0, 2.0      # TM-600 table 1


def van_loan(A, b, dt):
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, np.outer(b, b), A.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    return Phi, Phi @ E[:n, n:]


@pytest.mark.parametrize("h", [1e-5, 3e-3, 0.099, 0.101, 0.7, 4.0])
def test_closed_form_discretisation_matches_van_loan(h):
    F = np.array([[0.0, 1.0], [-1.0, -2.0]])
    phi_ref, q_ref = van_loan(F, np.array([0.0, 1.0]), h)
    phi, chol = second_order_step_matrices(h)
    q = chol @ chol.T
    assert phi == pytest.approx(phi_ref, rel=1e-10, abs=1e-14)
    assert q == pytest.approx(q_ref, rel=1e-8, abs=1e-18)
    assert phi @ (np.eye(2) / 4) @ phi.T + q == pytest.approx(np.eye(2) / 4, abs=1e-14)   # stationary


def test_noise_intensity_convention_gives_sigma_and_paper_value_gives_sigma_over_sqrt_pi():
    F, g, c, N = vertical_shaping_filter(U0, L, SIGMA)
    assert N == pytest.approx(SIGMA ** 2 * L / U0)
    P = solve_continuous_lyapunov(F, -N * np.outer(g, g))
    assert math.sqrt(c @ P @ c) == pytest.approx(SIGMA, rel=1e-12)
    P_paper = solve_continuous_lyapunov(F, -(N / math.pi) * np.outer(g, g))           # TM-600 (3.20) N
    assert math.sqrt(c @ P_paper @ c) == pytest.approx(SIGMA / math.sqrt(math.pi), rel=1e-12)
    assert noise_intensity(U0, L, SIGMA) == N


def test_time_domain_sigma_with_changing_airspeed():
    """Sample sigma within ~4 standard errors (2.5 %) for 20000 s of data; the normalised
    filter state keeps the process stationary while the airspeed jumps between steps."""
    sigma = (1.0, 2.0, 3.0)
    turbulence = DrydenTurbulence(7, DrydenParameters(sigma, (L, L, L)))
    rng = np.random.default_rng(1)
    airspeeds = rng.choice([30.0, 40.0, 60.0], size=80_000)
    samples = np.array([turbulence.step(0.25, v, 1000.0) for v in airspeeds])
    assert samples.std(axis=0) == pytest.approx(sigma, rel=0.025)
    assert np.abs(samples.mean(axis=0)) == pytest.approx([0, 0, 0], abs=0.1)


def test_vertical_spectrum_matches_dryden_2_10():
    dt = 0.05
    turbulence = DrydenTurbulence(3, DrydenParameters((0.0, 0.0, SIGMA), (L, L, L)))
    w = np.array([turbulence.step(dt, U0, 500.0)[2] for _ in range(200_000)])
    f, psd = welch(w, fs=1 / dt, nperseg=1024)
    x = L * 2 * np.pi * f / U0
    target = 2 * SIGMA ** 2 * L / U0 * (1 + 3 * x ** 2) / (1 + x ** 2) ** 2    # one-sided per Hz of (2.10)
    edges = np.geomspace(0.05, 2.0, 7)
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        assert np.mean(psd[band]) == pytest.approx(np.mean(target[band]), rel=0.08), (lo, hi)


def test_longitudinal_component_is_first_order_with_time_constant_L_over_V():
    dt = 0.1
    turbulence = DrydenTurbulence(5, DrydenParameters((1.5, 0.0, 0.0), (L, L, L)))
    u = np.array([turbulence.step(dt, U0, 500.0)[0] for _ in range(100_000)])
    lag = int(round(L / U0 / dt * 1.0))
    rho = np.corrcoef(u[:-lag], u[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-lag * dt * U0 / L), abs=0.03)


def test_seeded_and_reproducible():
    params = DrydenParameters((1.0, 1.0, 1.0), (100.0, 100.0, 100.0))
    a, b, c = (DrydenTurbulence(s, params) for s in (11, 11, 12))
    seq = [np.array([t.step(0.01, 50.0, 100.0) for _ in range(20)]) for t in (a, b, c)]
    assert np.array_equal(seq[0], seq[1])
    assert not np.allclose(seq[0], seq[2])


def test_mil_f_8785c_parameters():
    w20 = WIND_20FT_MPS["moderate"]
    low = mil_f_8785c_parameters(100 * FT, "moderate")
    factor = 0.177 + 0.000823 * 100
    assert low.scale_length_m == pytest.approx((100 / factor ** 1.2 * FT, 100 / factor ** 1.2 * FT, 100 * FT))
    assert low.sigma_mps == pytest.approx((0.1 * w20 / factor ** 0.4, 0.1 * w20 / factor ** 0.4, 0.1 * w20))
    at_1000 = mil_f_8785c_parameters(1000 * FT, "moderate")
    assert at_1000.scale_length_m == pytest.approx((1000 * FT,) * 3)
    assert at_1000.sigma_mps == pytest.approx((0.1 * w20,) * 3)
    high = mil_f_8785c_parameters(4572.0, "severe")
    assert high.sigma_mps == pytest.approx((6.74,) * 3)
    assert high.scale_length_m == pytest.approx((HIGH_ALTITUDE_SCALE_M,) * 3)
    # continuous across the 1000-2000 ft blend
    for h_ft in (1000.0, 2000.0):
        below, above = (mil_f_8785c_parameters(h * FT, "light") for h in (h_ft - 1e-6, h_ft + 1e-6))
        assert below.sigma_mps == pytest.approx(above.sigma_mps, abs=1e-6)
        assert below.scale_length_m == pytest.approx(above.scale_length_m, abs=1e-4)
    assert mil_f_8785c_parameters(30_000.0, "severe").sigma_mps == (0.0, 0.0, 0.0)
    assert mil_f_8785c_parameters(3000.0, "light", 300.0).scale_length_m == (300.0,) * 3


def test_validation():
    with pytest.raises(ValueError, match="severity"):
        mil_f_8785c_parameters(100.0, "extreme")
    turbulence = DrydenTurbulence.mil_f_8785c(1, "light", sigma_scale=2.0)
    with pytest.raises(ValueError, match="dt"):
        turbulence.step(-0.1, 50.0, 100.0)
    with pytest.raises(ValueError, match="airspeed"):
        turbulence.step(0.1, 0.0, 100.0)
    with pytest.raises(ValueError, match="scale_length_m"):
        DrydenTurbulence(1, DrydenParameters((1.0, 1.0, 1.0), (1.0, 0.0, 1.0))).step(0.1, 50.0, 0.0)
    with pytest.raises(ValueError, match="sigma_scale"):
        DrydenTurbulence.mil_f_8785c(1, "light", sigma_scale=-1.0)


def test_noise_drawn_ahead_in_blocks_is_the_sequence_of_one_draw_per_step(monkeypatch):
    """The filter's noise comes in blocks (turbulence.NOISE_ROWS rows of 5); any block size,
    down to one row per step (the former one draw of 5 per step), gives the same gusts bit for
    bit, across block boundaries and changing airspeed and altitude."""
    import wires_plant.turbulence as turbulence

    def gusts(rows):
        monkeypatch.setattr(turbulence, "NOISE_ROWS", rows)
        t = DrydenTurbulence.mil_f_8785c(5, "moderate")
        return np.array([t.step(0.01, 60.0 + 0.1 * k, 300.0 + 2.0 * k) for k in range(700)])
    reference = gusts(1)
    for rows in (7, 256):
        assert np.array_equal(gusts(rows), reference)
    rng = np.random.default_rng(5)            # the draws themselves: the seed's normal stream
    rng.standard_normal(5)
    t = DrydenTurbulence.mil_f_8785c(5, "moderate")
    assert np.array_equal(t.state[6:11], rng.standard_normal(5))
