"""INDI (wires_control.incremental): equal to HDI for an exact model, one step to the desired
angular acceleration under a moment-offset error, geometric convergence under a control-power
error, the servo model advanced by the commands, bad input rejected."""
import math

import numpy as np
import pytest

from wires_control.hdi import AttitudeController
from wires_control.incremental import RATE_ROWS, IncrementalCorrection
from wires_control.servo import ServoBank
from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import AirPoint, airframe_derivative
from wires_plant.surfaces import mix, unmix
from wires_plant.vehicle import VehicleParameters

DEG = math.pi / 180.0
AIR = AirPoint(density=0.736, speed_of_sound=320.5, gravity=9.806)   # about 5 km
X1 = np.array([150.0, 5.0 * DEG, 1.0 * DEG, 0.05, 0.02, -0.03, 10.0 * DEG, 2.0 * DEG])
COMMAND = X1[[1, 2, 6]] + np.array([1.0, 0.5, 5.0]) * DEG
DEFLECTION = np.array([1.0, -4.0, 0.5]) * DEG         # delta_0 = [da, de, dr] of the servo model


@pytest.fixture(scope="module")
def model():
    return VehicleParameters.load(), AeroDatabase.load()


def controllers(model):
    """(HDI, INDI) on the same model, the INDI servo model resting at DEFLECTION."""
    vehicle, db = model
    incremental = IncrementalCorrection(ServoBank.default(), 1e4)
    indi = AttitudeController(None, vehicle, db, incremental=incremental)
    incremental.servos.reset(mix(*DEFLECTION))
    return AttitudeController(None, vehicle, db), indi


def body_accel(x1, deflection, vehicle, db, options):
    """omega_dot of the airframe model at the deflection [da, de, dr] (the 'measurement')."""
    return airframe_derivative(x1, deflection, AIR, vehicle, db, options)[RATE_ROWS]


def test_exact_model_gives_the_hdi_command(model):
    """Measured acceleration = the inversion model's at delta_0: INDI's command is HDI's (1e-12)."""
    hdi, indi = controllers(model)
    measured = body_accel(X1, DEFLECTION, *model, indi.options)
    surfaces_hdi, _ = hdi.compute(X1, AIR, COMMAND, 0.01)
    surfaces_indi, diag = indi.compute(X1, AIR, COMMAND, 0.01, angular_accel=measured)
    assert np.max(np.abs(diag["incremental_correction"])) < 1e-12
    np.testing.assert_allclose(surfaces_indi, surfaces_hdi, atol=1e-12)


def test_moment_offset_is_removed_in_one_step(model):
    """A true pitching/rolling moment the model lacks (Cm, Cl offsets): the INDI command gives
    the true airframe the body acceleration the HDI law asks of the model, to 1e-9 rad/s^2."""
    vehicle, db = model
    hdi, indi = controllers(model)
    truth = db.dispersed({}, {"Cm": 0.01, "Cl_beta": 0.02})
    measured = body_accel(X1, DEFLECTION, vehicle, truth, indi.options)
    y2_hdi = hdi.law(X1, AIR, COMMAND)[0]
    desired = body_accel(X1, y2_hdi, vehicle, db, indi.options)
    _, diag = indi.compute(X1, AIR, COMMAND, 0.01, angular_accel=measured)
    achieved = body_accel(X1, diag["y2_command"], vehicle, truth, indi.options)
    assert np.max(np.abs(achieved - desired)) < 1e-9
    assert np.max(np.abs(diag["incremental_correction"])) > 1.0 * DEG    # the error was large


def test_control_power_error_converges_geometrically(model):
    """True elevator and aileron power 15 % low: each INDI step with delta_0 = the last command
    cuts the acceleration error by the factor 1 - 0.85 = 0.15 (the increment's gain error)."""
    vehicle, db = model
    hdi, _ = controllers(model)
    truth = db.dispersed({"Cm_de": 0.85, "Cl_da": 0.85, "Cn_da": 0.85}, {})
    y2_hdi = hdi.law(X1, AIR, COMMAND)[0]
    options = hdi.options
    desired = body_accel(X1, y2_hdi, vehicle, db, options)
    errors, deflection = [], DEFLECTION
    for _ in range(6):
        incremental = IncrementalCorrection(ServoBank.default(), 1e4)
        indi = AttitudeController(None, vehicle, db, incremental=incremental)
        incremental.servos.reset(mix(*deflection))
        measured = body_accel(X1, deflection, vehicle, truth, options)
        deflection = indi.compute(X1, AIR, COMMAND, 0.01, angular_accel=measured)[1]["y2_command"]
        errors.append(np.linalg.norm(body_accel(X1, deflection, vehicle, truth, options) - desired))
    ratios = np.array(errors[1:]) / np.array(errors[:-1])
    np.testing.assert_allclose(ratios, 0.15, atol=0.01)
    assert errors[-1] < 1e-4 * errors[0]


def test_servo_model_follows_the_commands_it_sent(model):
    """delta_0 is the servo model's deflection after the commands: the bank stepped alike."""
    _, indi = controllers(model)
    indi.incremental.reset()
    reference = ServoBank.default()
    for _ in range(5):
        measured = body_accel(X1, indi.incremental.deflection(), *model, indi.options)
        surfaces, _ = indi.compute(X1, AIR, COMMAND, 0.01, angular_accel=measured)
        reference.step(0.01, surfaces)
        np.testing.assert_array_equal(indi.incremental.deflection(),
                                      np.array(unmix(reference.state.position)))


def test_bad_measurement_is_rejected(model):
    _, indi = controllers(model)
    with pytest.raises(ValueError, match="angular_accel"):
        indi.compute(X1, AIR, COMMAND, 0.01)
    with pytest.raises(ValueError, match="angular_accel"):
        indi.compute(X1, AIR, COMMAND, 0.01, angular_accel=[0.0, math.nan, 0.0])
