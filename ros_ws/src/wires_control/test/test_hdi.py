"""Three-axis HDI attitude law (thesis 5.2): Lie derivatives, exact inversion, closed loop, guards."""
import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg

from wires_plant.aero_database import COEFFICIENT_NAMES, AeroDatabase
from wires_plant.airframe import AirPoint, AirframeOptions, airframe_derivative
from wires_plant.surfaces import mix, unmix
from wires_plant.vehicle import VehicleParameters
from wires_control.hdi import (AttitudeController, AttitudeControllerConfig, limit_surfaces,
                               relative_degree_two_terms, solve_guarded)
from wires_control.servo import ServoBank

DEG = math.pi / 180.0
AIR = AirPoint(density=0.736, speed_of_sound=320.5, gravity=9.806)   # about 5 km
ZETA = 1.0 / math.sqrt(2.0)
# asymmetric states [Vc, alpha, beta, P, Q, R, Phi, Theta] (no table breakpoint nearby)
STATES = [
    np.array([150.0, 5.0 * DEG, 3.0 * DEG, 0.2, 0.05, -0.1, 30.0 * DEG, -10.0 * DEG]),
    np.array([95.0, 13.0 * DEG, -5.0 * DEG, -0.3, -0.1, 0.15, -45.0 * DEG, 20.0 * DEG]),
    np.array([240.0, 3.0 * DEG, 1.0 * DEG, 0.05, 0.02, 0.03, 10.0 * DEG, 5.0 * DEG]),
]


INVERSION_NEGLECT = frozenset({"CL_de", "CD_de", "CL_q"})    # as the controller's default


@pytest.fixture(scope="module")
def db():
    return AeroDatabase.load()


@pytest.fixture(scope="module")
def thesis_db(db):
    """The shipped database without the surfaces' side force (Cy_da = Cy_dr = 0): the thesis's
    model, whose output rates do not depend on the surfaces at all (5.2-6)."""
    values = db.values.copy()
    for name in ("Cy_da", "Cy_dr"):
        values[COEFFICIENT_NAMES.index(name)] = 0.0
    return AeroDatabase(db.alpha_rad, db.mach, values)


@pytest.fixture(scope="module")
def vehicle():
    """The shipped vehicle with an Ixz so that the product-of-inertia terms are exercised."""
    base = VehicleParameters.load()
    inertia = np.array(base.inertia_kgm2)
    inertia[0, 2] = inertia[2, 0] = -200.0          # Ixz = +200 kg m^2 ([[Ixx, 0, -Ixz], ...])
    return dataclasses.replace(base, inertia_kgm2=inertia)


def model(vehicle, db, neglect=INVERSION_NEGLECT, air=AIR):
    options = AirframeOptions(neglect=frozenset(neglect))
    return lambda x, u: airframe_derivative(x, u, air, vehicle, db, options)


def closed_form_decoupling(x, vehicle, db, air=AIR):
    """L_G L_f h of (5.2-12) with the Jacobian entries (5.2-13-24/25/26/34/36/74/75/76) and G of
    (5.2-2-j), i.e. (5.2-14) with its printed sign errors corrected: Gamma_11, Gamma_13 carry
    -tan(beta); Gamma_21, Gamma_23 are (sin a + k Cy_p cos b) I_l + (-cos a + k Cy_r cos b) I_n
    (the print swaps Cy_p/Cy_r and the sign); Gamma_31..33 have no leading minus; the third
    entry is Gamma_33."""
    v, alpha, beta, _, _, _, phi, theta = x
    c = db.coefficients(alpha, v / air.speed_of_sound)
    ixx, iyy, izz = np.diag(vehicle.inertia_kgm2)
    ixz = -vehicle.inertia_kgm2[0, 2]
    det = ixx * izz - ixz ** 2
    b, cbar, s, m = vehicle.span_m, vehicle.mean_chord_m, vehicle.wing_area_m2, vehicle.mass_kg
    k = air.density * s * b / (4.0 * m)
    roll = {"a": c.Cl_da * izz + c.Cn_da * ixz, "r": c.Cl_dr * izz + c.Cn_dr * ixz}
    yaw = {"a": c.Cl_da * ixz + c.Cn_da * ixx, "r": c.Cl_dr * ixz + c.Cn_dr * ixx}
    sa, ca, tb, cb = math.sin(alpha), math.cos(alpha), math.tan(beta), math.cos(beta)
    kinematic = math.tan(theta)
    gamma = np.zeros((3, 3))
    for col, name in ((0, "a"), (2, "r")):
        gamma[0, col] = -b * tb / det * (ca * roll[name] + sa * yaw[name])
        gamma[1, col] = b / det * ((sa + k * c.Cy_p * cb) * roll[name]
                                   + (-ca + k * c.Cy_r * cb) * yaw[name])
        gamma[2, col] = b / det * (roll[name] + yaw[name] * math.cos(phi) * kinematic)
    gamma[0, 1] = cbar * c.Cm_de / iyy
    gamma[2, 1] = cbar * c.Cm_de * math.sin(phi) * kinematic / iyy
    return 0.5 * air.density * s * v ** 2 * gamma


