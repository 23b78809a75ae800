"""Rotations, quaternions, Euler angles, WGS84 (A-1..A-13)."""
import math

import numpy as np
import pytest

from wires_plant import frames

rng = np.random.default_rng(7)


def random_euler():
    return rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)


def test_quaternion_dcm_is_transpose_of_a6():
    for _ in range(20):
        roll, pitch, yaw = random_euler()
        q = frames.quat_from_euler(roll, pitch, yaw)
        np.testing.assert_allclose(frames.quat_to_dcm(q), frames.dcm_ned_to_body(roll, pitch, yaw).T, atol=1e-14)
        assert frames.quat_to_euler(q) == pytest.approx((roll, pitch, yaw), abs=1e-12)
        # (A-6-b) printed element (1,3) = -sin(pitch), (3,3) = cos(pitch) cos(roll)
        dcm = frames.dcm_ned_to_body(roll, pitch, yaw)
        assert dcm[0, 2] == pytest.approx(-math.sin(pitch)) and dcm[2, 2] == pytest.approx(math.cos(pitch) * math.cos(roll))


def test_quaternion_product_composes_rotations():
    a, b = frames.quat_from_euler(*random_euler()), frames.quat_from_euler(*random_euler())
    np.testing.assert_allclose(frames.quat_to_dcm(frames.quat_multiply(a, b)),
                               frames.quat_to_dcm(a) @ frames.quat_to_dcm(b), atol=1e-14)
    assert np.linalg.norm(frames.quat_normalize(-2.0 * a)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="quaternion"):
        frames.quat_normalize([0.0, 0.0, 0.0, 0.0])


def test_quaternion_rate_matches_euler_rates():
    roll, pitch, yaw = 0.3, -0.4, 1.0
    rates = (0.2, -0.1, 0.3)
    q = frames.quat_from_euler(roll, pitch, yaw)
    dt = 1e-6
    q_next = frames.quat_normalize(q + dt * np.array(frames.quat_rate(q, rates)))
    euler_dot = (np.array(frames.quat_to_euler(q_next)) - (roll, pitch, yaw)) / dt
    np.testing.assert_allclose(euler_dot, frames.euler_rates(roll, pitch, rates), rtol=1e-5)


def test_air_angles_round_trip_and_wind_axes():
    velocity = frames.velocity_from_air_angles(100.0, 0.2, -0.1)
    assert frames.air_angles(velocity) == pytest.approx((100.0, 0.2, -0.1))
    # the wind axis X_W is the air velocity direction
    np.testing.assert_allclose(frames.dcm_body_to_wind(0.2, -0.1) @ velocity, [100.0, 0.0, 0.0], atol=1e-12)


def test_geodetic_ecef_round_trip_and_rates():
    lat, lon, h = math.radians(35.3474722), math.radians(-117.8091944), 20000.0
    ecef = frames.geodetic_to_ecef(lat, lon, h)
    lat2, lon2, h2 = frames.ecef_to_geodetic(ecef)     # Bowring's one-step formula: ~um at 20 km
    assert (lat2, lon2) == pytest.approx((lat, lon), abs=1e-12) and h2 == pytest.approx(h, abs=1e-4)
    # the NED rates move the ECEF point with the NED velocity
    v_ned = np.array([120.0, -80.0, 30.0])
    dt = 1e-3
    lat_dot, lon_dot, h_dot = frames.geodetic_rates(lat, h, v_ned)
    moved = frames.geodetic_to_ecef(lat + lat_dot * dt, lon + lon_dot * dt, h + h_dot * dt)
    np.testing.assert_allclose(frames.dcm_ecef_to_ned(lat, lon) @ (moved - ecef) / dt, v_ned, atol=1e-4)


def test_flight_path_and_course():
    gamma, course = frames.flight_path_and_course([0.0, -100.0, 10.0])
    assert gamma == pytest.approx(-math.atan2(10.0, 100.0)) and course == pytest.approx(-math.pi / 2)
