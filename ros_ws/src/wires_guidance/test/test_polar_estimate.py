"""The polar estimate (issue 15): lift and drag per mass from the specific force, the filtered
ratio to the model's, and the prediction flying the scaled polar."""
import math

import numpy as np
import pytest

from wires_guidance.point_mass import AlphaSchedule, GlideState, PointMassModel
from wires_guidance.polar_estimate import SCALE_LIMITS, PolarEstimator, lift_drag_per_mass
from wires_plant.frames import dcm_body_to_wind

MODEL = PointMassModel()
TRUTH_SCALE = (0.95, 1.10)
TRUTH = MODEL.with_polar_scale(TRUTH_SCALE)


def specific_force_body(lift_m, drag_m, alpha, beta):
    """The body specific force of a lift and a drag per mass (no side force)."""
    return dcm_body_to_wind(alpha, beta).T @ np.array([-drag_m, 0.0, -lift_m])


def test_lift_and_drag_per_mass_from_the_specific_force():
    """Level flight at alpha 12 deg, beta 2 deg: L/m and D/m come back to rounding."""
    alpha, beta = math.radians(12.0), math.radians(2.0)
    lift, drag = lift_drag_per_mass(specific_force_body(9.5, 1.7, alpha, beta), alpha, beta)
    assert (lift, drag) == pytest.approx((9.5, 1.7), abs=1e-12)
    # body axes at alpha = beta = 0: drag along -x, lift along -z
    assert lift_drag_per_mass([-2.0, 0.0, -9.0], 0.0, 0.0) == pytest.approx((9.0, 2.0))


def test_estimate_converges_to_the_truths_scale_along_a_glide():
    """Samples of a truth flying the model's polar times (0.95, 1.10), over a descent through
    Mach and alpha: the filtered ratio is the truth's scale to 1e-9 (the ratio of the means
    of two proportional series)."""
    estimator = PolarEstimator(MODEL, time_constant_s=10.0, min_dynamic_pressure_pa=2000.0)
    for k, t in enumerate(np.arange(0.0, 60.0, 0.01)):
        altitude, airspeed = 15000.0 - 100.0 * t, 180.0 + 0.5 * t
        alpha = math.radians(20.0 if t < 30.0 else 12.0)
        lift, drag = TRUTH.lift_drag_per_mass(airspeed, alpha, altitude)
        scale = estimator.update(t, specific_force_body(lift, drag, alpha, 0.0), airspeed,
                                 alpha, 0.0, altitude, dynamic_pressure_pa=5000.0)
    assert scale == pytest.approx(TRUTH_SCALE, rel=1e-9)


def test_low_dynamic_pressure_skipped_bad_samples_rejected_and_the_estimate_kept():
    estimator = PolarEstimator(MODEL)
    alpha = math.radians(20.0)
    assert estimator.update(0.0, [0.0, 0.0, -5.0], 80.0, alpha, 0.0, 20000.0, 100.0) is None
    lift, drag = TRUTH.lift_drag_per_mass(150.0, alpha, 15000.0)
    force = specific_force_body(lift, drag, alpha, 0.0)
    kept = estimator.update(1.0, force, 150.0, alpha, 0.0, 15000.0, 3000.0)
    assert kept == pytest.approx(TRUTH_SCALE)
    with pytest.raises(ValueError, match="after"):
        estimator.update(1.0, force, 150.0, alpha, 0.0, 15000.0, 3000.0)
    with pytest.raises(ValueError, match="not finite"):
        estimator.update(2.0, [math.nan, 0.0, -9.0], 150.0, alpha, 0.0, 15000.0, 3000.0)
    assert estimator.scale == kept
    # a failed accelerometer reading 10 g of lift: the scale is held within SCALE_LIMITS
    estimator.update(3.0, [0.0, 0.0, -98.0], 150.0, alpha, 0.0, 15000.0, 3000.0)
    estimator.update(100.0, [0.0, 0.0, -98.0], 150.0, alpha, 0.0, 15000.0, 3000.0)
    assert estimator.scale[0] == SCALE_LIMITS[1]
    with pytest.raises(ValueError, match="time_constant_s"):
        PolarEstimator(MODEL, time_constant_s=0.0)


