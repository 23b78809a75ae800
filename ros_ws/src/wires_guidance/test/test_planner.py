"""GA planner (appendix C) and command filter: reachable and unreachable targets, determinism,
warm start, re-plan schedule, configuration validation, exact first-order filter."""
import dataclasses
import math

import numba
import numpy as np
import pytest

from wires_guidance.command_filter import CommandFilter
from wires_guidance.genetic import fitness_terms, fitness_value
from wires_guidance.kernels import kernel_threads
from wires_guidance.configure import default_guidance_config
from wires_guidance.planner import GuidanceConfig, Planner
from wires_guidance.point_mass import CHI, EAST, GAMMA, H, NORTH, V, GlideState

# 8 km, 140 m/s, northbound: a ~200 s glide (fast tests). Target 14 km north, 3 km east, landing
# eastbound. Thesis weights 1, 1, 1000 with P_azi in deg^2 (genetic.fitness_terms).
START = GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, 0.0)
CONFIG = GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0,
                        target_heading_rad=math.radians(90.0), seed=11)


@pytest.fixture(scope="module")
def reachable_plan():
    planner = Planner(CONFIG)
    return planner, planner.replan(START, 100.0)


def test_reachable_target_is_hit(reachable_plan):
    """Thesis settings (50 x 200): miss < 200 m and heading error < 5 deg, confirmed by a
    fine-step prediction of the planned commands."""
    planner, plan = reachable_plan
    assert plan.reachable and plan.heading_met and plan.status == "ok", plan.message
    assert plan.predicted_miss_m < 200.0
    assert abs(plan.heading_error_rad) < math.radians(5.0)
    fine = planner.predict(START, plan.genes, step_s=0.25)
    miss = math.hypot(fine.landing_state[NORTH, 0] - CONFIG.target_north_m,
                      fine.landing_state[EAST, 0] - CONFIG.target_east_m)
    assert miss < 200.0
    assert plan.terms["range"] == pytest.approx(plan.predicted_miss_m)


def test_plan_commands_and_path(reachable_plan):
    _, plan = reachable_plan
    alpha, bank = plan.command(100.0, altitude_m=8000.0)
    assert alpha == pytest.approx(math.radians(12.0))
    assert alpha == pytest.approx(plan.command(100.0, altitude_m=13000.0)[0] - math.radians(8.0))
    assert abs(bank) <= CONFIG.bank_limit_rad
    assert bank == pytest.approx(plan.bank_series.bank(plan.genes[None], [0.0])[0, 0])
    times, positions = plan.predicted_path
    assert times[0] == 100.0 and positions.shape == (times.size, 3)
    assert positions[0, 2] == pytest.approx(-8000.0)
    assert positions[-1, 2] == pytest.approx(-CONFIG.terminal_altitude_m)
    assert times[-1] == pytest.approx(plan.landing_time_s)
    with pytest.raises(ValueError, match="plan start"):
        plan.command(50.0)


def test_target_out_of_reach_gives_best_effort_and_diagnostic():
    config = dataclasses.replace(CONFIG, target_north_m=200000.0, target_east_m=0.0,
                                 generations=30)
    planner = Planner(config)
    plan = planner.replan(START, 0.0)
    assert not plan.reachable and plan.status == "out_of_reach"
    assert "out of reach" in plan.message and "best effort" in plan.message
    assert plan.landed and plan.predicted_miss_m > 150000.0
    # best effort: the target lies dead ahead, so the plan glides most of the way a wings-level
    # glide (the longest straight one) goes; it trades some range for the target heading term
    wings_level = planner.predict(START, np.zeros((1, len(plan.genes))))
    assert plan.north_m[-1] > 0.8 * wings_level.landing_state[NORTH, 0]     # measured 0.90


