"""Campaign core (no Ray, no flight): the campaign file's validation, the draws, the statistics."""
import math

import numpy as np
import pytest
from scipy.stats import binomtest, truncnorm
import yaml

from wires_bringup.campaign.cli import main as campaign_main
from wires_bringup.campaign.fields import CampaignError, field_spec
from wires_bringup.campaign.sampling import draw_values, plan_runs, run_seed
from wires_bringup.campaign.spec import Criteria, parse_campaign
from wires_bringup.campaign.statistics import ellipse, rank_correlations, wilson_interval
from wires_msgs.scenario import DEFAULT_SCENARIO, SCENARIO_DIR, load_scenario

BASE = {"scenario": str(DEFAULT_SCENARIO), "seed": 5, "runs": 8,
        "dispersions": {"truth.aero.CL.scale": {"dist": "normal", "sigma": 0.1,
                                                "clip": [0.7, 1.3]},
                        "environment.wind.direction_from_deg": {"dist": "uniform", "low": 0,
                                                                "high": 360},
                        "environment.turbulence.seed": {"dist": "uniform", "low": 0,
                                                        "high": 2**32 - 1},
                        "environment.wind.profile": {"dist": "choice",
                                                     "values": ["calm", "strong"],
                                                     "weights": [1, 3]},
                        "plant.initial.altitude_m": {"dist": "list", "values": [19000, 21000]}}}


def _spec(**changes):
    data = yaml.safe_load(yaml.safe_dump(BASE))
    data.update(changes)
    return parse_campaign(data, DEFAULT_SCENARIO)


def _dispersion(field, entry):
    return {**BASE["dispersions"], field: entry}


@pytest.mark.parametrize("changes, field", [
    ({"dispersions": _dispersion("truth.aero.CX.scale", {"dist": "list", "values": [1]})},
     "truth.aero.CX.scale"),
    ({"dispersions": _dispersion("simulation.loop_rate_hz", {"dist": "list", "values": [50]})},
     "simulation.loop_rate_hz"),
    ({"dispersions": _dispersion("plant.vehicle_file", {"dist": "list", "values": ["x"]})},
     "plant.vehicle_file"),
    ({"dispersions": _dispersion("control.omega_hz", {"dist": "list", "values": [0.8]})},
     "control.omega_hz"),
    ({"dispersions": _dispersion("truth.mass_scale", {"dist": "normal", "sigma": -0.03,
                                                      "clip": [0.9, 1.1]})},
     "truth.mass_scale.sigma"),
    ({"dispersions": _dispersion("truth.mass_scale", {"dist": "uniform", "low": 1.1,
                                                      "high": 0.9})}, "truth.mass_scale"),
    ({"dispersions": _dispersion("truth.mass_scale", {"dist": "gauss", "sigma": 0.1})},
     "truth.mass_scale.dist"),
    ({"dispersions": _dispersion("truth.mass_scale", {"dist": "normal", "sigma": 0.03,
                                                      "clip": [0.3, 1.2]})},
     "truth.mass_scale.clip[0]"),
    ({"dispersions": _dispersion("environment.wind.direction_from_deg",
                                 {"dist": "uniform", "low": -10, "high": 360})},
     "environment.wind.direction_from_deg.low"),
    ({"dispersions": _dispersion("environment.wind.profile",
                                 {"dist": "choice", "values": ["calm", "gale"]})},
     "environment.wind.profile.values[1]"),
    ({"dispersions": _dispersion("environment.gusts[0].amplitude_mps",
                                 {"dist": "uniform", "low": 1, "high": 2})},
     "environment.gusts[0].amplitude_mps"),
    ({"runs": 0}, "runs"),
    ({"criteria": {"miss_m": 5}}, "criteria.miss_m"),
    ({"fixed": 1}, "fixed"),
])
def test_bad_campaign_files_exit_2_naming_the_field(tmp_path, capsys, changes, field):
    data = {**BASE, **changes}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert campaign_main([str(path), "--out", str(out), "--quiet"]) == 2
    message = capsys.readouterr().err
    assert "bad campaign" in message and field in message, message
    assert not out.exists()                  # refused before anything started


def test_run_count_from_the_command_line_is_checked(tmp_path, capsys):
    path = tmp_path / "ok.yaml"
    path.write_text(yaml.safe_dump(BASE))
    assert campaign_main([str(path), "--runs", "0", "--quiet"]) == 2
    assert "runs: 0" in capsys.readouterr().err


def test_the_dispersible_rule_follows_the_schema():
    assert field_spec("truth.aero.Cn_dr.offset").high == 10.0
    assert field_spec("environment.gusts[3].length_m").open_low
    assert field_spec("plant.initial.yaw_deg").low == -360.0
    for path in ("simulation.duration_s", "guidance.population", "recording.compression"):
        with pytest.raises(CampaignError, match="not dispersible"):
            field_spec(path)
    with pytest.raises(CampaignError, match="is a list"):
        field_spec("environment.gusts.amplitude_mps")


def test_draws_follow_from_seed_and_index_alone():
    spec = _spec()
    values = [draw_values(spec, i) for i in range(8)]
    assert values == [draw_values(_spec(runs=1000), i) for i in range(8)]   # not the run count
    assert [v["plant.initial.altitude_m"] for v in values[:4]] == [19000, 21000, 19000, 21000]
    # one stream per field: dropping a field leaves the others' draws unchanged
    fewer = dict(BASE["dispersions"])
    del fewer["environment.wind.direction_from_deg"]
    other = _spec(dispersions=fewer)
    assert all(draw_values(other, i)["truth.aero.CL.scale"] == values[i]["truth.aero.CL.scale"]
               for i in range(8))
    assert run_seed(5, 3) != run_seed(5, 4) != run_seed(6, 3)
    assert values != [draw_values(_spec(seed=6), i) for i in range(8)]


