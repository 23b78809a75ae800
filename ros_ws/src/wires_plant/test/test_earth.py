"""Round-Earth plant: geodesy, J2 gravitation, Coriolis, the compiled step against the
per-stage path, and plant.earth in the scenario."""
import math

import numpy as np
import pytest

from wires_msgs.scenario import load_scenario
from wires_plant.aero_database import AeroDatabase
from wires_plant.configure import build_plant
from wires_plant.earth import WGS84_A, EarthModel
from wires_plant.environment import Environment
from wires_plant.gusts import OneMinusCosineGust
from wires_plant.sixdof import InitialState, SixDofPlant
from wires_plant.turbulence import DrydenTurbulence
from wires_plant.vehicle import VehicleParameters
from wires_plant.wind import WindProfile

HOLD = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def vacuum():
    return AeroDatabase.load(_nesc_dir() / "aero" / "sphere_no_drag")


def _nesc_dir():
    from wires_plant.nesc import DATA_DIR
    return DATA_DIR


def test_geodetic_round_trip_on_both_models():
    for earth in (EarthModel.load("wgs84"), EarthModel.load("sphere")):
        for lat, lon, h in ((0.6, -2.0, 20000.0), (-1.5, 3.0, 100.0), (0.0, 0.0, 0.0),
                            (1.5707, 1.0, 85000.0)):
            back = earth.geodetic(earth.ecef(lat, lon, h))
            assert back[0] == pytest.approx(lat, abs=1e-12)
            assert back[1] == pytest.approx(lon, abs=1e-12)
            assert back[2] == pytest.approx(h, abs=1e-6)      # [m]
    sphere = EarthModel.load("sphere")
    assert np.linalg.norm(sphere.ecef(0.7, 0.2, 1000.0)) == pytest.approx(WGS84_A + 1000.0, rel=1e-15)


def test_j2_gravitation_matches_the_nesc_reference_values():
    """localGravity of the NESC data: 32.1065359519 ft/s^2 at 30 000 ft on the equator and
    32.1988102141 ft/s^2 at sea level (J2 gravitation, no centripetal term), to 1e-9."""
    earth = EarthModel.load("wgs84")
    for height_ft, gravity_fps2 in ((30000.0, 32.1065359519), (0.0, 32.1988102141)):
        g = earth.gravitation(earth.ecef(0.0, 0.0, height_ft * 0.3048))
        assert np.linalg.norm(g) / 0.3048 == pytest.approx(gravity_fps2, rel=1e-9)
    # off the equator J2 tilts the gravitation toward the equatorial plane
    north = earth.gravitation(earth.ecef(0.6, 0.0, 0.0))
    radial = earth.ecef(0.6, 0.0, 0.0) / np.linalg.norm(earth.ecef(0.6, 0.0, 0.0))
    assert abs(np.dot(north / np.linalg.norm(north), -radial)) < 1.0 - 1e-6


def _dropped(earth, seconds=20.0):
    vehicle = VehicleParameters.load(_nesc_dir() / "vehicles" / "sphere.yaml")
    initial = InitialState(0.0, 0.0, 9144.0, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, rates_inertial=True)
    plant = SixDofPlant(vehicle, vacuum(), initial, substeps=1, earth=earth,
                        environment=Environment())
    for _ in range(int(seconds / 0.01)):
        plant.step(0.01, HOLD)
    return plant.outputs()


def test_a_dropped_body_drifts_east_by_the_coriolis_term():
    """Dropped from rest on the rotating equator: east drift x = omega g t^3 / 3 (to first
    order in omega; 5 % covers the change of g with height); none without rotation."""
    rotating, still = _dropped(EarthModel.load("sphere")), _dropped(EarthModel.load("sphere", False))
    g, t, omega = 9.79, 20.0, 7.292115e-5
    assert rotating.position_ned[1] == pytest.approx(omega * g * t**3 / 3.0, rel=0.05)
    assert abs(still.position_ned[1]) < 1e-9
    drop = 9144.0 - still.altitude
    assert drop == pytest.approx(0.5 * 3.986004418e14 / (WGS84_A + 9144.0) ** 2 * t**2, rel=2e-3)


