"""6-DOF plant physics: trim hold, phugoid, energy, torque-free rotation, wind, surfaces."""
import math

import numpy as np
import pytest

from wires_plant.aero_database import COEFFICIENT_NAMES, AeroDatabase
from wires_plant.airframe import AirPoint, airframe_derivative
from wires_plant.atmosphere import Atmosphere, us1976
from wires_plant.frames import quat_to_dcm
from wires_plant.sixdof import InitialCondition, SixDofPlant
from wires_plant.surfaces import mix
from wires_plant.trim import sixdof_trim
from wires_plant.vehicle import VehicleParameters

G = 9.80665
HOLD = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@pytest.fixture(scope="module")
def vehicle():
    return VehicleParameters.load()


@pytest.fixture(scope="module")
def db():
    return AeroDatabase.load()


def constant_atmosphere(height_m):
    """US76 at 5000 m everywhere (isolates the dynamics from the density gradient)."""
    return us1976(5000.0)


def trimmed_plant(vehicle, db, alpha_deg=5.0, **kwargs):
    trim = sixdof_trim(math.radians(alpha_deg), 5000.0, vehicle, db)
    initial = InitialCondition(0.6, -2.0, 5000.0, trim.airspeed_mps, trim.alpha_rad, 0.0, 0.0,
                               trim.pitch_rad, 0.3)
    return trim, SixDofPlant(vehicle, db, initial, **kwargs), (mix(0.0, trim.elevator_rad, 0.0), (0.0, 0.0, 0.0))


def run(plant, surfaces, seconds, dt=0.01):
    for _ in range(int(round(seconds / dt))):
        plant.step(dt, surfaces)
    return plant.outputs()


def test_trimmed_glide_holds_at_constant_density(vehicle, db):
    trim, plant, surfaces = trimmed_plant(vehicle, db, atmosphere=constant_atmosphere)
    assert np.abs(plant.state_derivative(surfaces[0])[5:8]).max() < 1e-9    # balanced (u, v, w)
    out = run(plant, surfaces, 10.0)
    assert out.airspeed == pytest.approx(trim.airspeed_mps, rel=1e-9)
    assert out.alpha == pytest.approx(trim.alpha_rad, abs=1e-10)
    assert out.euler[1] == pytest.approx(trim.pitch_rad, abs=1e-10)
    assert np.abs(out.rates_body).max() < 1e-10 and abs(out.beta) < 1e-12 and abs(out.euler[0]) < 1e-12


def test_trimmed_glide_in_us76_drifts_only_by_the_density_gradient(vehicle, db):
    # descending ~650 m in 10 s raises the density ~6 %: slow phugoid-like drift, no lateral motion
    trim, plant, surfaces = trimmed_plant(vehicle, db)
    out = run(plant, surfaces, 10.0)
    assert abs(out.airspeed / trim.airspeed_mps - 1.0) < 0.02
    assert abs(math.degrees(out.alpha - trim.alpha_rad)) < 0.05
    assert abs(math.degrees(out.euler[1] - trim.pitch_rad)) < 1.5
    assert abs(out.beta) < 1e-12 and abs(out.euler[0]) < 1e-12 and abs(out.rates_body[0]) < 1e-12


@pytest.mark.parametrize("alpha_deg", [5.0, 10.0, 12.0])
def test_phugoid_period_against_lanchester(vehicle, db, alpha_deg):
    """Linearised (V, alpha, Q, Theta) model at the trim: undamped phugoid period vs
    pi sqrt(2) V / g within 4 % (L/D is only 2.5..3.2 here; the damped period is longer by
    1/sqrt(1 - zeta^2))."""
    trim = sixdof_trim(math.radians(alpha_deg), 5000.0, vehicle, db)
    atm = us1976(5000.0)
    air = AirPoint(atm.density_kgm3, atm.speed_of_sound_mps, G)
    x0, u0, idx = trim.x1(), trim.controls_ade(), [0, 1, 4, 7]
    jac = np.zeros((4, 4))
    for col, i in enumerate(idx):
        h = 1e-6 * max(1.0, abs(x0[i]))
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        jac[:, col] = (airframe_derivative(xp, u0, air, vehicle, db)[idx]
                       - airframe_derivative(xm, u0, air, vehicle, db)[idx]) / (2.0 * h)
    eigenvalues = np.linalg.eigvals(jac)
    phugoid = eigenvalues[np.argmin(np.abs(eigenvalues))]
    assert phugoid.imag != 0.0 and phugoid.real < 0.0
    period = 2.0 * math.pi / abs(phugoid)
    assert period == pytest.approx(math.pi * math.sqrt(2.0) * trim.airspeed_mps / G, rel=0.04)