def output_rate_jacobian(f, x, steps):
    """d(y_dot)/dx column by column (independent of the directional differences of hdi)."""
    jac = np.empty((3, 8))
    for i in range(8):
        e = np.zeros(8)
        e[i] = steps[i]
        jac[:, i] = (f(x + e, np.zeros(3))[[1, 2, 6]] - f(x - e, np.zeros(3))[[1, 2, 6]]) / (2 * steps[i])
    return jac


STEPS = np.array([1e-3, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6])


@pytest.mark.parametrize("x", STATES)
def test_decoupling_matrix_matches_closed_forms(x, vehicle, thesis_db):
    db = thesis_db
    terms = relative_degree_two_terms(model(vehicle, db), x, 3, neglect_feedthrough=False)
    expected = closed_form_decoupling(x, vehicle, db)
    assert np.max(np.abs(terms.feedthrough)) == 0.0                  # L_G h = 0 (5.2-6)
    assert terms.decoupling[1, 1] == pytest.approx(0.0, abs=1e-9)    # Gamma_22 = 0 (5.2-14-22)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(terms.decoupling - expected)) < 1e-9 * scale


@pytest.mark.parametrize("x", STATES)
def test_drift_matches_jacobian_times_f(x, vehicle, db):
    """L_f^2 h = J(L_f h) f (5.2-17, 5.2-18) against a column-wise Jacobian."""
    f = model(vehicle, db)
    terms = relative_degree_two_terms(f, x, 3)
    expected = output_rate_jacobian(f, x, STEPS) @ f(x, np.zeros(3))
    assert np.allclose(terms.drift, expected, rtol=1e-8, atol=1e-10)
    assert np.allclose(terms.y_dot, f(x, np.zeros(3))[[1, 2, 6]], rtol=0, atol=0)


def test_feedthrough_of_the_rudder_side_force_is_reported_and_dropped(vehicle, db, thesis_db):
    """The shipped database has Cy_dr != 0, so beta_dot depends on delta_r directly; the inversion
    drops it (5.2-6): its Lie derivatives then equal those of the model without Cy_da, Cy_dr up to
    the surfaces' side force in V_dot (through sin(beta))."""
    x = STATES[0]
    terms = relative_degree_two_terms(model(vehicle, db), x, 3)
    reference = relative_degree_two_terms(model(vehicle, thesis_db), x, 3)
    b_dot_per_dr = terms.feedthrough[1, 2]
    c = db.coefficients(x[1], x[0] / AIR.speed_of_sound)
    qs_over_mv = 0.5 * AIR.density * x[0] * vehicle.wing_area_m2 / vehicle.mass_kg
    assert b_dot_per_dr == pytest.approx(qs_over_mv * c.Cy_dr * math.cos(x[2]), rel=1e-9)
    assert np.array_equal(terms.drift, reference.drift)
    assert np.allclose(terms.decoupling, reference.decoupling, rtol=0, atol=1e-3)


