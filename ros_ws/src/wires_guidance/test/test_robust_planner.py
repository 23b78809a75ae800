"""The planner's robust options (issue 15): the wind bias in the prediction, the energy reserve
(held, released late, spent when it cannot be kept on target), the best-reach plan of a target out of reach, the early
re-plan on a moved bias and the one after it once the estimate has settled."""
import dataclasses
import math

import numpy as np
import pytest

from wires_guidance.planner import RESERVE_TOLERANCE, GuidanceConfig, Planner
from wires_guidance.point_mass import EAST, H, NORTH, GlideState

# the 8 km northbound glide of test_planner.py: target 14 km north, 3 km east, landing eastbound
START = GlideState(0.0, 0.0, 8000.0, 140.0, -0.1, 0.0)
CONFIG = GuidanceConfig(target_north_m=14000.0, target_east_m=3000.0,
                        target_heading_rad=math.radians(90.0), seed=11)
RESERVE = dataclasses.replace(CONFIG, target_north_m=12000.0, energy_reserve_m=400.0,
                              reserve_release_altitude_m=6000.0, reserve_spent_altitude_m=2000.0)


def test_reserve_is_held_then_released():
    planner = Planner(RESERVE)
    assert [planner.reserve_at(h) for h in (9000.0, 6000.0, 4000.0, 2000.0, 500.0)] == \
        pytest.approx([400.0, 400.0, 200.0, 0.0, 0.0])
    assert Planner(CONFIG).reserve_at(9000.0) == 0.0
    with pytest.raises(ValueError, match="reserve_spent_altitude_m"):
        dataclasses.replace(RESERVE, reserve_spent_altitude_m=7000.0)


def test_reserve_plan_arrives_high_over_the_target():
    """At 8 km the plan keeps the full 400 m: its predicted path ends 400 m above the target,
    on target; the same genes glided on to the ground fly on by about the reserve times the
    glide ratio (the energy still to burn)."""
    planner = Planner(RESERVE)
    plan = planner.replan(START, 0.0)
    assert plan.reserve_m == 400.0 and plan.status == "ok", plan.message
    assert plan.altitude_m[-1] == pytest.approx(400.0)
    assert plan.predicted_miss_m <= RESERVE_TOLERANCE * RESERVE.reach_tolerance_m
    ground = planner.predict(START, plan.genes, step_s=1.0)
    overflight = math.hypot(ground.landing_state[NORTH, 0] - plan.north_m[-1],
                            ground.landing_state[EAST, 0] - plan.east_m[-1])
    assert 400.0 * 2.0 < overflight < 400.0 * 8.0          # 400 m at a glide ratio of 2..8


def test_reserve_is_halved_then_spent_when_it_cannot_be_kept():
    """A 3 m/s downdraft from the start: the 8 km glide arrives on target with half of a 400 m
    reserve (not the whole), and with none of a 2.5 km one; the plans reach (predicted)."""
    sink = (0.0, 0.0, 3.0)
    half = Planner(RESERVE).replan(START, 0.0, wind_bias_ned=sink)
    assert half.reserve_m == 200.0 and half.status == "ok", half.message
    assert half.altitude_m[-1] == pytest.approx(200.0)
    plan = Planner(dataclasses.replace(RESERVE, energy_reserve_m=2500.0)).replan(
        START, 0.0, wind_bias_ned=sink)
    assert plan.reserve_m == 0.0 and plan.reachable, plan.message
    assert plan.wind_bias_ned.tolist() == [0.0, 0.0, 3.0]


def test_downdraft_bias_shortens_the_predicted_glide():
    planner = Planner(CONFIG)
    genes = planner.replan(START, 0.0).genes
    calm = planner.model.predict_series(START, genes, planner.series, planner.schedule, 6.0)
    sink = planner.model.with_wind_bias((0.0, 0.0, 5.0)).predict_series(
        START, genes, planner.series, planner.schedule, 6.0)
    sink_rate = START.altitude_m / calm.landing_time_s[0]          # mean calm sink, ~42 m/s
    assert sink.landing_time_s[0] == pytest.approx(
        calm.landing_time_s[0] * sink_rate / (sink_rate + 5.0), rel=0.02)
    assert sink.landing_state[H, 0] == calm.landing_state[H, 0] == 0.0