def test_same_seed_same_plan_and_warm_start():
    config = dataclasses.replace(CONFIG, generations=15, population=20)
    first, second = Planner(config), Planner(config)
    a, b = first.replan(START, 0.0), second.replan(START, 0.0)
    assert np.array_equal(a.genes, b.genes) and a.fitness == b.fitness
    assert np.array_equal(a.best_history, b.best_history) and np.array_equal(a.north_m, b.north_m)
    other = Planner(dataclasses.replace(config, seed=12)).replan(START, 0.0)
    assert not np.array_equal(other.genes, a.genes)
    assert first.due(19.9) is False and first.due(20.0) is True
    # warm start: the previous plan, shifted to the new start, is in the initial population,
    # so the new plan is at least as good as continuing the old one
    later = GlideState(*(float(v) for v in (a.north_m[3], a.east_m[3], a.altitude_m[3])),
                       airspeed_mps=140.0, flight_path_angle_rad=-0.1, heading_rad=a.heading_rad[3])
    t = float(a.times_s[3])
    lower, upper = first.series.bounds()
    continued = first.predict(later, np.clip(first.series.shift(a.genes, t), lower, upper))
    plan = first.replan(later, t)
    old_value = fitness_value(fitness_terms(continued, later, config.target, 0.0), config.weights,
                              continued)[0]
    assert plan.fitness <= old_value + 1e-9
    assert plan.start_time_s == t
    assert len(plan.best_history) == config.generations + 1
    short = Planner(dataclasses.replace(config, warm_start_generations=3))
    short.replan(START, 0.0)
    assert len(short.replan(later, t).best_history) == 4
    limited = Planner(dataclasses.replace(config, generations=200, fitness_limit=20.0))
    plan = limited.replan(START, 0.0)
    assert plan.fitness <= 20.0 and plan.predicted_miss_m < 20.0
    assert len(plan.best_history) < 201 and plan.best_history[-2] > 20.0


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one numba thread on this machine")
def test_the_plan_is_the_same_on_one_or_two_threads():
    """Each individual's glide writes only its own column: the thread count changes the wall
    time, never the plan; the planning thread's count is restored afterwards."""
    config = dataclasses.replace(CONFIG, generations=15, population=20)
    before = numba.get_num_threads()
    one = Planner(dataclasses.replace(config, kernel_threads=1)).replan(START, 0.0)
    two = Planner(dataclasses.replace(config, kernel_threads=2)).replan(START, 0.0)
    assert np.array_equal(one.genes, two.genes) and one.fitness == two.fitness
    assert np.array_equal(one.best_history, two.best_history)
    assert numba.get_num_threads() == before
    with kernel_threads(1):
        assert numba.get_num_threads() == 1
    with kernel_threads(1000):                  # capped at numba's pool
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    assert numba.get_num_threads() == before


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="mutation_rate"):
        GuidanceConfig(mutation_rate=1.5)
    with pytest.raises(ValueError, match="population"):
        GuidanceConfig(population=1)
    with pytest.raises(ValueError, match="prediction_step_s"):
        GuidanceConfig(prediction_step_s=0.0)
    with pytest.raises(ValueError, match="omega_min_radps"):
        GuidanceConfig(omega_min_radps=0.1, omega_max_radps=0.05)
    with pytest.raises(ValueError, match="unknown guidance field"):
        GuidanceConfig.from_mapping({"populaton": 50})
    with pytest.raises(ValueError, match="kernel_threads"):
        GuidanceConfig(kernel_threads=0)
    with pytest.raises(ValueError, match="azimuth_in_degrees"):
        GuidanceConfig(azimuth_in_degrees="yes")
    default = default_guidance_config()
    assert default.azimuth_in_degrees is True
    assert (default.population, default.generations, default.mutation_rate) == (50, 200, 0.3)
    assert default.target_heading_rad == pytest.approx(math.radians(90.0))
    assert (default.weight_range, default.weight_distance, default.weight_azimuth) == (1.0, 1.0, 1000.0)


def test_command_filter_step_response_is_exact():
    tau, dt = 0.4, 0.01
    filt = CommandFilter(tau, initial=[0.0, 0.0])
    command = np.array([math.radians(12.0), math.radians(-30.0)])
    outputs = np.array([filt.update(command, dt) for _ in range(200)])
    t = dt * np.arange(1, 201)
    expected = command[None, :] * (1.0 - np.exp(-t / tau))[:, None]
    assert np.allclose(outputs, expected, rtol=0.0, atol=1e-14)
    # a varying step length stays exact
    other = CommandFilter(tau, initial=[0.0])
    other.update([1.0], 0.3)
    assert other.update([1.0], 0.1)[0] == pytest.approx(1.0 - math.exp(-0.4 / tau), abs=1e-15)
    assert CommandFilter(0.0, initial=[5.0]).update([1.0], dt)[0] == 1.0
    with pytest.raises(ValueError, match="time_constant_s"):
        CommandFilter(-1.0)
    with pytest.raises(ValueError, match="dt"):
        filt.update(command, 0.0)


