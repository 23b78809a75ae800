"""Scenario files: schema, validation, overrides and the frozen structure the nodes read.

A scenario is a YAML file whose every field is declared in SCHEMA with its type, unit and allowed
range; unknown fields, missing fields and values out of range are errors that name the field
path ('guidance.population: 0 outside [2, 10000]'). A file may start from another one with
`extends: <file>` (path relative to the extending file) and give only the fields it changes.
Overrides 'a.b=value' (YAML value syntax) are applied last, typed by the schema.

Units follow the field suffix (`_deg`, `_hz`, `_s`, `_m`, `_mps`, `_dps`); degrees and Hz exist
only here, the consumers convert to SI with `math.radians` / `2 pi f`.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import yaml

SCENARIO_DIR = Path(__file__).resolve().parents[4] / "scenarios"
DEFAULT_SCENARIO = SCENARIO_DIR / "return_flight.yaml"
EXTENDS_KEY = "extends"


class ScenarioError(ValueError):
    """A scenario that breaks the schema (the message lists every offending field path)."""


# ---------------------------------------------------------------- field specifications

@dataclass(frozen=True)
class Number:
    """A float (or int when `integer`) in [low, high]; open ends exclude the bound."""
    unit: str
    low: float
    high: float
    integer: bool = False
    open_low: bool = False
    open_high: bool = False
    nullable: bool = False

    def check(self, path: str, value):
        if value is None and self.nullable:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            kind = "an integer" if self.integer else "a number"
            raise ScenarioError(f"{path}: {value!r} is not {kind} [{self.unit}]")
        if self.integer and not float(value).is_integer():
            raise ScenarioError(f"{path}: {value!r} is not an integer")
        if not math.isfinite(value):
            raise ScenarioError(f"{path}: {value!r} is not finite")
        below = value <= self.low if self.open_low else value < self.low
        above = value >= self.high if self.open_high else value > self.high
        if below or above:
            raise ScenarioError(f"{path}: {value!r} outside {self.range_text()}")
        return int(value) if self.integer else float(value)

    def range_text(self) -> str:
        return (f"{'(' if self.open_low else '['}{_fmt(self.low)}, {_fmt(self.high)}"
                f"{')' if self.open_high else ']'}"
                + ("" if self.unit == "-" else f" {self.unit}"))


@dataclass(frozen=True)
class Choice:
    choices: tuple

    def check(self, path: str, value):
        if value not in self.choices:
            raise ScenarioError(f"{path}: {value!r} not one of {list(self.choices)}")
        return value


@dataclass(frozen=True)
class Flag:
    def check(self, path: str, value):
        if not isinstance(value, bool):
            raise ScenarioError(f"{path}: {value!r} is not true/false")
        return value


@dataclass(frozen=True)
class Text:
    """A string (file paths: relative to the scenario file, '' = the shipped default)."""

    def check(self, path: str, value):
        if not isinstance(value, str):
            raise ScenarioError(f"{path}: {value!r} is not a string")
        return value


@dataclass(frozen=True)
class SubsetOf:
    """A list of distinct names from `choices`."""
    choices: tuple

    def check(self, path: str, value):
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: {value!r} is not a list")
        for item in value:
            if item not in self.choices:
                raise ScenarioError(f"{path}: {item!r} not one of {list(self.choices)}")
        if len(set(value)) != len(value):
            raise ScenarioError(f"{path}: repeated entries in {value}")
        return tuple(value)


@dataclass(frozen=True)
class ListOf:
    """A list of sections, each following `schema` (a dict of field specifications)."""
    schema: dict
    max_items: int = 100

    def check(self, path: str, value):
        if not isinstance(value, list):
            raise ScenarioError(f"{path}: {value!r} is not a list")
        if len(value) > self.max_items:
            raise ScenarioError(f"{path}: {len(value)} entries, at most {self.max_items}")
        return tuple(_build(self.schema, item, f"{path}[{i}]") for i, item in enumerate(value))


def _fmt(x: float) -> str:
    return f"{x:g}"


def _deg(low, high, **kw):
    return Number("deg", low, high, **kw)


def _positive(unit, high, **kw):
    return Number(unit, 0.0, high, open_low=True, **kw)


SURFACES = ("elevon_left", "elevon_right", "rudder")
WIND_PROFILES = ("calm", "moderate", "strong")
# coefficients of an aero database (wires_plant.aero_database.COEFFICIENT_NAMES; a test keeps
# the two lists equal: wires_msgs imports no other wires package)
AERO_COEFFICIENTS = ("CL", "CD", "Cm", "CL_de", "CD_de", "Cm_de", "CL_q", "Cm_q", "Cm_alphadot",
                     "Cy_beta", "Cy_da", "Cy_dr", "Cy_p", "Cy_r", "Cl_beta", "Cl_da", "Cl_dr",
                     "Cl_p", "Cl_r", "Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r")
# plant outputs sent at their own rate (a divisor of the loop rate): topic key -> plant field
SAMPLED_OUTPUTS = {"navsat": "navsat_rate_hz", "wind": "wind_rate_hz"}
_ZETA = Number("-", 0.0, 5.0, open_low=True)

SCHEMA = {
    "simulation": {
        "loop_rate_hz": Number("Hz", 1.0, 10000.0),
        "duration_s": _positive("s", 100_000.0),
        "mode": Choice(("lockstep", "realtime")),
        "realtime_factor": _positive("-", 1000.0),
        "terminal_altitude_m": Number("m", -1000.0, 100_000.0),
        "divergence_angle_deg": Number("deg", 1.0, 90.0),
        "input_timeout_s": _positive("s", 3600.0),
        "stale_after_s": _positive("s", 3600.0),
        "diagnostics_period_s": _positive("s", 3600.0),
    },
    "plant": {
        "model": Choice(("sixdof", "short_period", "chapter4")),
        "earth": Choice(("flat", "wgs84", "sphere")),
        "earth_rotation": Flag(),
        "vehicle_file": Text(),
        "aero_database_dir": Text(),
        "integrator_substeps": Number("-", 1, 1000, integer=True),
        "navsat_rate_hz": _positive("Hz", 10000.0),
        "wind_rate_hz": _positive("Hz", 10000.0),
        "initial": {
            "latitude_deg": _deg(-90.0, 90.0),
            "longitude_deg": _deg(-180.0, 180.0),
            "altitude_m": Number("m", 0.0, 100_000.0),
            "airspeed_mps": _positive("m/s", 3000.0),
            "alpha_deg": _deg(-90.0, 90.0),
            "beta_deg": _deg(-90.0, 90.0),
            "roll_deg": _deg(-180.0, 180.0),
            "pitch_deg": _deg(-90.0, 90.0),
            "yaw_deg": _deg(-360.0, 360.0),
            "roll_rate_dps": Number("deg/s", -1000.0, 1000.0),
            "pitch_rate_dps": Number("deg/s", -1000.0, 1000.0),
            "yaw_rate_dps": Number("deg/s", -1000.0, 1000.0),
        },
    },
    "environment": {
        "wind": {
            "profile": Choice(WIND_PROFILES),
            "direction_from_deg": _deg(0.0, 360.0),
            "scale": Number("-", 0.0, 10.0),
        },
        "gusts": ListOf({
            "start_s": Number("s", 0.0, 100_000.0),
            "amplitude_mps": Number("m/s", -100.0, 100.0),
            "length_m": _positive("m", 100_000.0),
            "axis": Choice(("north", "east", "down")),
        }),
        "turbulence": {
            "enabled": Flag(),
            "intensity": Choice(("light", "moderate", "severe")),
            "sigma_scale": Number("-", 0.0, 10.0),
            "scale_length_m": _positive("m", 10_000.0),
            "seed": Number("-", 0, 2**32 - 1, integer=True),
        },
    },
    "control": {
        "law": Choice(("hdi", "sas", "hdi_longitudinal", "indi")),
        "pseudo_input": Choice(("pd", "pid")),
        "omega_hz": _positive("Hz", 50.0),
        "zeta": _ZETA,
        "axes": {axis: {"omega_hz": _positive("Hz", 50.0, nullable=True),
                        "zeta": Number("-", 0.0, 5.0, open_low=True, nullable=True)}
                 for axis in ("alpha", "beta", "bank")},
        "pid_integrator_limit_deg_s": Number("deg s", 0.0, 1000.0),
        "command_limit_deg": _deg(0.0, 90.0, open_low=True),
        "neglect": SubsetOf(("CL_de", "CD_de", "CL_q")),
        "singularity_condition_max": Number("-", 1.0, 1e16, open_low=True),
        "safe_bank_deg": _deg(-90.0, 90.0),
        "safe_alpha_deg": _deg(-30.0, 45.0),
        "alpha_command_deg": _deg(-30.0, 45.0, nullable=True),
        "sas": {
            "gain_kq": Number("rad/(rad/s)", -100.0, 100.0),
            "lead_tq_s": Number("s", 0.0, 100.0),
        },
        "feedback_omega_hz": _positive("Hz", 50.0, nullable=True),
        "feedback_zeta": _ZETA,
        "authority_error_deg": _deg(0.0, 90.0, open_low=True, nullable=True),
        "roll_reserve_deg": _deg(0.0, 90.0),
    },
    "actuators": {
        "model": Choice(("second_order", "first_order")),
        "omega_hz": _positive("Hz", 200.0),
        "zeta": _ZETA,
        "time_constant_s": _positive("s", 10.0),
        "elevon_travel_deg": _deg(0.0, 90.0, open_low=True),
        "rudder_travel_deg": _deg(0.0, 90.0, open_low=True),
        "rate_limit_dps": _positive("deg/s", 10_000.0),
        "initial_deflection": Choice(("zero", "trim")),
        "failures": ListOf({
            "surface": Choice(SURFACES),
            "time_s": Number("s", 0.0, 100_000.0),
            "mode": Choice(("stuck", "hard_over", "zero")),
            "direction": Choice((1, -1)),
        }),
    },
    "guidance": {
        "law": Choice(("ga", "hold")),
        "target": {
            "latitude_deg": _deg(-90.0, 90.0),
            "longitude_deg": _deg(-180.0, 180.0),
            "heading_deg": _deg(-360.0, 360.0),
            "heading_reference": Choice(("air", "ground")),
        },
        "population": Number("-", 2, 10_000, integer=True),
        "generations": Number("-", 0, 100_000, integer=True),
        "warm_start_generations": Number("-", 0, 100_000, integer=True),
        "fitness_limit": Number("-", 0.0, 1.0e7, nullable=True),
        "mutation_rate": Number("-", 0.0, 1.0),
        "blend_alpha": Number("-", 0.0, 10.0),
        "harmonics": Number("-", 0, 20, integer=True),
        "bank_limit_deg": _deg(0.0, 89.0, open_low=True),
        "omega_min_radps": _positive("rad/s", 10.0),
        "omega_max_radps": _positive("rad/s", 10.0),
        "seed": Number("-", 0, 2**32 - 1, integer=True),
        "kernel_threads": Number("-", 1, 256, integer=True),
        "replan_period_s": _positive("s", 10_000.0),
        "prediction_step_s": _positive("s", 60.0),
        "max_prediction_time_s": Number("s", 1.0, 100_000.0),
        "terminal_altitude_m": Number("m", -1000.0, 29_000.0),
        "weights": {
            "range": Number("-", 0.0, 1e7),
            "distance": Number("-", 0.0, 1e7),
            "azimuth": Number("-", 0.0, 1e7),
        },
        "azimuth_in_degrees": Flag(),
        "alpha_schedule": {
            "high_alpha_deg": _deg(-30.0, 45.0),
            "low_alpha_deg": _deg(-30.0, 45.0),
            "switch_altitude_m": Number("m", -1000.0, 86_000.0),
            "range_alpha_deg": _deg(0.0, 45.0, open_low=True, nullable=True),
        },
        "warm_start_fraction": Number("-", 0.0, 1.0),
        "warm_start_spread": Number("-", 0.0, 1.0),
        "bank_lag_s": Number("s", 0.0, 10.0),
        "filter_time_constant_s": Number("s", 0.0, 10.0),
        "bank_rate_limit_dps": _positive("deg/s", 1000.0, nullable=True),
        "reach_tolerance_m": _positive("m", 1e7),
        "heading_tolerance_deg": _deg(0.0, 180.0, open_low=True),
        "heading_band": {
            "band_deg": _deg(0.0, 180.0),
            "weight": Number("-", 0.0, 1.0),
        },
        "wind_shear": Flag(),
        "hold_bank_deg": _deg(-90.0, 90.0),
        "wind_model": {
            "profile": Choice(WIND_PROFILES + (None,)),
            "direction_from_deg": _deg(0.0, 360.0, nullable=True),
            "scale": Number("-", 0.0, 10.0, nullable=True),
        },
        "wind_estimate": {
            "enabled": Flag(),
            "time_constant_s": _positive("s", 1000.0),
            "replan_change_mps": Number("m/s", 0.0, 100.0),
        },
        "polar_estimate": {
            "enabled": Flag(),
            "time_constant_s": _positive("s", 1000.0),
            "min_dynamic_pressure_pa": Number("Pa", 0.0, 1e6),
            "replan_change": Number("-", 0.0, 1.0),
            "reference": Choice(("commanded", "measured")),
            "restart": Flag(),
            "prior": {"lift": Number("-", 0.5, 2.0), "drag": Number("-", 0.5, 2.0)},
            "warm_up_s": Number("s", 0.0, 1000.0),
        },
        "replan_min_interval_s": Number("s", 0.0, 10_000.0),
        "energy_reserve_m": Number("m", 0.0, 10_000.0),
        "reserve_release_altitude_m": Number("m", -1000.0, 86_000.0),
        "reserve_spent_altitude_m": Number("m", -1000.0, 86_000.0),
        "best_reach": Flag(),
        "node_fallback": {
            "enabled": Flag(),
            "nodes": Number("-", 2, 60, integer=True),
            "nearest": Flag(),
        },
    },
    "truth": {
        "aero": {name: {"scale": Number("-", -10.0, 10.0), "offset": Number("per rad", -10.0, 10.0)}
                 for name in AERO_COEFFICIENTS},
        "mass_scale": Number("-", 0.5, 2.0),
        "inertia_scale": {axis: Number("-", 0.5, 2.0) for axis in ("xx", "yy", "zz")},
        "ixz_offset_kgm2": Number("kg m^2", -10_000.0, 10_000.0),
        "cg_offset_m": {"dx": Number("m", -1.0, 1.0), "dz": Number("m", -1.0, 1.0)},
        "actuators": {name: Number("-", 0.1, 10.0) for name in (
            "omega_scale", "zeta_scale", "time_constant_scale", "rate_limit_scale",
            "travel_scale")},
    },
    "recording": {
        "compression": Choice(("zstd", "lz4", "none")),
        "chunk_size_bytes": Number("B", 1024, 2**30, integer=True),
    },
}


# ---------------------------------------------------------------- frozen structure

class Section:
    """An immutable, validated scenario section: attribute and item access, `to_dict()`."""
    __slots__ = ("_path", "_values")

    def __init__(self, path: str, values: dict):
        object.__setattr__(self, "_path", path)
        object.__setattr__(self, "_values", values)

    def __getattr__(self, name):
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"scenario has no field {self._path}{name}") from None

    def __getitem__(self, name):
        return self._values[name]

    def __setattr__(self, name, value):
        raise AttributeError(f"scenario is frozen: cannot set {self._path}{name}")

    def __iter__(self):
        return iter(self._values)

    def __eq__(self, other):
        return isinstance(other, Section) and self.to_dict() == other.to_dict()

    def __repr__(self):
        return f"Section({self._path.rstrip('.') or 'scenario'}: {list(self._values)})"

    def keys(self):
        return self._values.keys()

    def to_dict(self) -> dict:
        return {key: _plain(value) for key, value in self._values.items()}


class Scenario(Section):
    """The top-level scenario; `source` is the file it came from, `overrides` what was set."""
    __slots__ = ("source", "overrides")

    def __init__(self, values: dict, source: Path, overrides: tuple):
        super().__init__("", values)
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "overrides", overrides)

    def resolve_path(self, text: str) -> Path | None:
        """A file field as a path (relative to the scenario file); None for '' (shipped)."""
        if not text:
            return None
        path = Path(text).expanduser()
        return path if path.is_absolute() else (self.source.parent / path).resolve()


def _plain(value):
    if isinstance(value, Section):
        return value.to_dict()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _build(schema: dict, data, path: str) -> Section:
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: expected a mapping, got {data!r}")
    prefix = f"{path}." if path else ""
    errors = []
    unknown = sorted(set(data) - set(schema))
    errors += [f"{prefix}{key}: unknown field (allowed: {', '.join(schema)})" for key in unknown]
    values = {}
    for key, spec in schema.items():
        field_path = prefix + key
        if key not in data:
            errors.append(f"{field_path}: missing")
            continue
        try:
            values[key] = (_build(spec, data[key], field_path) if isinstance(spec, dict)
                           else spec.check(field_path, data[key]))
        except ScenarioError as error:
            errors.append(str(error))
    if errors:
        raise ScenarioError("\n".join(errors))
    return Section(prefix, values)


# ---------------------------------------------------------------- loading

def _read(path: Path, chain=()) -> dict:
    path = path.resolve()
    if path in chain:
        raise ScenarioError(f"{EXTENDS_KEY}: circular chain {[str(p) for p in chain + (path,)]}")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except OSError as error:
        raise ScenarioError(f"scenario file {path}: {error.strerror}") from None
    except yaml.YAMLError as error:
        raise ScenarioError(f"scenario file {path}: invalid YAML ({error})") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario file {path}: top level must be a mapping")
    base = data.pop(EXTENDS_KEY, None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioError(f"{EXTENDS_KEY}: {base!r} is not a file name")
    merged = _read(path.parent / base, chain + (path,))
    merge(merged, data)
    return merged


def merge(target: dict, changes: dict):
    """Deep-merge `changes` into `target` (mappings merged, other values replaced)."""
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(target.get(key), dict):
            merge(target[key], value)
        else:
            target[key] = value


def apply_override(data: dict, override: str):
    """Set 'a.b.c=value' (value in YAML syntax) in the raw scenario dict, checking the path."""
    key_path, sep, text = override.partition("=")
    if not sep or not key_path.strip():
        raise ScenarioError(f"override {override!r}: expected 'section.field=value'")
    keys = key_path.strip().split(".")
    schema, node = SCHEMA, data
    for depth, key in enumerate(keys):
        here = ".".join(keys[:depth + 1])
        if not isinstance(schema, dict) or key not in schema:
            raise ScenarioError(f"{here}: unknown field (override {override!r})")
        schema = schema[key]
        if depth < len(keys) - 1:
            if not isinstance(schema, dict):
                raise ScenarioError(f"{here}: is a value, not a section (override {override!r})")
            node = node.setdefault(key, {})
    if isinstance(schema, dict):
        raise ScenarioError(f"{key_path}: is a section; set one of its fields")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        value = text
    if isinstance(schema, Text):
        value = text.strip()
    elif isinstance(schema, Number) and isinstance(value, str):
        try:                       # YAML 1.1 reads '1e8' as text
            value = float(value)
        except ValueError:
            pass
    node[keys[-1]] = value


def steps_per_sample(loop_rate_hz: float, rate_hz: float) -> int:
    """Loop steps between two samples of a topic published at `rate_hz` (a whole number >= 1)."""
    if not 0 < rate_hz <= loop_rate_hz:
        raise ValueError(f"rate {rate_hz:g} Hz must be > 0 and <= the loop rate {loop_rate_hz:g} Hz")
    ratio = loop_rate_hz / rate_hz
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"rate {rate_hz:g} Hz does not divide the loop rate {loop_rate_hz:g} Hz")
    return int(round(ratio))


def sample_steps(scenario: Section) -> dict:
    """{topic key: loop steps per sample} of the plant outputs sent at their own rate."""
    rate = scenario.simulation.loop_rate_hz
    steps = {}
    for key, field in SAMPLED_OUTPUTS.items():
        try:
            steps[key] = steps_per_sample(rate, scenario.plant[field])
        except ValueError as error:
            raise ScenarioError(f"plant.{field}: {error}") from None
    return steps


def _check_consistency(scenario: Section):
    """Rules that involve more than one field."""
    rate = scenario.simulation.loop_rate_hz
    period_ns = 1e9 / rate
    if abs(period_ns - round(period_ns)) > 1e-6:
        raise ScenarioError(f"simulation.loop_rate_hz: {rate:g} Hz does not give a whole-"
                            "nanosecond step (use e.g. 50, 100, 200, 250, 400, 500, 1000)")
    sample_steps(scenario)
    control = scenario.control
    if control.authority_error_deg is not None and (
            control.law not in ("hdi", "indi") or control.pseudo_input != "pd"):
        raise ScenarioError(f"control.authority_error_deg: {control.authority_error_deg:g} needs "
                            f"control.law hdi or indi with pseudo_input pd (got "
                            f"{control.law}, {control.pseudo_input}); set it null")
    if not control.roll_reserve_deg < control.command_limit_deg:
        raise ScenarioError(f"control.roll_reserve_deg: {control.roll_reserve_deg:g} deg must be "
                            f"below control.command_limit_deg ({control.command_limit_deg:g} deg)")
    if scenario.actuators.initial_deflection == "trim" and scenario.plant.model != "sixdof":
        raise ScenarioError(f"actuators.initial_deflection: trim is the moment trim of the 6-DOF "
                            f"airframe at plant.initial; plant.model {scenario.plant.model} "
                            "needs zero")
    if scenario.plant.model != "sixdof":
        changed = [path for path, value, neutral in _truth_vehicle_fields(scenario.truth)
                   if value != neutral]
        if changed:
            raise ScenarioError(f"{changed[0]}: {scenario.plant.model} plant has no vehicle "
                                "dispersions (truth.aero, mass, inertia and CG apply to "
                                "plant.model sixdof); leave them neutral")


def _truth_vehicle_fields(truth: Section):
    """(path, value, neutral value) of the truth fields that disperse the vehicle."""
    for name in truth.aero:
        yield f"truth.aero.{name}.scale", truth.aero[name].scale, 1.0
        yield f"truth.aero.{name}.offset", truth.aero[name].offset, 0.0
    yield "truth.mass_scale", truth.mass_scale, 1.0
    for axis in truth.inertia_scale:
        yield f"truth.inertia_scale.{axis}", truth.inertia_scale[axis], 1.0
    yield "truth.ixz_offset_kgm2", truth.ixz_offset_kgm2, 0.0
    for axis in truth.cg_offset_m:
        yield f"truth.cg_offset_m.{axis}", truth.cg_offset_m[axis], 0.0


def load_scenario(path=None, overrides=()) -> Scenario:
    """Load, merge (`extends`), override and validate a scenario; None = the default file."""
    source = Path(path) if path else DEFAULT_SCENARIO
    data = _read(source)
    for override in overrides:
        apply_override(data, override)
    section = _build(SCHEMA, data, "")
    _check_consistency(section)
    return Scenario(section._values, source.resolve(), tuple(overrides))


def scenario_from_dict(data: dict, source=None) -> Scenario:
    """Validate an in-memory scenario dict (tests, tools)."""
    section = _build(SCHEMA, copy.deepcopy(data), "")
    _check_consistency(section)
    return Scenario(section._values, Path(source or DEFAULT_SCENARIO).resolve(), ())


def scenario_text(scenario: Scenario) -> str:
    """The resolved scenario as YAML (stored with every recording)."""
    header = f"# resolved from {scenario.source}"
    if scenario.overrides:
        header += f" with overrides {list(scenario.overrides)}"
    return header + "\n" + yaml.safe_dump(scenario.to_dict(), sort_keys=False)
