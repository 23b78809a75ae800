"""Run i of a campaign: its seed, its dispersed values and its scenario, from (seed, i) alone.

Every field draws from its own stream, numpy's SeedSequence of (run seed, CRC-32 of the field
path), so adding or removing a dispersion leaves the other fields' draws unchanged, and run i's
values do not depend on the run count or on which runs were flown before.
"""
from __future__ import annotations

import copy
import zlib

import numpy as np
import yaml

from wires_bringup.campaign.fields import CampaignError, set_value
from wires_bringup.campaign.spec import CampaignSpec
from wires_msgs.scenario import ScenarioError, scenario_from_dict

_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)     # libyaml: 5x faster, same text


def run_seed(campaign_seed: int, index: int) -> int:
    """The 32-bit seed of run `index` (column `seed` of runs.csv)."""
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1)[0])


def draw_values(spec: CampaignSpec, index: int) -> dict:
    """{field path: value} of run `index`, in the campaign file's order."""
    seed = run_seed(spec.seed, index)
    values = {}
    for path, distribution in spec.dispersions.items():
        rng = np.random.default_rng([seed, zlib.crc32(path.encode())])
        values[path] = distribution.draw(rng, index)
    return values


def run_scenario_data(spec: CampaignSpec, values: dict) -> dict:
    """The raw scenario of a run: the base with the run's values, validated as a whole."""
    data = copy.deepcopy(spec.base)
    for path, value in values.items():
        set_value(data, path, value)
    try:
        scenario_from_dict(data, spec.scenario_file)
    except ScenarioError as error:
        raise CampaignError(f"dispersions: {error} ({', '.join(values)} as drawn)") from None
    return data


def run_scenario_text(spec: CampaignSpec, index: int, values: dict) -> str:
    """runs/<i>/scenario.yaml: a complete scenario (no `extends`) that `fly` flies as is."""
    header = (f"# campaign {spec.source.name}, run {index} (campaign seed {spec.seed}, run seed "
              f"{run_seed(spec.seed, index)}); base {spec.scenario_file.name}\n"
              + "".join(f"#   {path}: {value!r}\n" for path, value in values.items()))
    return header + yaml.dump(run_scenario_data(spec, values), Dumper=_DUMPER, sort_keys=False)


def plan_runs(spec: CampaignSpec) -> list:
    """[(index, run seed, values, scenario text)] of every run, each validated: a campaign
    whose draws break the schema fails here, before any flight."""
    plan = []
    for index in range(spec.runs):
        values = draw_values(spec, index)
        plan.append((index, run_seed(spec.seed, index), values,
                     run_scenario_text(spec, index, values)))
    return plan