def test_command_filter_rate_limit_bounds_each_step():
    """rate_limit: a 30 deg bank step through the 0.4 s filter moves 10 deg/s at most, so it
    takes 3 s (the first-order response alone is at 90 % in 0.9 s); the alpha channel (inf)
    is the unlimited filter's to rounding, and the output settles on the command; a limit of
    another length than the command is refused."""
    tau, dt, rate = 0.4, 0.01, math.radians(10.0)
    limited = CommandFilter(tau, initial=[0.0, 0.0], rate_limit=[math.inf, rate])
    free = CommandFilter(tau, initial=[0.0, 0.0])
    command = [math.radians(12.0), math.radians(30.0)]
    outputs = np.array([limited.update(command, dt) for _ in range(800)])
    expected = np.array([free.update(command, dt) for _ in range(800)])
    assert np.allclose(outputs[:, 0], expected[:, 0], rtol=0.0, atol=1e-15)
    assert np.max(np.abs(np.diff(outputs[:, 1]))) <= rate * dt * (1.0 + 1e-12)
    assert outputs[298, 1] < math.radians(30.0) - 1e-3 and outputs[-1, 1] == pytest.approx(
        math.radians(30.0), abs=1e-6)
    with pytest.raises(ValueError, match="rate_limit"):
        CommandFilter(tau, rate_limit=[0.0])
    with pytest.raises(ValueError, match="rate_limit"):
        CommandFilter(tau, initial=[0.0, 0.0], rate_limit=[rate]).update(command, dt)


def test_early_re_plans_wait_for_the_minimum_interval():
    """replan_min_interval_s: a moved polar scale re-plans early only once that long has passed
    since the last plan; the periodic re-plan (every 20 s) is not held back by a longer one."""
    state = GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, 0.0)
    planner = Planner(GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0, seed=11,
                                     replan_min_interval_s=2.0))
    planner.replan(state, 0.0)
    moved = (1.0, 1.04)
    assert not planner.due(1.99, polar_scale=moved)
    assert planner.due(2.0, polar_scale=moved)
    assert not planner.due(2.0, polar_scale=(1.0, 1.0))
    slow = Planner(GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0, seed=11,
                                  replan_min_interval_s=30.0))
    slow.replan(state, 0.0)
    assert not slow.due(19.99, polar_scale=moved) and slow.due(20.0)


def test_benchmark_reports_every_replan():
    from wires_guidance.bench import run_benchmark
    config = dataclasses.replace(default_guidance_config(), population=6, generations=2)
    result = run_benchmark(n_replans=3, config=config)
    times = result["replan_each_s"]
    assert len(times) == len(result["predicted_miss_m"]) == len(result["altitude_m"]) == 3
    assert result["replan_s"]["min"] <= result["replan_s"]["median"] <= result["replan_s"]["max"]
    assert result["altitude_m"][0] == 20000.0 and np.all(np.diff(result["altitude_m"]) < 0.0)
    assert result["settings"]["generations"] == 2
    assert len(result["heading_error_deg"]) == 3 and result["warm_up_s"] >= 0.0