@pytest.mark.parametrize("x", STATES)
def test_exact_inversion_gives_y_ddot_equal_v(x, vehicle, thesis_db):
    db = thesis_db
    """Inversion model = plant, ideal actuators: y_ddot = v (5.3-1) with the law (5.2-16)."""
    controller = AttitudeController({"max_condition_number": 1e12}, vehicle, db)
    command = np.array([x[1] + 2 * DEG, x[2] - 1 * DEG, x[6] + 10 * DEG])
    y2, _, v, _, fallback = controller.law(x, AIR, command)
    f = model(vehicle, db)
    y_ddot = output_rate_jacobian(f, x, STEPS) @ f(x, y2)
    assert not fallback
    assert np.max(np.abs(y_ddot - v)) < 1e-8 * max(1.0, np.max(np.abs(v)))


def ideal_transition(omega, zeta, dt):
    """State transition over dt of y_ddot = -omega^2 (y - y_com) - 2 zeta omega y_dot (5.3-1, 5.3-3)
    for the state (y - y_com, y_dot)."""
    return linalg.expm(np.array([[0.0, 1.0], [-omega ** 2, -2.0 * zeta * omega]]) * dt)


def rk4(f, x, dt):
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_time(f, x, dt):
    """RK4 of x_dot = f(x, s), s = fraction of the step."""
    k1 = f(x, 0.0)
    k2 = f(x + 0.5 * dt * k1, 0.5)
    k3 = f(x + 0.5 * dt * k2, 0.5)
    k4 = f(x + dt * k3, 1.0)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


INITIAL = np.array([150.0, 5.0 * DEG, 0.0, 0.0, 0.0, 0.0, 0.0, -10.0 * DEG])
STEP = np.array([3.0 * DEG, 1.0 * DEG, 20.0 * DEG])          # alpha, beta, bank steps


def test_continuous_closed_loop_follows_ideal_second_order(vehicle, thesis_db):
    db = thesis_db
    """Law evaluated inside every RK4 stage, inversion = plant, ideal actuators: alpha, beta and
    bank follow omega^2/(s^2 + 2 zeta omega s + omega^2) (5.3-3) exactly (integration error)."""
    controller = AttitudeController(None, vehicle, db)
    f = model(vehicle, db)
    command = INITIAL[[1, 2, 6]] + STEP

    def closed_loop(x):
        return f(x, controller.law(x, AIR, command)[0])
    transition = ideal_transition(2 * math.pi, ZETA, 0.01)
    ideal = np.vstack([INITIAL[[1, 2, 6]] - command, f(INITIAL, np.zeros(3))[[1, 2, 6]]])
    x, dt, worst = INITIAL.copy(), 0.01, 0.0
    for _ in range(200):
        x = rk4(closed_loop, x, dt)
        ideal = transition @ ideal
        worst = max(worst, np.max(np.abs(x[[1, 2, 6]] - command - ideal[0])))
    assert worst < 1e-7          # rad, over 2 s


def simulate_steps(controller, vehicle, db, seconds=5.0, dt=0.01):
    """100 Hz loop, zero-order hold, 4 Hz second-order servos (ServoBank), true plant (CL_de, CD_de,
    CL_q included) from INITIAL under the INITIAL + STEP command; returns the final state and servo."""
    plant = model(vehicle, db, neglect=())
    servos = ServoBank.default()
    command = INITIAL[[1, 2, 6]] + STEP
    x = INITIAL.copy()
    servos.reset(position=limit_surfaces(controller.law(x, AIR, INITIAL[[1, 2, 6]])[0], 20 * DEG)[0])
    for _ in range(int(round(seconds / dt))):
        surfaces_cmd, _ = controller.compute(x, AIR, command, dt)
        position = servos.state.position
        new_position, _ = servos.step(dt, surfaces_cmd)
        # the surface moves linearly over the step, as the lockstep plant extrapolates it
        x = rk4_time(lambda state, s: plant(state, np.asarray(
            unmix(position + s * (new_position - position)))), x, dt)
    return x, command