def drag_only_database(cd):
    values = np.zeros((len(COEFFICIENT_NAMES), 2, 2))
    values[COEFFICIENT_NAMES.index("CD")] = cd
    return AeroDatabase(np.radians([-90.0, 90.0]), [0.0, 5.0], values, name="drag_only")


def energy(plant, out):
    return plant.vehicle.mass_kg * (0.5 * out.velocity_ned @ out.velocity_ned + G * out.height_m)


def test_energy_change_equals_drag_work(vehicle):
    initial = InitialCondition(0.6, -2.0, 8000.0, 150.0, 0.2, 0.1, 0.3, 0.2, 1.0, (0.3, -0.2, 0.1))
    plant = SixDofPlant(vehicle, drag_only_database(0.3), initial)
    dt, n = 0.01, 1000
    start = plant.outputs()
    power = [start.aero_force_body @ start.velocity_body]
    for _ in range(n):
        plant.step(dt, HOLD)
        out = plant.outputs()
        power.append(out.aero_force_body @ out.velocity_body)
    power = np.array(power)
    work = dt / 3.0 * (power[0] + power[-1] + 4.0 * power[1:-1:2].sum() + 2.0 * power[2:-1:2].sum())
    assert work < 0.0
    assert energy(plant, out) - energy(plant, start) == pytest.approx(work, rel=1e-7)


def test_torque_free_vacuum_motion(vehicle):
    """No aerodynamics: parabola under constant gravity, angular momentum constant in NED
    (full inertia tensor with Ixz), quaternion norm 1 within 1e-12 at every step."""
    inertia = np.array(vehicle.inertia_kgm2)
    inertia[0, 2] = inertia[2, 0] = -60.0
    tilted = VehicleParameters(vehicle.mass_kg, inertia, vehicle.wing_area_m2, vehicle.span_m,
                               vehicle.mean_chord_m, vehicle.body_length_m)
    vacuum = AeroDatabase(np.radians([-90.0, 90.0]), [0.0, 5.0], np.zeros((len(COEFFICIENT_NAMES), 2, 2)))
    initial = InitialCondition(0.6, -2.0, 10000.0, 200.0, 0.1, 0.05, 0.2, 0.1, 0.5, (1.5, 0.4, -0.3))
    plant = SixDofPlant(tilted, vacuum, initial)
    start = plant.outputs()
    momentum0 = quat_to_dcm(start.quaternion_wxyz) @ inertia @ start.rates_body
    for _ in range(500):
        plant.step(0.01, HOLD)
        assert abs(np.linalg.norm(plant.state[8:12]) - 1.0) < 1e-12
    out = plant.outputs()
    np.testing.assert_allclose(out.velocity_ned, start.velocity_ned + [0.0, 0.0, G * 5.0], atol=1e-8)
    np.testing.assert_allclose(out.position_ned, start.position_ned + start.velocity_ned * 5.0
                               + [0.0, 0.0, 0.5 * G * 25.0], atol=1e-6)
    np.testing.assert_allclose(quat_to_dcm(out.quaternion_wxyz) @ inertia @ out.rates_body, momentum0,
                               rtol=1e-8, atol=1e-8 * np.linalg.norm(momentum0))
    np.testing.assert_allclose(out.specific_force_body, 0.0, atol=1e-15)