def test_scaled_polar_in_both_integrators_and_a_shorter_glide_with_more_drag():
    """with_polar_scale((1, 1)) is the model itself; the compiled GA path and the numpy path
    fly the scaled polar alike (to 1e-6 m), and 10 % more drag shortens the straight glide."""
    assert MODEL.with_polar_scale((1.0, 1.0)) is MODEL and MODEL.with_polar_scale(None) is MODEL
    with pytest.raises(ValueError, match="polar scale"):
        MODEL.with_polar_scale((0.0, 1.0))
    start = GlideState(0.0, 0.0, 15000.0, 200.0, math.radians(-5.0), 0.0)
    schedule = AlphaSchedule()

    def glide(model):
        numpy_path = model.predict(start, lambda t: np.zeros((np.shape(t)[0], 1)), schedule, 1.0)
        return float(numpy_path.landing_state[4, 0])

    nominal, draggy = glide(MODEL), glide(MODEL.with_polar_scale((1.0, 1.1)))
    assert draggy < nominal - 1000.0
    from wires_guidance.genetic import BankSeries
    series = BankSeries(math.radians(60.0), 0.002, 0.015, 3)
    compiled = TRUTH.predict_series(start, np.zeros((1, series.n_genes)), series, schedule, 1.0)
    assert float(compiled.landing_state[4, 0]) == pytest.approx(glide(TRUTH), abs=1e-6)


def test_against_the_command_once_steady():
    """With the commanded alpha the model is taken there, and only once the command has been
    steady for settle_time_s: a vehicle holding 19.5 deg for a 20 deg command gives the lift
    scale of L_truth(19.5) / L_model(20), and a moving command (the alpha switch) adds no
    sample until 5 s after it stops."""
    estimator = PolarEstimator(MODEL, time_constant_s=10.0, min_dynamic_pressure_pa=0.0,
                               settle_time_s=5.0)
    flown, commanded = math.radians(19.5), math.radians(20.0)
    lift, drag = TRUTH.lift_drag_per_mass(200.0, flown, 15000.0)
    force = specific_force_body(lift, drag, flown, 0.0)
    for t in np.arange(0.0, 4.99, 0.01):
        assert estimator.update(t, force, 200.0, flown, 0.0, 15000.0, 5000.0, commanded) is None
    for t in np.arange(5.0, 30.0, 0.01):
        scale = estimator.update(t, force, 200.0, flown, 0.0, 15000.0, 5000.0, commanded)
    model_lift, model_drag = MODEL.lift_drag_per_mass(200.0, commanded, 15000.0)
    assert scale == pytest.approx((lift / model_lift, drag / model_drag), rel=1e-12)
    assert scale[0] < TRUTH_SCALE[0]              # the untracked half degree costs lift
    held = estimator.scale
    for t in np.arange(30.01, 34.99, 0.01):       # the command moves, then settles for 5 s
        moving = commanded - math.radians(min(t - 30.0, 1.0))
        assert estimator.update(t, force, 200.0, flown, 0.0, 15000.0, 5000.0, moving) == held


def test_a_moved_polar_scale_re_plans_early():
    from wires_guidance.planner import GuidanceConfig, Planner
    planner = Planner(GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0, seed=11))
    planner.replan(GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, 0.0), 0.0)
    assert not planner.due(1.0, polar_scale=(1.02, 0.98))
    assert planner.due(1.0, polar_scale=(1.0, 1.04))
    assert not planner.due(1.0, polar_scale=None)