def test_best_reach_flies_the_smallest_miss_of_a_target_out_of_reach():
    """A target 60 km away: the thesis's fitness trades miss for heading; the best-reach re-plan
    (no heading term) lands nearer, and is flown only with best_reach."""
    far = dataclasses.replace(CONFIG, target_north_m=60000.0, target_east_m=0.0)
    nominal = Planner(far).replan(START, 0.0)
    best = Planner(dataclasses.replace(far, best_reach=True)).replan(START, 0.0)
    assert not nominal.reachable and not nominal.best_reach
    assert best.best_reach and best.status == "out_of_reach" and "best reach" in best.message
    assert best.predicted_miss_m < nominal.predicted_miss_m - 100.0
    # the straight glide north is the longest: the best reach is within 2 % of its miss
    straight = Planner(far).predict(START, np.zeros((1, 8)))
    assert best.predicted_miss_m == pytest.approx(60000.0 - straight.landing_state[NORTH, 0],
                                                  rel=0.02)
    reachable = Planner(dataclasses.replace(CONFIG, best_reach=True)).replan(START, 0.0)
    assert reachable.reachable and not reachable.best_reach


def test_a_moved_bias_brings_the_replan_forward_without_moving_the_schedule():
    config = dataclasses.replace(CONFIG, generations=5, replan_bias_change_mps=2.0,
                                 wind_time_constant_s=3.0)
    planner = Planner(config)
    planner.replan(START, 0.0, np.zeros(3))
    assert not planner.due(5.0, np.array([0.0, 0.0, 1.9]))
    assert planner.due(5.0, np.array([0.0, 0.0, 2.1]))                  # the bias moved
    planner.replan(START, 5.0, np.array([0.0, 0.0, 2.1]))
    assert planner.periodic_due_s == pytest.approx(20.0)                # schedule kept
    assert not planner.due(13.9, np.array([0.0, 0.0, 2.5]))
    assert planner.due(14.0, np.array([0.0, 0.0, 2.5]))                # settled: 3 tau later
    planner.replan(START, 14.0, np.array([0.0, 0.0, 2.5]))
    assert planner.settled_due_s is None and not planner.due(19.9, np.array([0.0, 0.0, 2.5]))
    assert planner.due(20.0, np.array([0.0, 0.0, 2.5]))
    planner.replan(START, 20.0, np.array([0.0, 0.0, 2.5]))
    assert planner.periodic_due_s == pytest.approx(40.0)
    off = Planner(dataclasses.replace(config, replan_bias_change_mps=0.0))
    off.replan(START, 0.0)
    assert not off.due(5.0, np.array([0.0, 0.0, 50.0]))


def test_range_alpha_reaches_what_the_schedule_cannot_and_is_kept():
    """A target 20.6 km dead ahead of the 8 km glide: wings level, the 12 deg low band glides
    19.7 km and 9 deg 21.1 km (measured). Without range_alpha the plan is out of reach; with it
    the re-plan at 9 deg reaches, and the next re-plan stays at 9 deg. A target in reach at
    12 deg is planned at 12 deg."""
    config = dataclasses.replace(CONFIG, target_north_m=20600.0, target_east_m=0.0,
                                 target_heading_rad=0.0)
    nominal = Planner(config)
    assert not nominal.replan(START, 0.0).reachable
    ranged = dataclasses.replace(config, range_alpha_rad=math.radians(9.0))
    planner = Planner(ranged)
    wings_level = np.zeros((1, len(nominal.plan.genes)))
    twelve = nominal.predict(START, wings_level).landing_state[NORTH, 0]
    nine = planner.model.predict_series(START, wings_level, planner.series, ranged.range_schedule,
                                        ranged.prediction_step_s).landing_state[NORTH, 0]
    assert (twelve, nine) == pytest.approx((19678.0, 21142.0), rel=0.005)
    plan = planner.replan(START, 0.0)
    assert plan.reachable and plan.message.startswith("range alpha: "), plan.message
    assert plan.alpha_schedule == ranged.range_schedule
    assert plan.alpha_schedule.low_alpha_rad == math.radians(9.0)
    later = GlideState(float(plan.north_m[2]), float(plan.east_m[2]), float(plan.altitude_m[2]),
                       130.0, -0.1, float(plan.heading_rad[2]))
    assert planner.replan(later, float(plan.times_s[2])).alpha_schedule == ranged.range_schedule
    near = Planner(dataclasses.replace(ranged, target_north_m=14000.0, target_east_m=3000.0,
                                       target_heading_rad=math.radians(90.0))).replan(START, 0.0)
    assert near.reachable and near.alpha_schedule == ranged.alpha_schedule