def test_constant_wind_shifts_position_only(vehicle, db):
    wind = np.array([12.0, -7.0, 0.0])
    _, calm, surfaces = trimmed_plant(vehicle, db, alpha_deg=8.0)
    _, windy, _ = trimmed_plant(vehicle, db, alpha_deg=8.0, wind_ned=lambda t, position: wind)
    a, b = run(calm, surfaces, 3.0), run(windy, surfaces, 3.0)
    for name in ("airspeed", "alpha", "beta", "mach", "dynamic_pressure", "height_m"):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-10, abs=1e-12)
    np.testing.assert_allclose(b.position_ned - a.position_ned, wind * 3.0, atol=1e-7)
    np.testing.assert_allclose(b.wind_ned, wind)


def test_surfaces_ramp_inside_the_step_and_limits(vehicle, db):
    _, plant, _ = trimmed_plant(vehicle, db, surface_limits_rad=([-0.5] * 3, [0.05] * 3))
    plant.step(0.01, ((0.01, 0.02, 0.0), (1.0, 1.0, -2.0)))
    np.testing.assert_allclose(plant.outputs().surfaces, [0.02, 0.03, -0.02])
    plant.step(0.01, ((0.04, 0.0, 0.0), (10.0, 0.0, 0.0)))
    assert plant.outputs().surfaces[0] == pytest.approx(0.05)       # clipped at the upper limit


def test_outputs_and_bad_inputs(vehicle, db):
    trim, plant, surfaces = trimmed_plant(vehicle, db)
    out = plant.outputs()
    assert out.airspeed == pytest.approx(trim.airspeed_mps) and out.flight_path_angle == pytest.approx(trim.flight_path_rad)
    assert out.load_factor_body[2] == pytest.approx(out.specific_force_body[2] / G)
    assert out.altitude == pytest.approx(5000.0) and not out.atmosphere_clamped
    with pytest.raises(ValueError, match="surface_state"):
        plant.step(0.01, ((0.0, 0.0), (0.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="dt"):
        plant.step(0.0, surfaces)
    with pytest.raises(ValueError, match="airspeed_mps"):
        InitialCondition(0.6, -2.0, 5000.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="substeps"):
        SixDofPlant(vehicle, db, InitialCondition(0.6, -2.0, 5000.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0), substeps=0)
    assert isinstance(constant_atmosphere(1.0), Atmosphere)
    with pytest.raises(ValueError, match="surface_state"):
        plant.advance(0.01, ((0.0, math.nan, 0.0), (0.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="state must be 15 values"):
        plant.state = np.zeros(13)
    held = plant.state
    plant.state = held.tolist()               # a float copy: the compiled entries' type
    assert plant.state is not held and plant.state.dtype == float
    assert np.array_equal(plant.state, held)


def test_compiled_derivative_counts_clamps_and_is_defined_at_zero_airspeed(vehicle, db):
    """Each derivative evaluation of the compiled model (4 per RK4 step, 1 for outputs) counts
    its table clamps; a wind equal to the ground velocity (zero airspeed) gives no aerodynamic
    force or moment, alpha = beta = 0 and finite outputs (the dropped sphere starts so)."""
    initial = InitialCondition(0.6, -2.0, 5000.0, 150.0, math.radians(40.0), 0.0, 0.0, 0.5, 0.0)
    plant = SixDofPlant(vehicle, db, initial, substeps=1)
    before = db.clamp_counts["alpha_high"]
    plant.step(0.01, HOLD)
    plant.outputs()
    assert db.clamp_counts["alpha_high"] - before == 5
    velocity = quat_to_dcm(plant.state[8:12]) @ plant.state[5:8]
    plant.wind_ned = lambda t, position: velocity
    out = plant.outputs()
    assert out.airspeed < 1e-9 and out.alpha == 0.0 and out.beta == 0.0 and out.mach == 0.0
    assert not out.aero_force_body.any() and not out.aero_moment_body.any()
    gravity_body = quat_to_dcm(plant.state[8:12]).T @ np.array([0.0, 0.0, G])
    np.testing.assert_allclose(plant.state_derivative()[5:8],
                               gravity_body - np.cross(plant.state[12:15], plant.state[5:8]),
                               atol=1e-12)            # (A-39-a) without aerodynamic force
    plant.step(0.01, HOLD)
    assert np.all(np.isfinite(plant.state))
