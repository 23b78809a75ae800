"""Closed-loop linearization along a flight (thesis 5.3): ideal poles, ATF poles, Jacobian check."""
import json
import math

import numpy as np
import pytest
from scipy import linalg, optimize

from wires_plant.aero_database import COEFFICIENT_NAMES, AeroDatabase
from wires_plant.airframe import AirPoint, AirframeOptions, airframe_derivative
from wires_plant.vehicle import VehicleParameters
from wires_control.analysis import atf, linearize as lin
from wires_control.hdi import AttitudeController
from wires_control.servo import SurfaceConfig

DEG = math.pi / 180.0
AIR = AirPoint(density=0.736, speed_of_sound=320.5, gravity=9.806)
INVERSION_NEGLECT = frozenset({"CL_de", "CD_de", "CL_q"})
OMEGA = 2.0 * math.pi                 # 1 Hz attitude (table 5.4-1)
ZETA = 1.0 / math.sqrt(2.0)


@pytest.fixture(scope="module")
def vehicle():
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def thesis_db():
    """Shipped database without the surfaces' side force: the thesis's model (5.2-6)."""
    db = AeroDatabase.load()
    values = db.values.copy()
    for name in ("Cy_da", "Cy_dr"):
        values[COEFFICIENT_NAMES.index(name)] = 0.0
    return AeroDatabase(db.alpha_rad, db.mach, values)


def trim_state(vehicle, db, alpha=5.0 * DEG):
    """Wings-level steady glide at alpha: V_dot = alpha_dot = Q_dot = 0 with P = Q = R = 0
    (unknowns airspeed, pitch, delta_e), inversion model."""
    options = AirframeOptions(neglect=INVERSION_NEGLECT)

    def residual(unknowns):
        airspeed, pitch, delta_e = unknowns
        x = np.array([airspeed, alpha, 0.0, 0.0, 0.0, 0.0, 0.0, pitch])
        rate = airframe_derivative(x, [0.0, delta_e, 0.0], AIR, vehicle, db, options)
        return [rate[0], rate[1], rate[4]]
    solution, info, status, message = optimize.fsolve(residual, [150.0, -10 * DEG, 0.0],
                                                      full_output=True, xtol=1e-13)
    assert status == 1, message
    airspeed, pitch, _ = solution
    return np.array([airspeed, alpha, 0.0, 0.0, 0.0, 0.0, 0.0, pitch])


def match_poles(eigenvalues, poles):
    """Largest distance from each pole to its nearest eigenvalue (greedy, one-to-one)."""
    remaining = list(eigenvalues)
    worst = 0.0
    for pole in poles:
        distances = [abs(e - pole) for e in remaining]
        k = int(np.argmin(distances))
        worst = max(worst, distances[k])
        remaining.pop(k)
    return worst, np.array(remaining)


def test_ideal_actuators_at_trim_give_the_pseudo_input_poles(vehicle, thesis_db):
    """Inversion = plant, ideal actuators: longitudinal = alpha pair (5.3-3) + two internal modes
    (speed / flight path with alpha held); lateral = exactly the beta and bank pairs."""
    x = trim_state(vehicle, thesis_db)
    result = lin.closed_loop_eigenvalues(x, AIR, None, vehicle=vehicle, db=thesis_db,
                                         plant_neglect=INVERSION_NEGLECT)
    ideal = np.roots([1.0, 2 * ZETA * OMEGA, OMEGA ** 2])
    for key in ("alpha", "beta", "bank"):
        assert np.allclose(np.sort_complex(result["ideal"][key]), np.sort_complex(ideal), atol=1e-12)
    lon, lat = result["longitudinal"][0], result["lateral"][0]
    assert lon.size == 4 and lat.size == 4
    worst, internal = match_poles(lon, ideal)
    assert worst < 1e-5 * OMEGA
    assert np.all(np.abs(internal) < 0.3 * OMEGA)           # the slow speed / flight-path modes
    worst, _ = match_poles(lat, np.r_[ideal, ideal])
    assert worst < 1e-3 * OMEGA                              # double pair: error ~ sqrt(noise)


