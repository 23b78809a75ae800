"""Chapter-4 longitudinal model (4.2-5/4.2-7): equilibrium at the trims, Jacobian, f13 with c-bar."""
import math

import numpy as np
import pytest

from wires_plant.aero_database import AeroDatabase
from wires_plant.longitudinal import LongitudinalModel
from wires_plant.trim import chapter4_trim

DEG = math.pi / 180


@pytest.fixture(scope="module")
def model():
    return LongitudinalModel()


def numerical_jacobian(model, x, delta_e, steps=(1e-4, 1e-7, 1e-7, 1e-7)):
    columns = []
    for i, h in enumerate(steps):
        e = np.zeros(4)
        e[i] = h
        columns.append((model.derivative(x + e, delta_e) - model.derivative(x - e, delta_e)) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("alpha_deg, airspeed, pitch_deg, elevator_deg",
                         [(5.0, 161.04, -16.806, -0.7534), (12.0, 101.82, -5.361, -8.5046)])
def test_reference_trims_are_equilibria(model, alpha_deg, airspeed, pitch_deg, elevator_deg):
    trim = chapter4_trim(alpha_deg * DEG)
    for value, reference in ((trim.airspeed_mps, airspeed), (trim.pitch_rad / DEG, pitch_deg),
                             (trim.elevator_rad / DEG, elevator_deg)):
        assert value == pytest.approx(reference, rel=5e-4)                     # REFERENCE B.2
    x = np.array([trim.airspeed_mps, trim.alpha_rad, 0.0, trim.pitch_rad])
    np.testing.assert_allclose(model.derivative(x, trim.elevator_rad), 0.0, atol=1e-12)
    # the REFERENCE numbers themselves, rounded, leave only rounding-size residuals
    rounded = np.array([airspeed, alpha_deg * DEG, 0.0, pitch_deg * DEG])
    assert np.max(np.abs(model.derivative(rounded, elevator_deg * DEG))) < 5e-4   # measured 1.4e-4


@pytest.mark.parametrize("x, delta_e", [([161.0, 5 * DEG, 0.0, -16.8 * DEG], -0.01),
                                        ([120.0, 9 * DEG, 0.2, 3 * DEG], -0.1),
                                        ([101.8, 12.02 * DEG, -0.3, -5.4 * DEG], 0.05)])
def test_analytic_jacobian_matches_central_differences(model, x, delta_e):
    x = np.array(x)
    analytic = model.jacobian(x, delta_e)
    numeric = numerical_jacobian(model, x, delta_e)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-8 * np.abs(numeric).max())
    assert analytic[1, 2] == 1.0 and analytic[0, 2] == 0.0 and analytic[3, 2] == 1.0   # J23, J13, J43


def test_pitch_damping_and_control_power_carry_cbar(model):
    """J33 = rho V S cbar^2 (Cm_q + Cm_alphadot) / (4 Iyy) (4.3-25-33) and g13 = rho V^2 S cbar Cm_de
    / (2 Iyy) (4.2-7-g): scaling c-bar by k scales them by k^2 and k (f13 with c-bar, REFERENCE B.1)."""
    import dataclasses
    x = np.array([150.0, 6 * DEG, 0.0, -10 * DEG])
    stretched = LongitudinalModel(vehicle=dataclasses.replace(model.vehicle, mean_chord_m=2 * 1.072))
    assert stretched.jacobian(x)[2, 2] == pytest.approx(4 * model.jacobian(x)[2, 2], rel=1e-12)
    assert stretched.control_gain(x) == pytest.approx(2 * model.control_gain(x), rel=1e-12)
    # table values: rho 0.736, S 2.68, cbar 1.072, Iyy 1138, Cm_q -6.85, Cm_alphadot -0.0844
    j33 = 0.736 * 150.0 * 2.68 * 1.072 ** 2 / (4 * 1138.0) * (-6.85 - 0.0844)
    assert model.jacobian(x)[2, 2] == pytest.approx(j33, rel=1e-9)
    assert model.control_gain(x) == pytest.approx(0.736 * 150.0 ** 2 * 2.68 * 1.072 / (2 * 1138.0)
                                                  * (-0.00876 / DEG), rel=1e-9)


def test_short_period_at_trim_is_stable_and_static_margin_positive(model):
    trim = chapter4_trim(5 * DEG)
    x = np.array([trim.airspeed_mps, trim.alpha_rad, 0.0, trim.pitch_rad])
    eigen = np.linalg.eigvals(model.jacobian(x, trim.elevator_rad))
    assert np.all(eigen.real < 0.0)                   # statically and dynamically stable airframe (4.4)
    assert model.jacobian(x, trim.elevator_rad)[2, 1] < 0.0                    # Cm_alpha < 0


def test_invalid_inputs(model):
    with pytest.raises(ValueError, match="airspeed"):
        model.derivative([0.0, 0.1, 0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="density"):
        LongitudinalModel(environment=(5000.0, 9.806, -1.0))
    assert isinstance(model.aero, AeroDatabase)
