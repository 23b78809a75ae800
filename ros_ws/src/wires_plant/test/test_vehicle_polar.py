"""The trimmed polar of a real vehicle (CG offset, elevon travel) against the 6-DOF steady glide."""
import math

import numpy as np
import pytest

from wires_plant.aero_database import AeroDatabase
from wires_plant.trim import sixdof_trim
from wires_plant.vehicle import VehicleParameters
from wires_plant.vehicle_polar import VehicleTrimmedPolar

DB = AeroDatabase.load()
NO_LIMIT_RAD = math.radians(45.0)


def test_at_the_reference_point_without_limit_it_is_the_databases_trimmed_polar():
    polar = VehicleTrimmedPolar(VehicleParameters.load(), DB, NO_LIMIT_RAD)
    alpha = np.radians([4.0, 8.0, 14.0, 20.0])
    mach = np.array([0.3, 0.5, 0.7, 0.9])
    expected = DB.trimmed_lift_drag(alpha, mach)
    np.testing.assert_allclose(polar.trimmed_lift_drag(alpha, mach), expected, rtol=1e-10)


@pytest.mark.parametrize("cg_offset_m", [(0.03, 0.0), (-0.03, 0.02)])
def test_a_displaced_cg_trims_as_the_6dof_steady_glide(cg_offset_m):
    """sixdof_trim balances all six equations of the plant (A-67..A-76) with the offset vehicle:
    its elevator and its glide ratio (flight path atan(-CD/CL)) are the polar's, to 1e-8."""
    vehicle = VehicleParameters.load().dispersed(cg_offset_m=cg_offset_m)
    polar = VehicleTrimmedPolar(vehicle, DB, NO_LIMIT_RAD)
    alpha = math.radians(12.0)
    glide = sixdof_trim(alpha, 10000.0, vehicle, DB)
    assert polar.trim_elevator(alpha, glide.mach) == pytest.approx(glide.elevator_rad, abs=1e-8)
    cl, cd = polar.trimmed_lift_drag(alpha, glide.mach)
    assert math.atan(-cd / cl) == pytest.approx(glide.flight_path_rad, abs=1e-8)
    nominal = sixdof_trim(alpha, 10000.0, VehicleParameters.load(), DB)
    assert abs(glide.elevator_rad - nominal.elevator_rad) > math.radians(0.3)   # it matters


def test_beyond_the_travel_it_flies_the_alpha_the_stop_trims():
    """A command whose trim elevator lies beyond the travel: the vehicle glides at the lower
    alpha whose steady glide needs the elevator at its stop, on that alpha's polar."""
    vehicle = VehicleParameters.load()
    alpha, mach = math.radians(20.0), 0.6
    free = VehicleTrimmedPolar(vehicle, DB, NO_LIMIT_RAD)
    needed = free.trim_elevator(alpha, mach)
    limited = VehicleTrimmedPolar(vehicle, DB, 0.8 * abs(needed))
    flown, elevator = limited.flown(alpha, mach)
    assert elevator == pytest.approx(math.copysign(0.8 * abs(needed), needed))
    assert math.radians(5.0) < flown < alpha
    assert free.trim_elevator(flown, mach) == pytest.approx(elevator, abs=1e-9)
    assert limited.trimmed_lift_drag(alpha, mach) == pytest.approx(free.trimmed_lift_drag(flown, mach))
    assert limited.trimmed_lift_drag(flown, mach) == pytest.approx(free.trimmed_lift_drag(flown, mach))


def test_a_bad_travel_is_rejected():
    with pytest.raises(ValueError, match="elevator_travel_rad"):
        VehicleTrimmedPolar(VehicleParameters.load(), DB, 0.0)
