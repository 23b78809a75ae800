"""Wind estimate of the guidance (issue 15): the measured wind is the ground velocity minus the
air-relative velocity, and the bias is the exactly discretised first-order filter of its
difference from the modelled profile; bad samples are rejected and the estimate kept."""
import math

import numpy as np
import pytest

from wires_guidance.wind_estimate import WindEstimator, measured_wind_ned
from wires_plant.frames import quat_from_euler, quat_to_dcm, velocity_from_air_angles

AIR = (150.0, 0.2, 0.03)          # airspeed [m/s], alpha, beta [rad]


def body_ground_velocity(quaternion, wind_ned, airspeed, alpha, beta):
    """Body ground velocity of a vehicle flying (airspeed, alpha, beta) through wind_ned."""
    return velocity_from_air_angles(airspeed, alpha, beta) + quat_to_dcm(quaternion).T @ wind_ned


@pytest.mark.parametrize("euler, wind", [((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
                                         ((0.3, -0.1, 2.0), (3.0, -4.0, 2.5)),
                                         ((-1.2, 0.4, -2.9), (-12.0, 7.0, -10.0))])
def test_measured_wind_is_ground_minus_air_velocity(euler, wind):
    q = quat_from_euler(*euler)
    velocity = body_ground_velocity(q, np.array(wind), *AIR)
    np.testing.assert_allclose(measured_wind_ned(q, velocity, *AIR), wind, atol=1e-12)


def test_bias_is_the_filtered_difference_from_the_profile():
    """Profile W_m(h) = (h / 1000, 0, 0); the truth adds (1, -2, 3) m/s from t = 1 s. With the
    sample held over each 10 ms step, the bias after n steps is d (1 - exp(-n dt / tau))."""
    tau, dt, step = 2.0, 0.01, np.array([1.0, -2.0, 3.0])
    estimator = WindEstimator(lambda h: np.array([h * 1e-3, 0.0, 0.0]), tau)
    q = quat_from_euler(0.2, 0.05, 1.0)
    assert np.array_equal(estimator.bias_ned, np.zeros(3))
    count = 0
    for k in range(int(round((1.0 + tau) / dt)) + 1):
        t = k * dt
        altitude = 8000.0 - 50.0 * t                         # the profile changes on the way
        wind = np.array([altitude * 1e-3, 0.0, 0.0]) + (step if t >= 1.0 - 1e-9 else 0.0)
        bias = estimator.update(t, q, body_ground_velocity(q, wind, *AIR), *AIR, altitude)
        count += t >= 1.0 - 1e-9
    np.testing.assert_allclose(bias, step * (1.0 - math.exp(-count * dt / tau)), atol=1e-9)
    np.testing.assert_allclose(bias, step * (1.0 - math.exp(-1.0)), rtol=0.01)   # one tau


def test_bad_samples_are_rejected_and_the_estimate_kept():
    estimator = WindEstimator(lambda h: np.zeros(3), 3.0)
    q = quat_from_euler(0.0, 0.0, 0.5)
    velocity = body_ground_velocity(q, np.array([0.0, 0.0, 4.0]), *AIR)
    first = estimator.update(1.0, q, velocity, *AIR, 5000.0)
    np.testing.assert_allclose(first, [0.0, 0.0, 4.0], atol=1e-12)   # starts at the first sample
    with pytest.raises(ValueError, match="after"):
        estimator.update(1.0, q, velocity, *AIR, 5000.0)
    with pytest.raises(ValueError, match="finite"):
        estimator.update(1.1, q, velocity, float("nan"), AIR[1], AIR[2], 5000.0)
    assert np.array_equal(estimator.bias_ned, first) and estimator.time_s == 1.0
    with pytest.raises(ValueError, match="time_constant_s"):
        WindEstimator(lambda h: np.zeros(3), 0.0)