def test_coupled_ideal_loop_is_exact_at_a_sideslipping_turn(vehicle, thesis_db):
    """No split, ideal actuators, inversion = plant, distinct axis frequencies 1.0 / 0.8 / 0.4 Hz:
    at the closed loop's equilibrium for (alpha, beta, bank) = (7, 3, 30) deg (a steady
    sideslipping helical glide) the eigenvalues are the three pairs (5.3-3) plus two internal
    modes. (Away from an equilibrium frozen-time eigenvalues depend on the coordinates, so no
    such identity holds there.)"""
    controller = AttitudeController({"pseudo_input": {"omega_hz": [1.0, 0.8, 0.4]}}, vehicle, thesis_db)
    options = AirframeOptions(neglect=INVERSION_NEGLECT)
    command = np.array([7.0, 3.0, 30.0]) * DEG

    def closed_loop(x):
        return airframe_derivative(x, controller.law(x, AIR, command)[0], AIR, vehicle, thesis_db, options)
    guess = np.array([150.0, 7 * DEG, 3 * DEG, 0.0, 0.05, 0.05, 30 * DEG, -10 * DEG])
    x, _, status, message = optimize.fsolve(closed_loop, guess, full_output=True, xtol=1e-13)
    assert status == 1 and np.max(np.abs(closed_loop(x))) < 1e-10, message
    result = lin.closed_loop_eigenvalues(x, AIR, controller, commands=[command],
                                         plant_neglect=INVERSION_NEGLECT, subsystems=("coupled",))
    ideal = np.concatenate([result["ideal"][axis] for axis in ("alpha", "beta", "bank")])
    worst, internal = match_poles(result["coupled"][0], ideal)
    assert worst < 1e-6 * OMEGA and internal.size == 2


def test_linearization_predicts_the_nonlinear_closed_loop(vehicle, thesis_db):
    """4 Hz servos, true plant: exp(A t) dz0 against the nonlinear closed loop from trim + dz0
    (alpha 7 deg: delta_e away from the |delta_e| kink of CD_de, alpha away from breakpoints)."""
    db = thesis_db
    x = trim_state(vehicle, db, alpha=7.0 * DEG)
    controller = AttitudeController(None, vehicle, db)
    servo = SurfaceConfig(frequency_hz=4.0, damping=ZETA)
    loop = lin.ClosedLoop(controller, AIR, servo)
    command = x[[1, 2, 6]]
    operating = loop.law(x, command, np.zeros(3))[0]
    for subsystem in (lin.LONGITUDINAL, lin.LATERAL):
        a, b, c, names = lin.linearize(loop, x, command, operating, subsystem)
        index = loop.indices(subsystem)
        z0 = loop.initial_state(x, operating)
        dz = np.zeros(index.size)
        dz[names.index("alpha" if subsystem is lin.LONGITUDINAL else "beta")] = 0.05 * DEG
        dz[names.index("q" if subsystem is lin.LONGITUDINAL else "roll")] = 0.075 * DEG

        def run(start, seconds=1.0, dt=0.01):
            z = start.copy()
            for _ in range(int(round(seconds / dt))):
                k1 = loop.rate(z, command, subsystem, operating)
                k2 = loop.rate(z + 0.5 * dt * k1, command, subsystem, operating)
                k3 = loop.rate(z + 0.5 * dt * k2, command, subsystem, operating)
                k4 = loop.rate(z + dt * k3, command, subsystem, operating)
                z = z + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            return z
        perturbed = z0.copy()
        perturbed[index] += dz
        nonlinear = (run(perturbed) - run(z0))[index]
        linear = linalg.expm(a * 1.0) @ dz
        # the error is quadratic in dz0 (nonlinearity): about 0.3 % of the response here
        assert np.max(np.abs(nonlinear - linear)) < 0.01 * np.max(np.abs(linear)), subsystem.name
        assert np.all(np.linalg.eigvals(a).real < 0.0), subsystem.name
        assert b.shape == (index.size, len(subsystem.axes)) and c.sum() == len(subsystem.axes)