def test_truncated_normal_uniform_and_choice_have_their_distributions():
    spec = _spec(runs=4000)
    draws = [draw_values(spec, i) for i in range(4000)]
    scale = np.array([d["truth.aero.CL.scale"] for d in draws])
    # truncated at +-3 sigma: mean 1, sigma 0.1 * 0.9865 (scipy.stats.truncnorm); 4000 draws
    expected = truncnorm(-3, 3, loc=1.0, scale=0.1)
    assert scale.min() >= 0.7 and scale.max() <= 1.3
    assert abs(scale.mean() - 1.0) < 4 * expected.std() / math.sqrt(4000)
    assert abs(scale.std() / expected.std() - 1.0) < 0.05
    direction = np.array([d["environment.wind.direction_from_deg"] for d in draws])
    assert 0 <= direction.min() and direction.max() <= 360 and abs(direction.mean() - 180) < 6
    strong = np.mean([d["environment.wind.profile"] == "strong" for d in draws])
    assert abs(strong - 0.75) < 0.03
    seeds = [d["environment.turbulence.seed"] for d in draws]
    assert all(isinstance(s, int) for s in seeds) and len(set(seeds)) == 4000


def test_run_scenarios_are_complete_valid_files(tmp_path):
    spec = _spec(set={"simulation.duration_s": 30.0, "environment.turbulence.enabled": True})
    index, _seed, values, text = plan_runs(spec)[1]
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.simulation.duration_s == 30.0 and scenario.environment.turbulence.enabled
    assert scenario.truth.aero.CL.scale == values["truth.aero.CL.scale"]
    assert scenario.plant.initial.altitude_m == 21000


def test_shipped_campaigns_are_valid():
    for name in ("campaign_nominal.yaml", "campaign_dispersed.yaml"):
        spec = parse_campaign(yaml.safe_load((SCENARIO_DIR / name).read_text()),
                              SCENARIO_DIR / name, runs=20)
        assert plan_runs(spec) and spec.criteria.no_divergence


def test_an_unknown_bag_policy_is_refused_before_the_campaign_starts(tmp_path):
    from wires_bringup.campaign.orchestrate import run_campaign
    refused = r"keep_bags: 'some' is not one of \['failed', 'all', 'none'\]"
    with pytest.raises(ValueError, match=refused):
        run_campaign(_spec(), tmp_path / "campaign", keep_bags="some")
    assert not (tmp_path / "campaign").exists()


def test_wilson_interval():
    # Brown, Cai & DasGupta (2001): 8 of 10 -> [0.490, 0.943]; scipy's implementation agrees
    low, high = wilson_interval(8, 10)
    assert (round(low, 3), round(high, 3)) == (0.490, 0.943)
    for k, n in ((0, 20), (17, 20), (20, 20), (1, 3)):
        reference = binomtest(k, n).proportion_ci(method="wilson")
        assert wilson_interval(k, n) == pytest.approx([reference.low, reference.high], abs=1e-12)


def test_three_sigma_ellipse_of_a_known_gaussian():
    rng = np.random.default_rng(1)
    azimuth = math.radians(30.0)           # major axis 30 deg east of north
    axes = np.array([[math.cos(azimuth), -math.sin(azimuth)],
                     [math.sin(azimuth), math.cos(azimuth)]])     # columns: major, minor (N, E)
    points = rng.normal(size=(20000, 2)) * [200.0, 50.0] @ axes.T + [10.0, -40.0]
    result = ellipse(points)
    assert result["semi_major_m"] == pytest.approx(600.0, rel=0.02)
    assert result["semi_minor_m"] == pytest.approx(150.0, rel=0.02)
    assert result["major_axis_azimuth_deg"] == pytest.approx(30.0, abs=1.0)
    assert result["center_north_m"] == pytest.approx(10.0, abs=5.0)
    inside = np.sum(((points - points.mean(0)) @ axes / [200.0, 50.0])**2, axis=1) <= 9
    assert np.mean(inside) == pytest.approx(result["containment_gaussian"], abs=0.003)


def test_rank_correlation_ranks_the_driving_input_first():
    records = [{"index": i, "error": "", "values": {"a": float(i), "b": float((7 * i) % 11)},
                "summary": {"miss_distance_m": 10.0 + i**2}} for i in range(11)]
    ranked = rank_correlations(records, ["b", "a"])
    assert ranked[0]["field"] == "a" and ranked[0]["rho"] == pytest.approx(1.0)


def test_criteria():
    criteria = Criteria(miss_distance_m=500.0, final_heading_error_deg=10.0,
                        max_load_factor=3.0, no_divergence=True)
    good = {"terminated_reason": "ground", "miss_distance_m": 100.0,
            "final_heading_error_deg": -9.0, "max_load_factor": 1.6}
    assert criteria.failures(good) == []
    assert criteria.failures({**good, "final_heading_error_deg": -11.0}) == \
        ["final_heading_error_deg"]
    assert criteria.failures({**good, "terminated_reason": "diverged",
                              "miss_distance_m": None}) == ["miss_distance_m", "no_divergence"]
    assert criteria.failures(None) == ["error"]