def test_pd_loop_with_servos_holds_steps_with_the_predicted_offset(vehicle, db):
    """PD: the steps are held; the steady alpha error is the one the neglected CL_de, CL_q leave:
    v = 0 with the true alpha_dot = 0 gives e = -(K_D / K_P) alpha_dot_model (5.2-19)."""
    controller = AttitudeController(None, vehicle, db)
    x, command = simulate_steps(controller, vehicle, db)
    error = x[[1, 2, 6]] - command
    alpha_dot_model = model(vehicle, db)(x, np.zeros(3))[1]
    predicted = -(2.0 * ZETA / (2.0 * math.pi)) * alpha_dot_model
    assert abs(error[0]) < 0.2 * DEG and abs(error[1]) < 0.02 * DEG and abs(error[2]) < 0.01 * DEG
    assert error[0] == pytest.approx(predicted, rel=0.15)


def test_pid_loop_with_servos_removes_the_offset(vehicle, db):
    controller = AttitudeController({"pseudo_input": {"law": "pid"}}, vehicle, db)
    x, command = simulate_steps(controller, vehicle, db)
    assert np.all(np.abs(x[[1, 2, 6]] - command) < 0.03 * DEG)


def test_condition_guard_near_singularity(vehicle, db):
    """Rudder made a copy of the aileron (Cl_dr = Cl_da, Cn_dr = Cn_da, Cy_dr = Cy_da): the
    decoupling matrix is singular; the law falls back to damped least squares, stays finite."""
    values = db.values.copy()
    for suffix in ("Cl", "Cn", "Cy"):
        values[COEFFICIENT_NAMES.index(f"{suffix}_dr")] = values[COEFFICIENT_NAMES.index(f"{suffix}_da")] * (1 + 1e-9)
    singular_db = AeroDatabase(db.alpha_rad, db.mach, values)
    controller = AttitudeController(None, vehicle, singular_db)
    x = STATES[0]
    surfaces, diag = controller.compute(x, AIR, x[[1, 2, 6]] + STEP, 0.01)
    assert diag["fallback_used"] and diag["condition_number"] > 1e8
    assert np.all(np.isfinite(surfaces)) and np.all(np.abs(surfaces) <= 20 * DEG + 1e-15)
    normal = AttitudeController(None, vehicle, db).compute(x, AIR, x[[1, 2, 6]], 0.01)[1]
    assert not normal["fallback_used"] and normal["condition_number"] < 1e4


@pytest.mark.parametrize("x", STATES + [np.array([120.0, 40.0 * DEG, 2.0 * DEG, 0.1, 0.0, 0.0,
                                                   5.0 * DEG, 30.0 * DEG])])
def test_compiled_inversion_terms_equal_the_generic_differences(x, vehicle, db):
    """AttitudeController.inversion_terms (compiled kernel) = relative_degree_two_terms on
    airframe_derivative (same evaluations and central differences) to 1e-9 relative; the table
    clamps of its 12 model evaluations are counted like those of the Python path."""
    controller = AttitudeController(None, vehicle, db)
    before = dict(db.clamp_counts)
    compiled = controller.inversion_terms(x, AIR)
    middle = dict(db.clamp_counts)
    reference = relative_degree_two_terms(model(vehicle, db), x, 3)
    for name in ("y", "y_dot", "drift", "decoupling", "feedthrough", "state_rate", "input_matrix"):
        got, want = getattr(compiled, name), getattr(reference, name)
        assert np.max(np.abs(got - want)) <= 1e-9 * max(np.max(np.abs(want)), 1e-12), name
    for key in before:
        assert middle[key] - before[key] == db.clamp_counts[key] - middle[key]
    if x[1] > 30 * DEG:
        assert middle["alpha_high"] - before["alpha_high"] == 12