def test_against_the_alpha_flown_and_restarted_by_each_steady_command():
    """reference "measured": the vehicle holding 19.5 deg for a 20 deg command gives the
    truth's own scale (the model at 19.5 deg), to 1e-12; with restart, the estimate after the
    command moves to 12 deg is that of the new segment alone, though tau is 10 s: a polar
    whose error changes with the alpha band (here (0.9, 1.2) at 12 deg) is not carried over."""
    estimator = PolarEstimator(MODEL, time_constant_s=10.0, min_dynamic_pressure_pa=0.0,
                               settle_time_s=5.0, reference="measured", restart=True)
    flown, commanded = math.radians(19.5), math.radians(20.0)
    lift, drag = TRUTH.lift_drag_per_mass(200.0, flown, 15000.0)
    force = specific_force_body(lift, drag, flown, 0.0)
    for t in np.arange(0.0, 30.0, 0.01):
        scale = estimator.update(t, force, 200.0, flown, 0.0, 15000.0, 5000.0, commanded)
    assert scale == pytest.approx(TRUTH_SCALE, rel=1e-12)
    low, low_scale = math.radians(12.0), (0.9, 1.2)
    lift, drag = MODEL.with_polar_scale(low_scale).lift_drag_per_mass(150.0, low, 10000.0)
    force = specific_force_body(lift, drag, low, 0.0)
    for t in np.arange(30.01, 33.0, 0.01):         # the command moves to 12 deg, then holds
        moving = commanded - (commanded - low) * min((t - 30.0) / 2.0, 1.0)
        assert estimator.update(t, force, 150.0, low, 0.0, 10000.0, 5000.0, moving) == scale
    for t in np.arange(33.0, 38.5, 0.01):
        estimate = estimator.update(t, force, 150.0, low, 0.0, 10000.0, 5000.0, low)
    assert estimate == pytest.approx(low_scale, rel=1e-12)
    with pytest.raises(ValueError, match="reference"):
        PolarEstimator(MODEL, reference="flown")


def test_the_prior_is_flown_until_the_first_sample():
    """guidance.polar_estimate.prior: the first plan (at release, no sample yet) flies the prior
    scale, and the loop reports it; a bad prior fails the config, naming the field."""
    from wires_guidance.guidance_loop import GuidanceLoop
    from wires_guidance.planner import GuidanceConfig
    from wires_msgs.scenario import load_scenario
    scenario = load_scenario(None, ["guidance.polar_estimate.enabled=true",
                                    "guidance.polar_estimate.prior.lift=0.9",
                                    "guidance.polar_estimate.prior.drag=1.1"])
    loop = GuidanceLoop(scenario)
    assert loop.polar_scale == (0.9, 1.1)
    plan = loop.replan(0, GlideState(0.0, 0.0, 20000.0, 80.0, 0.0, -math.pi / 2))
    assert plan.polar_scale == (0.9, 1.1)
    with pytest.raises(ValueError, match="polar_prior"):
        GuidanceConfig(polar_prior=(0.9, 0.0))


def test_a_restarted_estimate_is_given_after_its_warm_up():
    """warm_up_s: after a restart the scale given stays the one before until the new band's
    samples span warm_up_s (at the first start: None, the caller's prior), then the new band's
    own scale; a negative warm-up is refused."""
    estimator = PolarEstimator(MODEL, time_constant_s=10.0, min_dynamic_pressure_pa=0.0,
                               settle_time_s=0.0, reference="measured", restart=True,
                               warm_up_s=1.0)
    high = math.radians(20.0)
    force = specific_force_body(*TRUTH.lift_drag_per_mass(200.0, high, 15000.0), high, 0.0)
    for t in np.arange(0.0, 0.995, 0.01):
        assert estimator.update(t, force, 200.0, high, 0.0, 15000.0, 5000.0, high) is None
    for t in np.arange(1.0, 10.0, 0.01):
        scale = estimator.update(t, force, 200.0, high, 0.0, 15000.0, 5000.0, high)
    assert scale == pytest.approx(TRUTH_SCALE, rel=1e-12)
    low, low_scale = math.radians(12.0), (0.9, 1.2)
    force = specific_force_body(*MODEL.with_polar_scale(low_scale).lift_drag_per_mass(
        150.0, low, 10000.0), low, 0.0)
    for t in np.arange(10.0, 10.995, 0.01):        # the new band's first second: the old scale
        assert estimator.update(t, force, 150.0, low, 0.0, 10000.0, 5000.0, low) == scale
    assert estimator.update(11.0, force, 150.0, low, 0.0, 10000.0, 5000.0, low) == pytest.approx(
        low_scale, rel=1e-12)
    with pytest.raises(ValueError, match="warm_up_s"):
        PolarEstimator(MODEL, warm_up_s=-1.0)

