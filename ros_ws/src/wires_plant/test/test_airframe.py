"""airframe_derivative (5.2-1, A-67/71/73/75/58) against the body-axis 6-DOF derivative."""
import math

import numpy as np
import pytest

from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import INVERSION_OPTIONS, AirframeOptions, AirPoint, airframe_derivative
from wires_plant.atmosphere import us1976
from wires_plant.frames import euler_rates
from wires_plant.sixdof import InitialCondition, SixDofPlant
from wires_plant.surfaces import mix
from wires_plant.vehicle import VehicleParameters


@pytest.fixture(scope="module")
def vehicle():
    # Ixz and CG offsets non-zero so that the full tensor and are exercised
    base = VehicleParameters.load()
    inertia = np.array(base.inertia_kgm2)
    inertia[0, 2] = inertia[2, 0] = -40.0
    return VehicleParameters(base.mass_kg, inertia, base.wing_area_m2, base.span_m,
                             base.mean_chord_m, base.body_length_m, (0.06, -0.03))


def test_agrees_with_sixdof_at_random_states(vehicle):
    db = AeroDatabase.load()
    rng = np.random.default_rng(3)
    for _ in range(25):
        airspeed = rng.uniform(60.0, 300.0)
        alpha, beta = rng.uniform(-0.1, 0.4), rng.uniform(-0.15, 0.15)
        rates = rng.uniform(-0.5, 0.5, 3)
        roll, pitch, yaw = rng.uniform(-1.0, 1.0), rng.uniform(-0.8, 0.8), rng.uniform(-3.0, 3.0)
        controls = rng.uniform(-0.3, 0.3, 3)
        height = rng.uniform(1000.0, 30000.0)
        plant = SixDofPlant(vehicle, db, InitialCondition(0.6, -2.0, height, airspeed, alpha, beta,
                                                          roll, pitch, yaw, tuple(rates)))
        sd = plant.state_derivative(mix(*controls))
        u, v, w = plant.state[5:8]
        u_dot, v_dot, w_dot = sd[5:8]
        vc_dot = (u * u_dot + v * v_dot + w * w_dot) / airspeed
        expected = np.concatenate([
            [vc_dot, (u * w_dot - w * u_dot) / (u * u + w * w),
             (v_dot * airspeed - v * vc_dot) / (airspeed**2 * math.cos(beta))],
            sd[12:15], euler_rates(roll, pitch, rates)[:2]])
        atm = us1976(height)
        air = AirPoint(atm.density_kgm3, atm.speed_of_sound_mps, plant.gravity)
        x1 = [airspeed, alpha, beta, *rates, roll, pitch]
        got = airframe_derivative(x1, controls, air, vehicle, db)
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-11)


def test_neglect_options():
    vehicle, db = VehicleParameters.load(), AeroDatabase.load()
    air = AirPoint(0.736, 320.5, 9.806)
    x1 = [160.0, 0.09, 0.0, 0.0, 0.05, 0.0, 0.0, -0.3]
    full = airframe_derivative(x1, [0.0, -0.1, 0.0], air, vehicle, db)
    reduced = airframe_derivative(x1, [0.0, -0.1, 0.0], air, vehicle, db, INVERSION_OPTIONS)
    c = db.coefficients(0.09, 160.0 / 320.5)
    k = 0.5 * 0.736 * 160.0**2 * vehicle.wing_area_m2 / vehicle.mass_kg
    # V_dot differs by the CD_de |de| drag term, alpha_dot by the CL_de de + CL_q cbar Q / 2V lift terms
    assert full[0] - reduced[0] == pytest.approx(-k * c.CD_de * 0.1, rel=1e-9)
    dcl = c.CL_de * -0.1 + c.CL_q * vehicle.mean_chord_m * 0.05 / 320.0
    assert full[1] - reduced[1] == pytest.approx(-k * dcl / 160.0, rel=1e-9)
    with pytest.raises(ValueError, match="neglect"):
        AirframeOptions(neglect={"Cm_q"})
    with pytest.raises(ValueError, match="airspeed"):
        airframe_derivative([0.0] * 8, [0.0] * 3, air, vehicle, db)