def test_atf_poles_are_the_layered_transfer_of_law_and_servo(vehicle, thesis_db):
    """(5.3-6) per axis = chapter-4 ATF (4.3-6) of the same frequencies (one source: atf.py)."""
    controller = AttitudeController({"pseudo_input": {"omega_hz": [1.0, 0.8, 0.4]}}, vehicle, thesis_db)
    servo = SurfaceConfig(frequency_hz=4.0, damping=ZETA)
    poles = lin.atf_poles(controller.pseudo_input, servo)
    for axis, hz in (("alpha", 1.0), ("beta", 0.8), ("bank", 0.4)):
        expected = atf.chapter4_atf(2 * math.pi * hz, 2 * math.pi * 4.0, ZETA, ZETA)[1]
        assert np.allclose(np.poly(poles[axis]).real, expected / expected[0], rtol=1e-7)


def test_along_a_flight_shapes_and_json(vehicle, thesis_db):
    x = trim_state(vehicle, thesis_db)
    states = np.array([x, x + np.r_[0, 1 * DEG, 1 * DEG, 0, 0, 0, 10 * DEG, 0]])
    servo = SurfaceConfig(frequency_hz=4.0, damping=ZETA)
    result = lin.closed_loop_eigenvalues(states, [AIR, AIR], None, vehicle=vehicle, db=thesis_db,
                                         actuator=servo, times=[0.0, 1.0])
    assert result["longitudinal"].shape == (2, 6) and result["lateral"].shape == (2, 8)
    assert set(result["atf"]) == {"alpha", "beta", "bank"}
    text = json.dumps(lin.to_json(result))
    assert '"longitudinal"' in text and '"atf"' in text


def test_pid_adds_integrator_states(vehicle, thesis_db):
    x = trim_state(vehicle, thesis_db)
    result = lin.closed_loop_eigenvalues(x, AIR, {"pseudo_input": {"law": "pid"}}, vehicle=vehicle,
                                         db=thesis_db, plant_neglect=INVERSION_NEGLECT)
    ideal = np.roots([1.0, 2 * ZETA * OMEGA + 0.161 * OMEGA, OMEGA ** 2 + 2 * ZETA * OMEGA ** 2 * 0.161,
                      0.161 * OMEGA ** 3])          # (s^2 + 2 zeta w s + w^2)(s + 0.161 w) (D-49)
    assert result["longitudinal"].shape == (1, 5)
    worst, _ = match_poles(result["longitudinal"][0], ideal)
    assert worst < 1e-4 * OMEGA


def test_bad_input_and_missing_recording(vehicle, thesis_db):
    with pytest.raises(ValueError):
        lin.closed_loop_eigenvalues(np.zeros((2, 7)), AIR, None, vehicle=vehicle, db=thesis_db)
    with pytest.raises(ValueError):
        lin.closed_loop_eigenvalues(np.ones((2, 8)), [AIR], None, vehicle=vehicle, db=thesis_db)
    with pytest.raises(ValueError):
        lin.closed_loop_eigenvalues(np.ones((1, 8)), AIR, None, vehicle=vehicle, db=thesis_db,
                                    subsystems=("vertical",))
    with pytest.raises(FileNotFoundError, match="no recording"):
        lin.load_flight("/nonexistent/run")


def test_cli_runs_on_arrays_from_load_flight(vehicle, thesis_db, monkeypatch, tmp_path, capsys):
    """`analyze linearize RUN_DIR --json --plot DIR` with load_flight replaced by arrays (the
    reader of a real run folder is exercised by tests/test_return_flights.py)."""
    from wires_control.analysis import cli
    x = trim_state(vehicle, thesis_db)
    flight = lin.Flight(times=np.array([0.0, 0.5, 1.0]), states_x1=np.array([x, x, x]),
                        air=[AIR] * 3, commands=np.array([x[[1, 2, 6]]] * 3),
                        surfaces=np.zeros((3, 3)), controller_config={},
                        actuator=SurfaceConfig(frequency_hz=4.0, damping=ZETA))
    monkeypatch.setattr(lin, "load_flight", lambda run_dir: flight)
    assert cli.main(["linearize", "some_run", "--every-s", "1.0", "--json", "--plot", str(tmp_path)]) == 0
    output = json.loads(capsys.readouterr().out)
    assert output["t"] == [0.0, 1.0]
    assert len(output["lateral"]["re"]) == 2 and len(output["lateral"]["re"][0]) == 8
    assert (tmp_path / "linearize_longitudinal.png").is_file()
    assert (tmp_path / "linearize_lateral.png").is_file()