def test_solve_guarded_damps_only_the_weak_direction():
    rotation = np.linalg.qr(np.random.default_rng(7).normal(size=(3, 3)))[0]
    matrix = rotation @ np.diag([2.0, 1.0, 1e-7]) @ rotation.T
    rhs = rotation @ np.array([1.0, 1.0, 1.0])
    x, condition, fallback = solve_guarded(matrix, rhs, 1e4)
    assert fallback and condition == pytest.approx(2e7)
    components = rotation.T @ x
    assert components[0] == pytest.approx(0.5, rel=1e-7)       # strong directions kept
    assert components[1] == pytest.approx(1.0, rel=1e-7)
    assert abs(components[2]) < 1e-3 * 1e7                      # the weak one damped (exact: 1e7)
    exact, _, used = solve_guarded(matrix, rhs, 1e9)
    assert not used and np.allclose(matrix @ exact, rhs)


def test_limits_pitch_priority_and_flags():
    limit = 20 * DEG
    surfaces, raw, saturated = limit_surfaces([10 * DEG, 15 * DEG, -30 * DEG], limit)
    assert np.allclose(raw, np.array([5, 25, -30]) * DEG)
    assert list(saturated) == [False, True, True]
    delta_a, delta_e, delta_r = unmix(surfaces)
    assert delta_e == pytest.approx(15 * DEG)                  # pitch kept
    assert delta_a == pytest.approx(5 * DEG)                   # roll gets the remaining travel
    assert delta_r == pytest.approx(-limit)
    surfaces, _, saturated = limit_surfaces([0.0, 40 * DEG, 0.0], limit)
    assert np.allclose(surfaces, [limit, limit, 0.0]) and list(saturated) == [True, True, False]


def test_roll_reserve_keeps_roll_from_a_saturated_pitch():
    """roll_reserve: where an elevon would pass its stop, up to the reserve of the roll command
    is kept and the pitch gets the rest. Pitch at the stop (-25 deg asked) and 8 deg of roll:
    a 5 deg reserve keeps 5 deg of roll and -15 deg of pitch; 2 deg of roll cost the pitch only
    those 2 deg; pitch 18 deg and roll 8 deg (an elevon at 26 deg): pitch priority gives
    (2, 18), a 2.5 deg reserve (2.5, 17.5); no elevon passes the limit; commands within the
    travel are not touched; reserve 0 is pitch priority."""
    limit, reserve = 20 * DEG, 5 * DEG
    surfaces, _, _ = limit_surfaces([8 * DEG, -25 * DEG, 0.0], limit, reserve)
    delta_a, delta_e, _ = unmix(surfaces)
    assert (delta_a, delta_e) == pytest.approx((5 * DEG, -15 * DEG), abs=1e-15)
    assert np.all(np.abs(surfaces) <= limit)
    delta_a, delta_e, _ = unmix(limit_surfaces([2 * DEG, -25 * DEG, 0.0], limit, reserve)[0])
    assert (delta_a, delta_e) == pytest.approx((2 * DEG, -18 * DEG), abs=1e-15)
    for roll_reserve, expected in ((0.0, (2 * DEG, 18 * DEG)), (2.5 * DEG, (2.5 * DEG, 17.5 * DEG))):
        delta_a, delta_e, _ = unmix(limit_surfaces([8 * DEG, 18 * DEG, 0.0], limit, roll_reserve)[0])
        assert (delta_a, delta_e) == pytest.approx(expected, abs=1e-15)
    within = [3 * DEG, 10 * DEG, 4 * DEG]
    assert np.allclose(limit_surfaces(within, limit, reserve)[0], mix(*within), rtol=0.0, atol=1e-15)
    with pytest.raises(ValueError, match="roll_reserve_deg"):
        AttitudeControllerConfig.from_mapping({"roll_reserve_deg": 20.0})


def test_controller_limits_and_reports_saturation(vehicle, db):
    controller = AttitudeController(None, vehicle, db)
    x = STATES[0]
    surfaces, diag = controller.compute(x, AIR, x[[1, 2, 6]] + np.array([20, 10, 90]) * DEG, 0.01)
    assert np.all(np.abs(surfaces) <= 20 * DEG + 1e-15)
    assert np.any(diag["saturated"])
    assert np.array_equal(diag["saturated"], np.abs(diag["surface_command_raw"]) > 20 * DEG)