@pytest.mark.parametrize("turbulence", [False, True])
def test_compiled_step_equals_the_per_stage_path_bit_for_bit(turbulence):
    """One compiled call per step (environment) and the Python callables per RK4 stage give the
    same state and outputs, flat and round, steady wind and gusts included, and the Dryden
    turbulence (seeded, altitude-dependent) with it; advance() = step() then outputs()."""
    vehicle, db = VehicleParameters.load(), AeroDatabase.load()
    scenario = load_scenario()
    from wires_plant.configure import initial_condition
    initial = initial_condition(scenario)
    for earth in (None, EarthModel.load("wgs84")):
        def environment():
            dryden = DrydenTurbulence.mil_f_8785c(3, "severe") if turbulence else None
            return Environment(WindProfile.preset("moderate", 270.0),
                               [OneMinusCosineGust(4.0, 80.0, 0.2, (0.0, 0.6, 0.8))], dryden,
                               80.0, heading_rad=0.4)
        compiled_env, python_env, advance_env = environment(), environment(), environment()
        compiled, advanced = (SixDofPlant(vehicle, db, initial, substeps=2, earth=earth,
                                          environment=env, environment_rate=True)
                              for env in (compiled_env, advance_env))
        per_stage = SixDofPlant(vehicle, db, initial, substeps=2, earth=earth,
                                wind_ned=python_env.wind_ned, wind_rate_ned=python_env.wind_rate_ned)
        assert compiled._compiled and advanced._compiled and not per_stage._compiled
        surfaces = (np.array([0.01, -0.02, 0.005]), (0.1, 0.05, -0.02))
        for _ in range(150):
            compiled.step(0.01, surfaces)
            per_stage.step(0.01, surfaces)
            a, b = compiled.outputs(), per_stage.outputs()
            c = advanced.advance(0.01, surfaces)
            assert np.array_equal(a.values, b.values) and np.array_equal(a.values, c.values)
            assert a.time == c.time and a.atmosphere_clamped == c.atmosphere_clamped
        assert np.array_equal(compiled.state, per_stage.state)
        assert np.array_equal(compiled.state, advanced.state)
        assert np.any(a.wind_ned != 0.0) and compiled.time == per_stage.time == advanced.time


def test_scenario_earth_models_and_the_map_ned_outputs():
    """plant.earth wgs84: odometry in map_ned (tangent plane at the origin), navsat geodetic;
    after 60 s open loop the round and flat plants differ by metres, not kilometres."""
    flat = build_plant(load_scenario(None, []))[0]
    round_plant = build_plant(load_scenario(None, ["plant.earth=wgs84"]))[0]
    assert flat.earth is None and round_plant.earth.name == "wgs84"
    start = round_plant.outputs()
    np.testing.assert_allclose(start.position_ned, [0.0, 0.0, -20000.0], atol=1e-6)
    np.testing.assert_allclose(start.euler, flat.outputs().euler, atol=1e-12)
    assert start.airspeed == pytest.approx(80.0, abs=1e-9)
    for _ in range(6000):
        flat.step(0.01, HOLD)
        round_plant.step(0.01, HOLD)
    a, b = flat.outputs(), round_plant.outputs()
    assert np.linalg.norm(a.position_ned[:2] - b.position_ned[:2]) < 200.0
    # map_ned's down is not minus the height away from the origin: Earth curvature d^2 / 2R
    distance = np.linalg.norm(b.position_ned[:2])
    assert b.altitude + b.position_ned[2] == pytest.approx(distance**2 / (2 * 6.37e6), rel=0.02)
    sphere = build_plant(load_scenario(None, ["plant.earth=sphere", "plant.earth_rotation=false"]))[0]
    assert sphere.earth.rotation_radps == 0.0 and sphere.earth.j2 == 0.0
    with pytest.raises(ValueError, match="plant.earth"):
        load_scenario(None, ["plant.earth=ellipsoid"])


def test_rates_inertial_differ_from_earth_relative_by_the_earth_rate():
    out = build_plant(load_scenario(None, ["plant.earth=wgs84"]))[0].outputs()
    assert np.abs(out.rates_body).max() < 1e-18
    assert np.linalg.norm(out.rates_inertial_body) == pytest.approx(7.292115e-5, rel=1e-12)
    assert math.isfinite(out.angular_accel_body.sum())
