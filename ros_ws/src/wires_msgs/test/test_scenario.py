"""Scenario schema: the shipped files load, every kind of bad value is rejected naming the field."""
import math

import pytest
import yaml

from wires_msgs.scenario import (DEFAULT_SCENARIO, SCENARIO_DIR, SCHEMA, ScenarioError,
                                 load_scenario, scenario_from_dict, scenario_text)


def test_default_scenario_is_the_thesis_return_flight():
    s = load_scenario()
    initial = s.plant.initial
    # table 5.4-1: 35 deg 20' 50.9" N, 117 deg 48' 33.1" W
    assert initial.latitude_deg == pytest.approx(35 + 20 / 60 + 50.9 / 3600, abs=1e-6)
    assert initial.longitude_deg == pytest.approx(-(117 + 48 / 60 + 33.1 / 3600), abs=1e-6)
    assert (initial.altitude_m, initial.airspeed_mps, initial.alpha_deg) == (20000, 80, 5)
    assert (initial.beta_deg, initial.roll_deg, initial.pitch_deg, initial.yaw_deg) == (0, 0, 0, -90)
    assert s.control.command_limit_deg == 20.0
    assert s.control.omega_hz == 1.0 and s.actuators.omega_hz == 4.0      # table 5.4-2
    assert s.control.zeta == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert s.actuators.zeta == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert s.guidance.law == "ga" and s.guidance.filter_time_constant_s == 0.4


@pytest.mark.parametrize("name, omega_hz", [("return_flight_0p8hz.yaml", 0.8),
                                            ("return_flight_0p4hz.yaml", 0.4)])
def test_shipped_cases_extend_the_default(name, omega_hz):
    case, default = load_scenario(SCENARIO_DIR / name), load_scenario()
    assert case.control.omega_hz == omega_hz
    changed = case.to_dict()
    changed["control"]["omega_hz"] = default.control.omega_hz
    assert changed == default.to_dict()


def test_every_shipped_scenario_file_validates():
    # campaign_*.yaml are campaign files (checked by wires_bringup's campaign tests)
    files = sorted(p for p in SCENARIO_DIR.glob("*.yaml") if not p.name.startswith("campaign_"))
    assert DEFAULT_SCENARIO in files
    for path in files:
        load_scenario(path)


def _raw():
    return yaml.safe_load(DEFAULT_SCENARIO.read_text())


def _error(overrides=(), data=None) -> str:
    with pytest.raises(ScenarioError) as info:
        if data is None:
            load_scenario(None, overrides)
        else:
            scenario_from_dict(data)
    return str(info.value)


@pytest.mark.parametrize("override, expected", [
    ("guidance.population=0", "guidance.population: 0 outside [2, 10000]"),
    ("guidance.kernel_threads=0", "guidance.kernel_threads: 0 outside [1, 256]"),
    ("control.omega_hz=0", "control.omega_hz: 0 outside (0, 50] Hz"),
    ("plant.initial.latitude_deg=91", "plant.initial.latitude_deg: 91 outside [-90, 90] deg"),
    ("guidance.seed=1.5", "guidance.seed: 1.5 is not an integer"),
    ("simulation.mode=fast", "simulation.mode: 'fast' not one of ['lockstep', 'realtime']"),
    ("guidance.wind_shear=maybe", "guidance.wind_shear: 'maybe' is not true/false"),
    ("control.omega_hz=fast", "control.omega_hz: 'fast' is not a number [Hz]"),
    ("control.neglect=[CL_de, CL_x]", "control.neglect: 'CL_x' not one of"),
    ("control.omega_hz=.nan", "control.omega_hz: nan is not finite"),
    ("simulation.loop_rate_hz=300", "simulation.loop_rate_hz: 300 Hz does not give a whole"),
    ("plant.navsat_rate_hz=30", "plant.navsat_rate_hz: rate 30 Hz does not divide the loop rate"),
    ("plant.wind_rate_hz=200", "plant.wind_rate_hz: rate 200 Hz must be > 0 and <= the loop"),
    ("plant.wind_rate_hz=0", "plant.wind_rate_hz: 0 outside (0, 10000] Hz"),
    ("control.roll_reserve_deg=20", "control.roll_reserve_deg: 20 deg must be below "
                                    "control.command_limit_deg (20 deg)"),
    ("guidance.bank_rate_limit_dps=0", "guidance.bank_rate_limit_dps: 0 outside (0, 1000] deg/s"),
    ("guidance.replan_min_interval_s=-1", "guidance.replan_min_interval_s: -1 outside"),
    ("guidance.alpha_schedule.range_alpha_deg=0",
     "guidance.alpha_schedule.range_alpha_deg: 0 outside (0, 45] deg"),
    ("guidance.fitness_limit=-1", "guidance.fitness_limit: -1 outside [0, 1e+07]"),
    ("guidance.polar_estimate.warm_up_s=-1", "guidance.polar_estimate.warm_up_s: -1 outside"),
])
def test_bad_values_are_rejected_naming_field_and_range(override, expected):
    assert expected in _error([override])


