"""The controller loop's compiled step (ControllerLoop.prepare's _state_kernel,
AttitudeController.step's _step_kernel) against the Python path (quat_to_euler, inversion_terms,
AttitudeController.compute) bit for bit: law hdi with PD and with model following, law indi with
model following and the roll reserve, and the laws step leaves to compute (PID, frequency limit)."""
import math

import numpy as np
import pytest

from wires_control.controller_loop import ControllerLoop
from wires_control.hdi import AIR_POINT, X1
from wires_msgs.contract import AccelData, OdometryData
from wires_msgs.scenario import SCENARIO_DIR, load_scenario
from wires_plant.frames import quat_from_euler

DEG = math.pi / 180.0
DIAGNOSTICS = ("condition_number", "fallback_used", "saturated", "v", "y2_command",
               "incremental_correction", "surface_command_raw")
CASES = {
    "hdi_pd": (None, ()),
    "hdi_model_following": (None, ("control.feedback_omega_hz=0.6",)),
    "indi_robust": ("robust_flight_software.yaml", ()),
    "hdi_pid": (None, ("control.pseudo_input=pid",)),
    "hdi_frequency_limit": (None, ("control.authority_error_deg=6",)),
}


def inputs(count, seed=7):
    """(odometry, air data values, accel, command) of random states: level to steep, slow to
    fast, small to large command errors (some beyond the surfaces' reach)."""
    rng = np.random.default_rng(seed)
    steps = []
    for k in range(count):
        roll, pitch, yaw = rng.uniform(-60, 60) * DEG, rng.uniform(-30, 30) * DEG, rng.uniform(-3, 3)
        airspeed = rng.uniform(60.0, 300.0)
        alpha, beta = rng.uniform(-5, 25) * DEG, rng.uniform(-5, 5) * DEG
        air = np.array([airspeed, alpha, beta, airspeed / rng.uniform(290.0, 340.0),
                        0.0, rng.uniform(0.05, 1.2), 0.0, 0.0, 0.0])
        odometry = OdometryData(k, np.zeros(3), np.array(quat_from_euler(roll, pitch, yaw)),
                                np.zeros(3), rng.normal(scale=0.2, size=3))
        accel = AccelData(k, np.zeros(3), rng.normal(scale=0.5, size=3))
        command = np.array([alpha, beta, roll]) + rng.normal(scale=(3, 1, 20)) * DEG * (
            10.0 if k % 7 == 0 else 1.0)
        steps.append((odometry, air, accel, command))
    return steps


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_step_is_the_python_path_bit_for_bit(case):
    path, overrides = CASES[case]
    scenario = load_scenario(None if path is None else SCENARIO_DIR / path, overrides)
    compiled, python = ControllerLoop(scenario), ControllerLoop(scenario)
    python.controller.step = None           # never called: Python's prepare, compute's path
    dt_ns = round(compiled.dt * 1e9)
    for k, (odometry, air, accel, command) in enumerate(inputs(300)):
        stamp = k * dt_ns
        x1, point = python._x1_and_air(odometry, air)            # Python's prepare
        terms = python.controller.inversion_terms(x1, point)
        python._prepared = (stamp, (x1, point, terms))
        expected = python.compute(stamp, odometry, air, accel, command, False)
        actual = compiled.compute(stamp, odometry, air, accel, command, False)
        assert actual.tobytes() == expected.tobytes(), (case, k)
        state = compiled._prepared[1]
        assert state[X1:X1 + 8].tobytes() == x1.tobytes(), (case, k)
        assert tuple(state[AIR_POINT:AIR_POINT + 3]) == tuple(map(float, point)), (case, k)
        for name, part in vars(compiled.controller.state_terms(state)).items():
            assert part.tobytes() == getattr(terms, name).tobytes(), (case, k, name)
        for key in DIAGNOSTICS:
            a, e = np.asarray(compiled._last_diag[key]), np.asarray(python._last_diag[key])
            assert a.tobytes() == e.tobytes() and a.dtype == e.dtype, (case, k, key)
    assert compiled.counts == python.counts
    assert compiled.counts["saturated_steps"] > 0
