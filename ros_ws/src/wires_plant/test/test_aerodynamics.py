"""Aerodynamic forces and moments (A-43..A-51)."""
import math

import numpy as np
import pytest

from wires_plant.aero_database import AeroDatabase
from wires_plant.aerodynamics import body_force, body_moment, check_neglect, force_coefficients
from wires_plant.frames import velocity_from_air_angles
from wires_plant.vehicle import VehicleParameters

ALPHA, BETA, V, QBAR = 0.15, 0.05, 150.0, 9000.0
RATES, CONTROLS = (0.2, -0.1, 0.05), (0.03, -0.08, 0.04)


@pytest.fixture(scope="module")
def setup():
    vehicle = VehicleParameters.load()
    c = AeroDatabase.load().coefficient_vector(ALPHA, 0.6).tolist()
    return vehicle, c


def moments(vehicle, c, alpha_dot=0.0):
    cl, cd, cy = force_coefficients(c, BETA, V, RATES, CONTROLS, vehicle)
    force = body_force(cl, cd, cy, ALPHA, QBAR, vehicle)
    return (cl, cd, cy), force, np.array(body_moment(c, BETA, V, RATES, CONTROLS, alpha_dot, force, QBAR, vehicle))


def test_cg_offset_correction_matches_a51(setup):
    vehicle, c = setup
    dx, dz = 0.08, -0.03
    shifted = VehicleParameters(vehicle.mass_kg, vehicle.inertia_kgm2, vehicle.wing_area_m2, vehicle.span_m,
                                vehicle.mean_chord_m, vehicle.body_length_m, (dx, dz))
    (cl, cd, cy), _, base = moments(vehicle, c)
    _, _, moved = moments(shifted, c)
    qs, b, cbar = QBAR * vehicle.wing_area_m2, vehicle.span_m, vehicle.mean_chord_m
    sa, ca = math.sin(ALPHA), math.cos(ALPHA)
    expected = np.array([
        qs * b * (-cy * dz / b),                                                     # (A-51-a)
        qs * cbar * ((dx * sa - dz * ca) * cd + (dx * ca + dz * sa) * cl) / cbar,    # (A-51-b..d)
        qs * b * (cy * dx / b)])                                                     # (A-51-e)
    np.testing.assert_allclose(moved - base, expected, rtol=1e-12)


def test_rate_terms_use_cbar_over_2v(setup):
    vehicle, c = setup
    _, _, m0 = moments(vehicle, c, alpha_dot=0.0)
    _, _, m1 = moments(vehicle, c, alpha_dot=0.5)
    cbar = vehicle.mean_chord_m
    # (A-47-e): Cm_alphadot cbar alpha_dot / 2V (REFERENCE.md B.1: not b)
    assert m1[1] - m0[1] == pytest.approx(QBAR * vehicle.wing_area_m2 * cbar * c[8] * cbar * 0.5 / (2 * V), rel=1e-12)
    assert (m1[0], m1[2]) == (m0[0], m0[2])


def test_drag_opposes_and_lift_is_normal_to_velocity(setup):
    vehicle, c = setup
    cl, cd, cy = force_coefficients(c, 0.0, V, RATES, CONTROLS, vehicle)
    force = np.array(body_force(cl, cd, cy, ALPHA, QBAR, vehicle))
    direction = velocity_from_air_angles(1.0, ALPHA, 0.0)
    qs = QBAR * vehicle.wing_area_m2
    assert force @ direction == pytest.approx(-qs * cd, rel=1e-12)
    assert np.linalg.norm(force - (force @ direction) * direction - [0.0, qs * cy, 0.0]) == pytest.approx(qs * abs(cl), rel=1e-12)
    # drag grows with |delta_e| for either sign (A-47-b)
    up = force_coefficients(c, 0.0, V, RATES, (0.0, 0.1, 0.0), vehicle)[1]
    down = force_coefficients(c, 0.0, V, RATES, (0.0, -0.1, 0.0), vehicle)[1]
    assert up == pytest.approx(down) and up > c[1]


def test_positive_aileron_rolls_left(setup):
    # thesis mixing (5.4-1): +delta_a lowers the right elevon -> more lift on the right -> roll left
    vehicle, c = setup
    no_rates = (0.0, 0.0, 0.0)
    cl, cd, cy = force_coefficients(c, 0.0, V, no_rates, (0.05, 0.0, 0.0), vehicle)
    force = body_force(cl, cd, cy, ALPHA, QBAR, vehicle)
    with_da = body_moment(c, 0.0, V, no_rates, (0.05, 0.0, 0.0), 0.0, force, QBAR, vehicle)
    without = body_moment(c, 0.0, V, no_rates, (0.0, 0.0, 0.0), 0.0, force, QBAR, vehicle)
    assert with_da[0] - without[0] < 0.0
    with pytest.raises(ValueError, match="neglect"):
        check_neglect({"Cm_de"})
