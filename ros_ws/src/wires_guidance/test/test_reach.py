"""Reach analysis without the GA (wires_guidance.reach, `analyze reach`): the straight glide is
the longest, a target on it is hit with its heading, one beyond it is out of reach by the
difference, a downdraft shrinks the footprint; the CLI's state sources and JSON."""
import json
import math

import numpy as np
import pytest

from wires_guidance.genetic import Target
from wires_guidance.point_mass import EAST, NORTH, AlphaSchedule, GlideState, PointMassModel
from wires_guidance.reach import ReachProblem, reach
from wires_guidance.reach_cli import gust_bias, recorded_state, scenario_start
from wires_msgs.scenario import load_scenario

START = GlideState(0.0, 0.0, 5000.0, 120.0, -0.1, 0.0)      # northbound at 5 km
SCHEDULE = AlphaSchedule()                                   # 12 deg below 12 km
FAST = dict(step_s=6.0, nodes=8, starts=2, iterations=15)


@pytest.fixture(scope="module")
def model():
    return PointMassModel(wind_ned=None)


@pytest.fixture(scope="module")
def straight(model):
    glide = model.predict(START, lambda t: np.zeros((np.size(t), 1)) if np.ndim(t) == 1
                          else np.zeros_like(t), SCHEDULE, 6.0, bank_lag_s=0.4)
    return float(glide.landing_state[NORTH, 0]), float(glide.landing_state[EAST, 0])


def problem(model, target, **kw):
    return ReachProblem(model, SCHEDULE, START, target, math.radians(60.0), math.radians(5.0),
                        **{**FAST, **kw})


def test_a_target_on_the_straight_glide_is_hit_with_its_heading(model, straight):
    north, _ = straight
    target = Target(0.8 * north, 3000.0, math.radians(90.0))   # short of the straight glide
    result = reach(problem(model, target))
    best = result["best_with_heading"]
    assert result["reachable"] and best["heading_met"], best
    assert best["miss_m"] < 100.0 and result["best"]["miss_m"] <= best["miss_m"] + 1e-9
    assert result["footprint"]["max_range_m"] >= 0.99 * north      # wings level: the longest
    assert result["straight_glide_s"] > 0.0 and result["evaluations"] > 1000


def test_a_target_beyond_the_straight_glide_is_out_of_reach_by_the_difference(model, straight):
    north, _ = straight
    result = reach(problem(model, Target(north + 5000.0, 0.0, 0.0)))
    assert not result["reachable"]
    assert result["best"]["miss_m"] == pytest.approx(5000.0, rel=0.02)
    assert result["best"]["landing_north_east_m"][0] == pytest.approx(north, rel=0.01)


def test_a_downdraft_shrinks_the_footprint(model, straight):
    north, _ = straight
    target = Target(north + 5000.0, 0.0, 0.0)
    calm = reach(problem(model, target))["footprint"]["max_range_m"]
    draft = reach(problem(model, target, wind_bias_ned=(0.0, 0.0, 5.0)))["footprint"]["max_range_m"]
    assert draft < 0.95 * calm


def test_cli_sources_and_json(tmp_path, capsys):
    from wires_control.analysis.cli import main
    scenario = load_scenario(None, ["plant.initial.altitude_m=5000",
                                    "environment.gusts=[{start_s: 0.0, amplitude_mps: 3.0, "
                                    "length_m: 300.0, axis: down}, {start_s: 50.0, "
                                    "amplitude_mps: 9.0, length_m: 300.0, axis: north}]"])
    start = scenario_start(scenario)
    assert (start.altitude_m, start.airspeed_mps) == (5000.0, 80.0)
    assert start.heading_rad == pytest.approx(-0.5 * math.pi)
    assert start.flight_path_angle_rad == pytest.approx(math.radians(0.0 - 5.0))  # pitch - alpha
    assert gust_bias(scenario, 10.0).tolist() == [0.0, 0.0, 3.0]        # the later one ignored
    assert gust_bias(scenario, 50.0).tolist() == [9.0, 0.0, 3.0]
    assert main(["reach", "--set", "plant.initial.altitude_m=5000", "--nodes", "6",
                 "--starts", "1", "--json", "--plot", str(tmp_path)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["wind"] == "truth" and result["wind_bias_ned_mps"] == [0.0, 0.0, 0.0]
    assert set(result["best"]) >= {"miss_m", "heading_error_deg", "bank_program_deg", "path"}
    assert (tmp_path / "reach.png").stat().st_size > 10000
    assert result["low_alpha_deg"] == pytest.approx(12.0)


def test_cli_reaches_farther_at_the_range_alpha(capsys):
    """With guidance.alpha_schedule.range_alpha_deg the reach is the range schedule's (9 deg:
    the better glide ratio, a farther footprint); --schedule nominal keeps the 12 deg band."""
    from wires_control.analysis.cli import main
    ranges = {}
    for flag in ([], ["--schedule", "nominal"]):
        assert main(["reach", "--set", "plant.initial.altitude_m=5000", "--set",
                     "guidance.alpha_schedule.range_alpha_deg=9", "--nodes", "6", "--starts", "1",
                     "--json", *flag]) == 0
        result = json.loads(capsys.readouterr().out)
        ranges[round(result["low_alpha_deg"], 9)] = result["footprint"]["max_range_m"]
    assert sorted(ranges) == [9.0, 12.0]
    nine, twelve = ranges[9.0], ranges[12.0]
    # glide ratio 2.46 against 2.25 (+9 %); from 80 m/s at 5 km the dive to the faster 9 deg
    # glide spends part of it: +4.1 % measured
    assert 1.02 * twelve < nine < 1.09 * twelve


class _Series:
    def __init__(self, t, **columns):
        self.t, self.columns = np.asarray(t), {k: np.asarray(v) for k, v in columns.items()}

    def __getitem__(self, name):
        return self.columns[name]


class _Recording:
    def __init__(self, series):
        self.series = series


def test_recorded_state_takes_the_samples_at_or_before_the_time():
    """Wings level eastbound at 150 m/s air-relative through a 10 m/s north wind: the state is
    the air-relative velocity of the sample at or before --at."""
    q = [1.0, 0.0, 0.0, 0.0]
    recording = _Recording({
        "odometry": _Series([0.0, 1.0], position_ned=[[0, 0, -6000], [10, 150, -5990]],
                            quaternion_wxyz=[q, q], velocity_body=[[150.0, 0.0, 0.0]] * 2),
        "air_data": _Series([0.0, 1.0], airspeed=[150.0, 150.0], alpha=[0.0, 0.0],
                            beta=[0.0, 0.0], altitude=[6000.0, 5990.0])})
    state = recorded_state(recording, 1.5)
    assert (state.north_m, state.east_m, state.altitude_m) == (10.0, 150.0, 5990.0)
    assert state.airspeed_mps == pytest.approx(150.0) and state.heading_rad == pytest.approx(0.0)
    with pytest.raises(ValueError, match="starts"):
        recorded_state(recording, -1.0)
