"""Point-mass glide prediction (thesis C-1, corrected): analytic cases and step-size accuracy."""
import math

import numpy as np
import pytest

from wires_guidance.genetic import BankSeries
from wires_guidance.point_mass import (CHI, EAST, GAMMA, H, NORTH, V, AlphaSchedule, GlideState,
                                       PointMassModel, predict_trajectory)
from wires_plant.aero_database import AeroDatabase
from wires_plant.atmosphere import us1976
from wires_plant.vehicle import VehicleParameters
from wires_plant.wind import WindProfile

ALPHA = math.radians(12.0)
CONSTANT_ALPHA = AlphaSchedule(switch_altitude_m=90000.0, low_alpha_rad=ALPHA)


def level(times):
    times = np.asarray(times)
    return np.zeros(times.shape if times.ndim == 2 else (times.size, 1))


@pytest.fixture(scope="module")
def model():
    return PointMassModel(wind_ned=None)


def equilibrium_glide(altitude_m):
    """Airspeed and flight-path angle of the unaccelerated glide at ALPHA: tan(gamma) = -CD/CL,
    L = W cos(gamma) (steady form of (C-1-a, b))."""
    vehicle, db = VehicleParameters.load(), AeroDatabase.load()
    air = us1976(altitude_m)
    gamma, speed = 0.0, 100.0
    for _ in range(50):   # fixed point in Mach
        cl, cd = db.trimmed_lift_drag(ALPHA, speed / air.speed_of_sound_mps)
        gamma = -math.atan(cd / cl)
        speed = math.sqrt(2.0 * vehicle.mass_kg * 9.80665 * math.cos(gamma)
                          / (air.density_kgm3 * vehicle.wing_area_m2 * cl))
    return speed, gamma, cl / cd


def test_equilibrium_glide(model):
    """On the equilibrium glide (tan gamma = -CD/CL, L = W cos gamma) the corrected (C-1-a, b)
    give V_dot = gamma_dot = 0 exactly, and the glide covers L/D metres per metre of height (to
    1 %: the density rise along 200 m of descent slowly raises the lift)."""
    speed, gamma, lift_to_drag = equilibrium_glide(2000.0)
    start = GlideState(0.0, 0.0, 2000.0, speed, gamma, 0.0)
    y = start.vector()[:, None]
    rate = model.derivative(0.0, y, np.ones(1), np.zeros(1), model.lift_drag_source(CONSTANT_ALPHA))
    assert abs(rate[V, 0]) < 1e-9 and abs(rate[GAMMA, 0]) < 1e-11
    assert rate[H, 0] == pytest.approx(speed * math.sin(gamma), rel=1e-12)
    result = model.predict(start, level, CONSTANT_ALPHA, 0.5, terminal_altitude_m=1800.0)
    assert result.landed[0]
    assert result.landing_state[NORTH, 0] / 200.0 == pytest.approx(lift_to_drag, rel=1e-2)
    assert abs(result.landing_state[EAST, 0]) < 1e-6 and result.landing_state[CHI, 0] == 0.0


def test_energy_balance_of_a_turning_glide(model):
    """d(V^2/2 + g h)/dt = -D V / m (lift does no work): check the integrated energy loss."""
    speed, gamma, _ = equilibrium_glide(3000.0)
    start = GlideState(0.0, 0.0, 3000.0, speed, gamma, 0.0)

    def bank(times):
        return np.full((np.shape(times)[0], 1), math.radians(30.0))

    result = model.predict(start, bank, CONSTANT_ALPHA, 0.1, terminal_altitude_m=2000.0,
                           record=True)
    y = result.states[:, :, 0]
    energy = 0.5 * y[:, V] ** 2 + model.gravity * y[:, H]
    air = us1976(y[:, H])
    cl, cd = model.aero.trimmed_lift_drag(np.full(len(y), ALPHA), y[:, V] / air.speed_of_sound_mps)
    power = 0.5 * air.density_kgm3 * y[:, V] ** 3 * model.vehicle.wing_area_m2 * cd / model.vehicle.mass_kg
    loss = np.trapezoid(power, result.times)
    assert energy[0] - energy[-1] == pytest.approx(loss, rel=1e-4)
    # the heading turns right (positive bank) at the rate (C-1-c)
    rate = np.gradient(y[:, CHI], result.times)
    expected = (0.5 * air.density_kgm3 * y[:, V] * model.vehicle.wing_area_m2 * cl / model.vehicle.mass_kg
                * math.sin(math.radians(30.0)) / np.cos(y[:, GAMMA]))
    assert np.allclose(rate[1:-2], expected[1:-2], rtol=2e-3)


