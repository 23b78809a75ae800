"""The guidance's point-mass glide model (appendix C, corrected C-1) against the 6-DOF plant
flying the same alpha / velocity-bank history under the HDI controller and 4 Hz servos."""
import math

import numpy as np
import pytest

from wires_control.hdi import AttitudeController
from wires_control.servo import ServoBank
from wires_guidance.point_mass import GlideState, PointMassModel, predict_trajectory
from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import G0, us1976
from wires_plant.frames import roll_for_velocity_bank
from wires_plant.sixdof import InitialCondition, SixDofPlant
from wires_plant.vehicle import VehicleParameters

DT = 0.01
DURATION_S = 100.0
ALPHA = math.radians(12.0)


def fly_sixdof(bank_of_time):
    """6-DOF glide from 8 km under the attitude controller; returns arrays of the flight."""
    vehicle, db = VehicleParameters.load(), AeroDatabase.load()
    initial = InitialCondition(math.radians(35.3), math.radians(-117.8), 8000.0, 150.0, ALPHA,
                               0.0, 0.0, math.radians(-5.0), math.radians(90.0))
    plant = SixDofPlant(vehicle, db, initial, substeps=1)
    controller, servos = AttitudeController(None, vehicle, db), ServoBank.default()
    rows = []
    for k in range(int(round(DURATION_S / DT)) + 1):
        out = plant.outputs()
        roll, pitch, _yaw = out.euler
        bank = bank_of_time(k * DT)
        atmosphere = us1976(out.altitude)
        air = AirPoint(atmosphere.density_kgm3, atmosphere.speed_of_sound_mps, G0)
        x1 = np.array([out.airspeed, out.alpha, out.beta, *out.rates_body, roll, pitch])
        roll_command = roll_for_velocity_bank(ALPHA, 0.0, out.flight_path_angle, bank)
        command, _ = controller.compute(x1, air, (ALPHA, 0.0, roll_command), DT)
        rows.append((k * DT, *out.position_ned, out.altitude, out.airspeed,
                     out.flight_path_angle, out.course, out.alpha, bank))
        plant.step(DT, servos.step(DT, command))
    return np.array(rows), vehicle, db


def compare(bank_of_time):
    flight, vehicle, db = fly_sixdof(bank_of_time)
    t, north, east, altitude = flight[:, 0], flight[:, 1], flight[:, 2], flight[:, 4]
    start = GlideState(north[0], east[0], altitude[0], flight[0, 5], flight[0, 6], flight[0, 7])
    prediction = predict_trajectory(PointMassModel(vehicle, db), start, t, flight[:, 8],
                                    flight[:, 9], step_s=0.5, terminal_altitude_m=0.0,
                                    max_time_s=DURATION_S)
    states = prediction.states[:, :, 0]         # rows: V, gamma, chi, h, north, east
    at = np.searchsorted(t, prediction.times)
    keep = at < t.size
    horizontal = np.hypot(states[keep, 4] - north[at[keep]], states[keep, 5] - east[at[keep]])
    vertical = np.abs(states[keep, 3] - altitude[at[keep]])
    distance_flown = np.sum(np.hypot(np.diff(north), np.diff(east)))
    return horizontal.max(), vertical.max(), distance_flown


def test_straight_glide_agrees_within_metres():
    horizontal, vertical, flown = compare(lambda t: 0.0)
    assert flown > 10_000.0
    assert horizontal < 5.0, horizontal         # measured 0.4 m
    assert vertical < 5.0, vertical             # measured 1.4 m


@pytest.mark.parametrize("bank_deg", [30.0, -45.0])
def test_banked_turn_agrees_within_two_percent_of_the_distance_flown(bank_deg):
    """The point mass ignores the pitch rate of the turn (C_L,q, C_m,q and the elevon it takes)."""
    bank = math.radians(bank_deg)
    horizontal, vertical, flown = compare(lambda t: bank if 20.0 < t < 70.0 else 0.0)
    assert horizontal < 0.02 * flown, (horizontal, flown)    # measured 90 / 120 m of 11.2 km
    assert vertical < 150.0, vertical                          # measured 81 / 93 m
