"""The campaign file: base scenario, fixed settings, dispersions, seed, runs, success criteria.

    scenario: return_flight.yaml        # base scenario (relative to the campaign file)
    set: {simulation.duration_s: 60}    # fixed overrides of the base (any scenario field)
    seed: 12                            # every run's draws follow from (seed, run index)
    runs: 200
    run_timeout_s: 900                  # wall time after which a run is stopped as `error`
    dispersions:                        # field path -> distribution (distributions.py)
      truth.aero.CL.scale: {dist: normal, sigma: 0.10, clip: [0.7, 1.3]}
    criteria:                           # a run succeeds when it meets every one given
      miss_distance_m: 500.0            # [m] at most
      final_heading_error_deg: 10.0     # [deg] |error| at most
      max_load_factor: 3.0              # [-] at most
      no_divergence: true               # terminated_reason is not `diverged`

Anything wrong is a CampaignError naming the field, raised before any flight.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from wires_bringup.campaign.distributions import parse_distribution
from wires_bringup.campaign.fields import CampaignError, field_spec, get_value, set_value
from wires_msgs.scenario import SCHEMA, ScenarioError, Text, load_scenario, scenario_from_dict

CRITERIA = ("miss_distance_m", "final_heading_error_deg", "max_load_factor", "no_divergence")
ERROR = "error"             # the failure of a run that crashed or timed out
TOP_KEYS = ("description", "scenario", "set", "seed", "runs", "run_timeout_s", "dispersions",
            "criteria")
DEFAULT_RUN_TIMEOUT_S = 1800.0
MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class Criteria:
    miss_distance_m: float | None = None
    final_heading_error_deg: float | None = None
    max_load_factor: float | None = None
    no_divergence: bool = False

    def failures(self, summary: dict | None) -> list:
        """Names of the criteria a run's summary fails (['error'] for a run without one)."""
        if summary is None or summary.get("terminated_reason") == ERROR:
            return [ERROR]
        failed = []
        for name in ("miss_distance_m", "final_heading_error_deg", "max_load_factor"):
            limit, value = getattr(self, name), summary.get(name)
            if limit is not None and (value is None or abs(value) > limit):
                failed.append(name)
        if self.no_divergence and summary.get("terminated_reason") == "diverged":
            failed.append("no_divergence")
        return failed

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in CRITERIA}


@dataclass(frozen=True)
class CampaignSpec:
    source: Path              # the campaign file
    description: str
    scenario_file: Path       # the base scenario
    fixed: dict               # field path -> value (the `set` section)
    seed: int
    runs: int
    run_timeout_s: float
    dispersions: dict         # field path -> distribution
    criteria: Criteria
    base: dict                # the resolved base scenario with `set` applied (file paths absolute)
    raw: dict                 # the campaign file's mapping (with runs as resolved)

    def resolved(self) -> dict:
        """campaign.yaml of the output folder: the file as run, paths absolute."""
        return {**self.raw, "scenario": str(self.scenario_file), "runs": self.runs,
                "seed": self.seed, "run_timeout_s": self.run_timeout_s,
                "criteria": self.criteria.to_dict()}


def _integer(where, value, low, high) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise CampaignError(f"{where}: {value!r} is not an integer in [{low}, {high}]")
    return value


