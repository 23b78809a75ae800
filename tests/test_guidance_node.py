"""The guidance settings of a scenario: target offsets over the ellipsoid, every field carried."""
import math

import pytest

from wires_guidance.configure import guidance_config, target_north_east
from wires_msgs.scenario import load_scenario


def test_target_offsets_follow_the_ellipsoid_radii():
    # one arc-minute of latitude north: the WGS84 meridian radius M = a (1 - e2) / W^3
    scenario = load_scenario(None, ["guidance.target.latitude_deg=35.3641389",
                                    "guidance.target.longitude_deg=-117.8091944"])
    north, east = target_north_east(scenario)
    assert east == pytest.approx(0.0, abs=1e-6)
    a, e2 = 6378137.0, 6.69437999014e-3
    w = math.sqrt(1.0 - e2 * math.sin(math.radians(35.3474722)) ** 2)
    assert north == pytest.approx(a * (1.0 - e2) / w ** 3 * math.radians(1 / 60), rel=1e-4)


def test_guidance_config_carries_every_scenario_setting():
    scenario = load_scenario(None, ["guidance.population=12", "guidance.bank_limit_deg=45",
                                    "guidance.alpha_schedule.low_alpha_deg=10",
                                    "guidance.weights.azimuth=500"])
    config = guidance_config(scenario)
    assert config.population == 12 and config.weight_azimuth == 500.0
    assert config.bank_limit_rad == pytest.approx(math.radians(45.0))
    assert config.alpha_low_rad == pytest.approx(math.radians(10.0))
    assert config.target_heading_rad == pytest.approx(math.radians(90.0))
