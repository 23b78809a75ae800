"""Steady-glide trims: thesis chapter-4 numbers (REFERENCE.md B.2) and the 6-DOF balance."""
import argparse
import math

import pytest

from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import us1976
from wires_plant.trim import chapter4_trim, sixdof_trim
from wires_plant.trim_cli import register
from wires_plant.vehicle import VehicleParameters

# REFERENCE.md B.2: alpha -> (Vc, Theta, delta_e), tolerance 0.05 %
REFERENCE_TRIMS = {5.0: (161.04, -16.806, -0.7534), 12.0: (101.82, -5.361, -8.5046)}


@pytest.mark.parametrize("alpha_deg", sorted(REFERENCE_TRIMS))
def test_chapter4_trim_reproduces_thesis(alpha_deg):
    result = chapter4_trim(math.radians(alpha_deg))
    airspeed, pitch_deg, elevator_deg = REFERENCE_TRIMS[alpha_deg]
    assert result.airspeed_mps == pytest.approx(airspeed, rel=5e-4)
    assert math.degrees(result.pitch_rad) == pytest.approx(pitch_deg, rel=5e-4)
    assert math.degrees(result.elevator_rad) == pytest.approx(elevator_deg, rel=5e-4)
    assert result.residual_norm < 1e-9          # airframe derivative (A-67..A-76) at the trim
    assert result.flight_path_rad == pytest.approx(result.pitch_rad - result.alpha_rad)


@pytest.mark.parametrize("alpha_deg", [5.0, 12.0])
def test_sixdof_trim_with_chapter4_data_equals_chapter4_trim(alpha_deg):
    alpha = math.radians(alpha_deg)
    expected = chapter4_trim(alpha)
    air = AirPoint(expected.density_kgm3, us1976(5000.0).speed_of_sound_mps, 9.806)
    result = sixdof_trim(alpha, 5000.0, VehicleParameters.chapter4(), AeroDatabase.chapter4(), air=air)
    assert result.residual_norm < 1e-9
    for name in ("airspeed_mps", "pitch_rad", "elevator_rad"):
        assert getattr(result, name) == pytest.approx(getattr(expected, name), rel=1e-9)
    assert abs(result.aileron_rad) < 1e-12 and abs(result.rudder_rad) < 1e-12 and abs(result.roll_rad) < 1e-12


@pytest.mark.parametrize("alpha_deg, altitude_m", [(5.0, 5000.0), (10.0, 12000.0), (15.0, 2000.0)])
def test_sixdof_trim_full_database(alpha_deg, altitude_m):
    result = sixdof_trim(math.radians(alpha_deg), altitude_m)
    assert result.residual_norm < 1e-9
    assert result.flight_path_rad < 0.0 and result.airspeed_mps > 0.0
    # the lift/drag balance of (4.4-3) holds with the effective coefficients at the trim
    db = AeroDatabase.load()
    c = db.coefficients(result.alpha_rad, result.mach)
    cl = c.CL + c.CL_de * result.elevator_rad
    cd = c.CD + c.CD_de * abs(result.elevator_rad)
    assert math.tan(result.flight_path_rad) == pytest.approx(-cd / cl, rel=1e-9)


def test_trim_rejects_bad_alpha():
    with pytest.raises(ValueError, match="alpha_rad"):
        chapter4_trim(0.0)                           # CL(0) = -0.0293: no glide
    with pytest.raises(ValueError, match="alpha_rad"):
        sixdof_trim(math.radians(60.0), 5000.0)


def test_cli_prints_the_reference_keys():
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="what"))
    args = parser.parse_args(["trim", "--alpha-deg", "5", "--altitude-m", "5000", "--model", "chapter4", "--json"])
    out = args.func(args)
    assert {"airspeed_mps", "pitch_deg", "flight_path_deg", "elevator_deg", "residual_norm"} <= set(out)
    assert out["airspeed_mps"] == pytest.approx(161.04, rel=5e-4)
    args = parser.parse_args(["trim", "--alpha-deg", "8", "--altitude-m", "8000", "--model", "sixdof"])
    assert args.func(args)["residual_norm"] < 1e-9