def test_pid_integrator_is_bounded_under_saturation(vehicle, db):
    controller = AttitudeController({"pseudo_input": {"law": "pid"}}, vehicle, db)
    x = STATES[0]
    for _ in range(300):
        controller.compute(x, AIR, x[[1, 2, 6]] + np.array([20, 10, 90]) * DEG, 0.01)
    assert np.all(np.abs(controller.pseudo_input.integral) <= 5 * DEG + 1e-12)
    controller.reset()
    assert np.all(controller.pseudo_input.integral == 0.0)


@pytest.mark.parametrize("x1, command, dt", [
    (np.r_[STATES[0][:7]], STATES[0][[1, 2, 6]], 0.01),
    (np.r_[np.nan, STATES[0][1:]], STATES[0][[1, 2, 6]], 0.01),
    (np.r_[-5.0, STATES[0][1:]], STATES[0][[1, 2, 6]], 0.01),
    (STATES[0], [0.1, 0.0], 0.01),
    (STATES[0], STATES[0][[1, 2, 6]], 0.0),
])
def test_bad_input_raises(x1, command, dt, vehicle, db):
    with pytest.raises(ValueError):
        AttitudeController(None, vehicle, db).compute(x1, AIR, command, dt)


def test_bad_air_raises(vehicle, db):
    with pytest.raises(ValueError, match="air"):
        AttitudeController(None, vehicle, db).compute(STATES[0], AirPoint(0.7, 0.0, 9.8),
                                                      STATES[0][[1, 2, 6]], 0.01)


def test_bad_config_raises(vehicle, db):
    for bad in ({"surface_limit_deg": 0.0}, {"max_condition_number": 0.5},
                {"pseudo_input": {"law": "lqr"}}, {"gains": 1}, {"pseudo_input": {"omega": 1}},
                {"pseudo_input": {"omega_hz": [1.0, -1.0, 1.0]}}):
        with pytest.raises(ValueError):
            AttitudeControllerConfig.from_mapping(bad)


def test_chapter4_single_input_law_is_the_special_case():
    """One output (alpha), one input (delta_e) on the chapter-4 model: L_f^2 h = J_2. f and
    L_g L_f h = J_23 g13 = g13 with the model's own analytic Jacobian (4.3-24/25)."""
    from wires_plant.longitudinal import LongitudinalModel
    chapter4 = LongitudinalModel()
    x = np.array([161.0, 5.0 * DEG, 0.02, -16.0 * DEG])
    terms = relative_degree_two_terms(lambda s, u: chapter4.derivative(s, u[0]), x, 1,
                                      output_indices=(1,), state_scale=np.array([100.0, 1, 1, 1]))
    jacobian = chapter4.jacobian(x)
    assert terms.feedthrough[0, 0] == 0.0
    assert terms.drift[0] == pytest.approx(jacobian[1] @ chapter4.drift(x), rel=1e-6)
    assert terms.decoupling[0, 0] == pytest.approx(jacobian[1, 2] * chapter4.control_gain(x), rel=1e-8)


@pytest.mark.parametrize("law", ["pd", "pid"])
def test_precomputed_inversion_terms_give_the_same_step(vehicle, db, law):
    """compute(..., terms=inversion_terms(x1, air)) (the controller node computes the terms
    before the command arrives) is the same step, to the last bit, PID integrator included."""
    fresh, prepared = (AttitudeController({"pseudo_input": {"law": law}}, vehicle, db)
                       for _ in range(2))
    command = np.array([7.0 * DEG, 0.5 * DEG, 20.0 * DEG])
    for x in STATES:
        expected, _ = fresh.compute(x, AIR, command, 0.01)
        actual, _ = prepared.compute(x, AIR, command, 0.01,
                                     terms=prepared.inversion_terms(x, AIR))
        np.testing.assert_array_equal(actual, expected)
    if law == "pid":
        np.testing.assert_array_equal(prepared.pseudo_input.integral, fresh.pseudo_input.integral)