def test_steady_wind_drifts_the_landing_point():
    """Uniform wind (no shear): the landing point moves by wind x flight time, airspeed path unchanged."""
    calm = PointMassModel(wind_ned=None)
    windy = PointMassModel(wind_ned=WindProfile.constant(10.0, 270.0).wind_ned)   # blows east
    speed, gamma, _ = equilibrium_glide(2000.0)
    start = GlideState(0.0, 0.0, 2000.0, speed, gamma, 0.0)
    a = calm.predict(start, level, CONSTANT_ALPHA, 1.0, terminal_altitude_m=500.0)
    b = windy.predict(start, level, CONSTANT_ALPHA, 1.0, terminal_altitude_m=500.0)
    assert b.landing_time_s[0] == pytest.approx(a.landing_time_s[0], rel=1e-9)
    assert b.landing_state[EAST, 0] - a.landing_state[EAST, 0] == pytest.approx(
        10.0 * a.landing_time_s[0], rel=1e-6)
    assert b.landing_state[NORTH, 0] == pytest.approx(a.landing_state[NORTH, 0], rel=1e-9)


def test_wind_bias_adds_to_the_kinematics_only():
    """A constant wind bias b changes d/dt of the state by exactly (0, 0, 0, -b_d, b_n, b_e) in
    calm air (no shear term); zeros or None give the profile's model, prediction for prediction."""
    calm = PointMassModel(wind_ned=None)
    bias = (2.0, -3.0, 4.5)
    y = np.array([[150.0], [-0.1], [0.7], [9000.0], [100.0], [-200.0]])
    source = calm.lift_drag_source(CONSTANT_ALPHA)
    plain = calm.derivative(0.0, y, np.cos([0.3]), np.sin([0.3]), source)
    biased = calm.with_wind_bias(bias).derivative(0.0, y, np.cos([0.3]), np.sin([0.3]), source)
    assert np.array_equal((biased - plain)[:, 0], [0.0, 0.0, 0.0, -4.5, 2.0, -3.0])
    assert calm.with_wind_bias((0.0, 0.0, 0.0)).wind_bias_ned is None
    assert calm.wind_bias_ned is None                       # the copy leaves the model alone
    speed, gamma, _ = equilibrium_glide(2000.0)
    start = GlideState(0.0, 0.0, 2000.0, speed, gamma, 0.0)
    a = calm.predict(start, level, CONSTANT_ALPHA, 1.0, terminal_altitude_m=500.0)
    b = calm.with_wind_bias((0.0, 10.0, 0.0)).predict(start, level, CONSTANT_ALPHA, 1.0,
                                                      terminal_altitude_m=500.0)
    assert b.landing_time_s[0] == pytest.approx(a.landing_time_s[0], rel=1e-12)
    assert b.landing_state[EAST, 0] - a.landing_state[EAST, 0] == pytest.approx(
        10.0 * a.landing_time_s[0], rel=1e-9)
    sink = calm.with_wind_bias((0.0, 0.0, 3.0)).predict(start, level, CONSTANT_ALPHA, 1.0,
                                                        terminal_altitude_m=500.0)
    # a 3 m/s downdraft on a ~15 m/s sink: the glide ends about 3/(15 + 3) sooner
    assert sink.landing_time_s[0] / a.landing_time_s[0] == pytest.approx(
        -speed * math.sin(gamma) / (3.0 - speed * math.sin(gamma)), rel=0.02)