def test_node_fallback_reaches_where_the_fourier_series_cannot():
    """Released eastbound at 8 km, target 10 km behind it, landing westbound: the GA's series
    (C-2-b) cannot bank at the limit and roll out, so its plan misses by kilometres; the node
    fallback (reach.heading_program) finds a program on target, flown as a NodeProgram; from
    the state it predicts 24 s on, its refinement stays on target, and so does the GA."""
    start = GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, math.radians(90.0))
    config = GuidanceConfig(target_north_m=2000.0, target_east_m=-10000.0,
                            target_heading_rad=math.radians(-90.0), seed=11)
    thesis = Planner(config).replan(start, 0.0)
    assert thesis.status == "out_of_reach" and thesis.predicted_miss_m > 1000.0
    planner = Planner(dataclasses.replace(config, node_fallback=True))
    plan = planner.replan(start, 0.0)
    assert plan.node_fallback and plan.status == "ok", plan.message
    assert plan.predicted_miss_m < 500.0 and abs(plan.heading_error_rad) < math.radians(2.5)
    fine = planner.model.predict(start, plan.bank_series.bank_of_time(plan.genes[None]),
                                 planner.schedule, 0.5, bank_lag_s=config.bank_lag_s)
    assert math.hypot(fine.landing_state[NORTH, 0] - 2000.0,
                      fine.landing_state[EAST, 0] + 10000.0) < 500.0
    path = planner.model.predict(start, plan.bank_series.bank_of_time(plan.genes[None]),
                                 planner.schedule, config.prediction_step_s,
                                 bank_lag_s=config.bank_lag_s, record=True)
    y = path.states[4, :, 0]                                     # 24 s on
    later = GlideState(y[NORTH], y[EAST], y[H], y[V], y[GAMMA], y[CHI], plan.bank(path.times[4]))
    refined = planner._node_plan(later, path.times[4], planner.model)   # from the flown program
    assert refined.status == "ok", refined.message
    again = planner.replan(later, path.times[4])      # the turn flown, the GA's series reaches
    assert again.status == "ok" and not again.node_fallback, again.message


def test_node_fallback_nearest_flies_the_nearer_program_out_of_reach():
    """The same release with the target 13 km behind: out of reach for both; the GA's plan
    misses by 2.6 km, the node program by 1.6 km on the heading, and fallback_nearest flies the
    node program (flagged out of reach all the same), without it the GA's plan."""
    start = GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, math.radians(90.0))
    config = GuidanceConfig(target_north_m=2000.0, target_east_m=-13000.0,
                            target_heading_rad=math.radians(-90.0), seed=11, node_fallback=True)
    kept = Planner(config).replan(start, 0.0)
    assert kept.status == "out_of_reach" and not kept.node_fallback
    nearest = Planner(dataclasses.replace(config, fallback_nearest=True)).replan(start, 0.0)
    assert nearest.node_fallback and nearest.status == "out_of_reach", nearest.message
    assert nearest.predicted_miss_m < kept.predicted_miss_m - 0.2 * config.reach_tolerance_m
    assert nearest.heading_met


def test_ground_heading_reference_aims_off_the_crab_angle():
    """heading_reference ground: with a 5 m/s wind from the south at the ground and an
    eastbound target, the plans aim the air-relative heading south of east by asin(5 / V_h),
    V_h the low alpha's glide speed (L = m g), so that the ground course is east; calm air or a
    wind along the course leave the target as it is."""
    from wires_guidance.planner import landing_target
    from wires_guidance.point_mass import PointMassModel
    config = GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0,
                            target_heading_rad=math.radians(90.0), heading_reference="ground")
    south = PointMassModel(wind_ned=lambda h: (5.0, 0.0, 0.0), wind_smoothing_m=0.0)
    planner = Planner(config, model=south)
    target = landing_target(planner.config, south)
    lift = south.lift_drag_per_mass
    speed = 90.0
    for _ in range(3):
        speed *= math.sqrt(south.gravity / lift(speed, planner.schedule.low_alpha_rad, 0.0)[0])
    assert target.heading_rad == pytest.approx(math.radians(90.0) + math.asin(5.0 / speed))
    east, north = math.sin(target.heading_rad) * speed, math.cos(target.heading_rad) * speed + 5.0
    assert math.atan2(east, north) == pytest.approx(math.radians(90.0), abs=1e-12)
    along = PointMassModel(wind_ned=lambda h: (0.0, 5.0, 0.0))
    assert landing_target(planner.config, along).heading_rad == pytest.approx(math.radians(90.0))
    air = Planner(dataclasses.replace(config, heading_reference="air"), model=south)
    assert landing_target(air.config, south) == air.config.target