def _positive(where, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or value == float("inf"):
        raise CampaignError(f"{where}: {value!r} must be a number > 0")
    return float(value)


def _first_unknown(data: dict, allowed) -> str:
    """The first key of `data` (sorted) not in `allowed`, or '' when there is none."""
    unknown = sorted(set(data) - set(allowed))
    return unknown[0] if unknown else ""


def _criteria(data) -> Criteria:
    if data is None:
        return Criteria()
    if not isinstance(data, dict):
        raise CampaignError(f"criteria: expected a mapping, got {data!r}")
    unknown = _first_unknown(data, CRITERIA)
    if unknown:
        raise CampaignError(f"criteria.{unknown}: unknown criterion (allowed: "
                            f"{', '.join(CRITERIA)})")
    values = {}
    for name in CRITERIA[:3]:
        if data.get(name) is not None:
            values[name] = _positive(f"criteria.{name}", data[name])
    if "no_divergence" in data:
        if not isinstance(data["no_divergence"], bool):
            raise CampaignError(f"criteria.no_divergence: {data['no_divergence']!r} is not "
                                "true/false")
        values["no_divergence"] = data["no_divergence"]
    return Criteria(**values)


def _absolute_paths(scenario, data: dict, schema=SCHEMA, node=None):
    """File fields ('' = shipped) made absolute, so a run's scenario file can live anywhere."""
    node = data if node is None else node
    for key, spec in schema.items():
        if isinstance(spec, dict):
            _absolute_paths(scenario, data, spec, node[key])
        elif isinstance(spec, Text) and node[key]:
            node[key] = str(scenario.resolve_path(node[key]))


def _base_scenario(source: Path, data: dict) -> tuple:
    name = data.get("scenario")
    if not isinstance(name, str) or not name:
        raise CampaignError("scenario: missing (the base scenario file, relative to the "
                            "campaign file)")
    path = (source.parent / name).resolve()
    try:
        scenario = load_scenario(path)
    except (ScenarioError, FileNotFoundError) as error:
        raise CampaignError(f"scenario: {path.name}: {error}") from None
    base = scenario.to_dict()
    _absolute_paths(scenario, base)
    fixed = data.get("set") or {}
    if not isinstance(fixed, dict):
        raise CampaignError(f"set: expected a mapping of field paths to values, got {fixed!r}")
    for key, value in fixed.items():
        set_value(base, str(key), value)
    try:
        scenario_from_dict(base, path)
    except ScenarioError as error:
        raise CampaignError(f"set: {error}") from None
    return path, dict(fixed), base


def parse_campaign(data, source: Path, runs=None) -> CampaignSpec:
    """Validate a campaign mapping (`runs` overrides the file's run count)."""
    if not isinstance(data, dict):
        raise CampaignError(f"campaign file {source}: top level must be a mapping")
    unknown = _first_unknown(data, TOP_KEYS)
    if unknown:
        raise CampaignError(f"{unknown}: unknown campaign field "
                            f"(allowed: {', '.join(TOP_KEYS)})")
    scenario_file, fixed, base = _base_scenario(source, data)
    seed = _integer("seed", data.get("seed"), 0, MAX_SEED)
    run_count = _integer("runs", data.get("runs") if runs is None else runs, 1, 10**7)
    timeout = _positive("run_timeout_s", data.get("run_timeout_s", DEFAULT_RUN_TIMEOUT_S))
    entries = data.get("dispersions")
    if not isinstance(entries, dict) or not entries:
        raise CampaignError("dispersions: expected a mapping of field paths to distributions")
    dispersions = {}
    for path, entry in entries.items():
        path = str(path)
        if path in fixed:
            raise CampaignError(f"dispersions.{path}: also fixed in set")
        spec = field_spec(path)
        dispersions[path] = parse_distribution(entry, path, spec, get_value(base, path))
    raw = {**data, "runs": run_count}
    return CampaignSpec(source=source.resolve(), description=str(data.get("description", "")),
                        scenario_file=scenario_file, fixed=fixed, seed=seed, runs=run_count,
                        run_timeout_s=timeout, dispersions=dispersions,
                        criteria=_criteria(data.get("criteria")), base=base, raw=raw)


def load_campaign(path, runs=None) -> CampaignSpec:
    """Read and validate a campaign file."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise CampaignError(f"campaign file {path}: {error.strerror}") from None
    except yaml.YAMLError as error:
        raise CampaignError(f"campaign file {path}: invalid YAML ({error})") from None
    return parse_campaign(data, path, runs)