def test_steady_wind_of_the_table_is_the_profile():
    """steady_wind_ned (what a measured wind is compared with) is the prediction's table: the
    profile where it is linear over the smoothing width, zero in calm air."""
    profile = WindProfile.preset("moderate", from_deg=270.0)
    model = PointMassModel(wind_ned=profile.wind_ned)
    np.testing.assert_allclose(model.steady_wind_ned(7550.0), profile.wind_ned(7550.0), atol=0.05)
    assert np.array_equal(PointMassModel(wind_ned=None).steady_wind_ned(7550.0), np.zeros(3))


def test_coarse_step_lands_within_50_m_of_fine_step():
    """The GA's prediction step (6 s) against a 0.1 s reference, for random bank series from the
    default start (20 km, 80 m/s, west), moderate wind with shear and the alpha switch at 12 km."""
    model = PointMassModel(wind_ned=WindProfile.preset("moderate", from_deg=270.0).wind_ned)
    series = BankSeries(math.radians(60.0), 0.002, 0.05)
    lower, upper = series.bounds()
    genes = lower + np.random.default_rng(7).random((40, lower.size)) * (upper - lower)
    start = GlideState(0.0, 0.0, 20000.0, 80.0, 0.0, -0.5 * math.pi, math.radians(10.0))

    def run(step):   # the GA's compiled path (equal to the numpy one: test below)
        return model.predict_series(start, genes, series, AlphaSchedule(), step, bank_lag_s=0.4)

    fine, coarse = run(0.1), run(6.0)
    assert fine.landed.all() and coarse.landed.all()
    miss = np.hypot(coarse.landing_state[NORTH] - fine.landing_state[NORTH],
                    coarse.landing_state[EAST] - fine.landing_state[EAST])
    assert miss.max() < 50.0
    assert np.max(np.abs(coarse.landing_state[CHI] - fine.landing_state[CHI])) < math.radians(0.5)


def test_population_members_are_independent(model):
    """Vectorised integration: an individual's result does not depend on the others."""
    series = BankSeries(math.radians(60.0), 0.002, 0.05)
    lower, upper = series.bounds()
    genes = lower + np.random.default_rng(3).random((5, lower.size)) * (upper - lower)
    start = GlideState(0.0, 0.0, 15000.0, 150.0, -0.1, 0.0)
    together = model.predict(start, lambda t: series.bank(genes, t), AlphaSchedule(), 6.0,
                             population=5, bank_lag_s=0.4)
    alone = model.predict(start, lambda t: series.bank(genes[3:4], t), AlphaSchedule(), 6.0,
                          bank_lag_s=0.4)
    assert np.allclose(together.landing_state[:, 3], alone.landing_state[:, 0], rtol=1e-12, atol=1e-9)


def test_predict_trajectory_follows_a_given_history(model):
    """The time-history interface (for the 6-DOF comparison) equals the schedule path when fed
    the same alpha and bank."""
    start = GlideState(0.0, 0.0, 5000.0, 120.0, -0.1, 0.3)
    times = np.array([0.0, 1000.0])
    result = predict_trajectory(model, start, times, np.full(2, ALPHA), np.full(2, 0.2), step_s=1.0)
    reference = model.predict(start, lambda t: np.full((np.shape(t)[0], 1), 0.2), CONSTANT_ALPHA, 1.0,
                              record=True)
    assert result.landed[0]
    # the schedule path interpolates the trimmed polar tabulated on the Mach breakpoints, the
    # history path evaluates it directly: the trim ratio -Cm/Cm_de is not linear in Mach
    assert np.allclose(result.landing_state[:, 0], reference.landing_state[:, 0], rtol=1e-5)
    assert result.states.shape[1:] == (6, 1)