def test_unknown_and_missing_fields_are_errors():
    data = _raw()
    data["control"]["omega_hzz"] = 1.0
    del data["actuators"]["zeta"]
    message = _error(data=data)
    assert "control.omega_hzz: unknown field" in message
    assert "actuators.zeta: missing" in message
    assert "guidance.populatio: unknown field" in _error(["guidance.populatio=3"])
    assert "plant.initial: is a section" in _error(["plant.initial=3"])


def test_list_entries_are_validated_with_their_index():
    data = _raw()
    data["environment"]["gusts"] = [
        {"start_s": 1.0, "amplitude_mps": 3.7, "length_m": 55.0, "axis": "down"},
        {"start_s": 2.0, "amplitude_mps": 3.7, "length_m": -1.0, "axis": "up"}]
    message = _error(data=data)
    assert "environment.gusts[1].length_m: -1.0 outside (0, 100000] m" in message
    assert "environment.gusts[1].axis: 'up' not one of" in message
    data["environment"]["gusts"].pop()
    gust = scenario_from_dict(data).environment.gusts[0]
    assert (gust.amplitude_mps, gust.axis) == (3.7, "down")


def test_overrides_are_typed_by_the_schema():
    s = load_scenario(None, ["control.omega_hz=0.8", "guidance.population=12",
                             "control.axes.bank.zeta=0.5", "simulation.mode=realtime",
                             "plant.vehicle_file=my vehicle.yaml", "control.neglect=[]",
                             "control.singularity_condition_max=1e9"])
    assert s.control.omega_hz == 0.8 and isinstance(s.control.omega_hz, float)
    assert s.guidance.population == 12 and isinstance(s.guidance.population, int)
    assert s.control.axes.bank.zeta == 0.5 and s.control.axes.alpha.zeta is None
    assert s.simulation.mode == "realtime" and s.control.neglect == ()
    assert s.plant.vehicle_file == "my vehicle.yaml"
    assert s.control.singularity_condition_max == 1e9
    assert s.overrides[0] == "control.omega_hz=0.8"
    assert "malformed" not in _error(["control.omega_hz"])   # no '=' -> explained
    assert "expected 'section.field=value'" in _error(["control.omega_hz"])


def test_scenario_is_frozen_and_text_round_trips():
    s = load_scenario(None, ["guidance.seed=9"])
    with pytest.raises(AttributeError, match="frozen"):
        s.guidance.seed = 3
    with pytest.raises(AttributeError, match="guidance.nothing"):
        _ = s.guidance.nothing
    text = scenario_text(s)
    assert "guidance.seed=9" in text.splitlines()[0]
    assert scenario_from_dict(yaml.safe_load(text)) == s


def test_schema_numbers_have_units_and_ranges():
    def walk(schema, path=""):
        for key, spec in schema.items():
            if isinstance(spec, dict):
                yield from walk(spec, f"{path}{key}.")
            elif hasattr(spec, "low"):
                yield f"{path}{key}", spec
    numbers = dict(walk(SCHEMA))
    assert len(numbers) > 50
    for path, spec in numbers.items():
        assert spec.unit and spec.low < spec.high, path
        suffix_units = {"_deg": "deg", "_hz": "Hz", "_s": "s", "_m": "m", "_mps": "m/s",
                        "_dps": "deg/s", "_deg_s": "deg s"}
        matching = [suffix for suffix in suffix_units if path.endswith(suffix)]
        if matching:
            assert spec.unit == suffix_units[max(matching, key=len)], path


def test_extends_chain_and_bad_files(tmp_path):
    child = tmp_path / "child.yaml"
    child.write_text(f"extends: {DEFAULT_SCENARIO}\nguidance:\n  population: 8\n")
    assert load_scenario(child).guidance.population == 8
    loop = tmp_path / "loop.yaml"
    loop.write_text("extends: loop.yaml\n")
    assert "circular" in _error_path(loop)
    assert "No such file" in _error_path(tmp_path / "absent.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("simulation: [\n")
    assert "invalid YAML" in _error_path(broken)


def _error_path(path) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    return str(info.value)