def test_invalid_inputs_raise(model):
    with pytest.raises(ValueError, match="airspeed_mps"):
        GlideState(0.0, 0.0, 1000.0, -5.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="flight_path_angle_rad"):
        GlideState(0.0, 0.0, 1000.0, 50.0, 2.0, 0.0)
    start = GlideState(0.0, 0.0, 1000.0, 50.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="step_s"):
        model.predict(start, level, CONSTANT_ALPHA, 0.0)
    with pytest.raises(ValueError, match="terminal_altitude_m"):
        model.predict(start, level, CONSTANT_ALPHA, 1.0, terminal_altitude_m=2000.0)
    with pytest.raises(ValueError, match="bank_of_time"):
        model.predict(start, level, CONSTANT_ALPHA, 1.0, population=3)


def test_state_from_ground_velocity():
    state = GlideState.from_ground_velocity(1.0, 2.0, 3000.0, [100.0, 10.0, 10.0], [0.0, 10.0, 0.0])
    assert state.airspeed_mps == pytest.approx(math.hypot(100.0, 10.0))
    assert state.flight_path_angle_rad == pytest.approx(-math.atan2(10.0, 100.0))
    assert state.heading_rad == pytest.approx(0.0)


@pytest.mark.parametrize("wind, max_time_s, bias", [("moderate", 3000.0, None), (None, 3000.0, None),
                                                    ("moderate", 200.0, None),
                                                    ("moderate", 3000.0, (2.0, -3.0, 5.0))])
def test_compiled_kernel_equals_numpy_reference(wind, max_time_s, bias):
    """predict_series (numba kernel) against the numpy integrator on the same tables: random bank
    series from 20 km (alpha switch at 12 km inside a step, bank transient, wind with shear, or
    calm air, or stopped by the time limit, or a wind bias with a 5 m/s downdraft): landing
    state, time and path to 1e-9 relative."""
    profile = WindProfile.preset("moderate", from_deg=270.0).wind_ned if wind else None
    model = PointMassModel(wind_ned=profile).with_wind_bias(bias)
    series = BankSeries(math.radians(60.0), 0.002, 0.05)
    lower, upper = series.bounds()
    genes = lower + np.random.default_rng(21).random((12, lower.size)) * (upper - lower)
    start = GlideState(100.0, -50.0, 20000.0, 85.0, -0.02, -0.5 * math.pi, math.radians(-15.0))
    args = dict(terminal_altitude_m=500.0, max_time_s=max_time_s, bank_lag_s=0.4, record=True)
    reference = model.predict(start, lambda t: series.bank(genes, t), AlphaSchedule(), 6.0,
                              population=len(genes), **args)
    compiled = model.predict_series(start, genes, series, AlphaSchedule(), 6.0, **args)
    assert np.array_equal(compiled.landed, reference.landed) and compiled.valid.all()
    assert compiled.landed.all() == (max_time_s > 1000.0)
    scale = np.abs(reference.landing_state).max(axis=1, keepdims=True) + 1.0
    assert np.allclose(compiled.landing_state / scale, reference.landing_state / scale, rtol=0.0, atol=1e-9)
    assert np.allclose(compiled.landing_time_s, reference.landing_time_s, rtol=1e-9, atol=0.0)
    assert np.allclose(compiled.path_length_m, reference.path_length_m, rtol=1e-9, atol=0.0)
    assert compiled.states.shape == reference.states.shape
    assert np.allclose(compiled.times, reference.times, rtol=1e-12)
    assert np.allclose(compiled.states / scale[None], reference.states / scale[None], rtol=0.0, atol=1e-9)


def test_the_alpha_schedule_of_one_altitude_is_the_array_path_s_value():
    schedule = AlphaSchedule()
    for altitude in (0.0, schedule.switch_altitude_m - 1e-9, schedule.switch_altitude_m, 3.0e4):
        value = schedule.alpha(altitude)
        assert isinstance(value, float)
        assert value == float(schedule.alpha(np.array(altitude))) == \
            schedule.alpha(np.array([altitude]))[0]
    assert schedule.alpha(0.0) == schedule.low_alpha_rad
    assert schedule.alpha(3.0e4) == schedule.high_alpha_rad
