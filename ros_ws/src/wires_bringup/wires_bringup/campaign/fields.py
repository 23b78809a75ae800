"""Which scenario fields a campaign may disperse (one rule, data below) and how to reach them.

A field path is the scenario's dotted path, list entries indexed: `plant.initial.altitude_m`,
`truth.aero.CL.scale`, `environment.gusts[0].amplitude_mps`. Ranges, types and units come from
the scenario schema (`wires_msgs.scenario.SCHEMA`), never from a second table.
"""
from __future__ import annotations

import re

from wires_msgs.scenario import SCHEMA, Choice, Flag, ListOf, Number


class CampaignError(ValueError):
    """A campaign file that cannot run (the message names the field)."""


# What a G&C engineer disperses: the truth (vehicle, aero, servos), the initial state, the
# environment (steady wind, gusts, turbulence and its seed), what the guidance believes of the
# wind, the GA's own seed and the time of a scheduled servo failure. Not the loop rate, the
# flight software's design (control, guidance tuning), file paths or the recording.
# '*' is one path element, '**' any number of them, '[]' every entry of a list.
DISPERSIBLE = (
    "plant.initial.*",
    "environment.wind.*",
    "environment.gusts[].*",
    "environment.turbulence.*",
    "truth.**",
    "guidance.wind_model.*",
    "guidance.seed",
    "actuators.failures[].time_s",
)
DISPERSIBLE_KINDS = (Number, Choice, Flag)     # leaf types a distribution can produce

_ELEMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def parse_path(path: str) -> list:
    """[(key, index or None), ...] of a field path; CampaignError when malformed."""
    if not isinstance(path, str) or not path:
        raise CampaignError(f"{path!r}: a field path is a dotted string")
    elements = []
    for part in path.split("."):
        match = _ELEMENT.match(part)
        if not match:
            raise CampaignError(f"{path}: malformed field path (element {part!r})")
        key, index = match.groups()
        elements.append((key, None if index is None else int(index)))
    return elements


def _pattern_regex(pattern: str) -> re.Pattern:
    parts = []
    for element in pattern.split("."):
        if element == "**":
            parts.append(r"[^.]+(?:\.[^.]+)*")
        else:
            parts.append(re.escape(element).replace(r"\[\]", r"\[\d+\]").replace(r"\*", r"[^.]+"))
    return re.compile("^" + r"\.".join(parts) + "$")


_DISPERSIBLE_RE = tuple(_pattern_regex(p) for p in DISPERSIBLE)


def field_spec(path: str):
    """The schema specification (Number, Choice, Flag) of a dispersible field path; a
    CampaignError naming the path when it is unknown or not dispersible."""
    spec = SCHEMA
    elements = parse_path(path)
    for depth, (key, index) in enumerate(elements):
        here = ".".join(f"{k}" + (f"[{i}]" if i is not None else "")
                        for k, i in elements[:depth + 1])
        if not isinstance(spec, dict) or key not in spec:
            raise CampaignError(f"{path}: unknown field ({here} is not in the scenario schema)")
        spec = spec[key]
        if isinstance(spec, ListOf):
            if index is None:
                raise CampaignError(f"{path}: {here} is a list; name an entry, e.g. {here}[0]")
            spec = spec.schema
        elif index is not None:
            raise CampaignError(f"{path}: {here} is not a list")
    if isinstance(spec, dict):
        raise CampaignError(f"{path}: is a section; disperse one of its fields")
    if not any(regex.match(path) for regex in _DISPERSIBLE_RE) \
            or not isinstance(spec, DISPERSIBLE_KINDS):
        raise CampaignError(f"{path}: not dispersible (dispersible: {', '.join(DISPERSIBLE)}; "
                            "numbers, choices and flags only)")
    return spec


def _walk(data: dict, path: str, create: bool):
    node = data
    elements = parse_path(path)
    for depth, (key, index) in enumerate(elements):
        last = depth == len(elements) - 1
        if index is None and last:
            return node, key
        if key not in node:
            if not create:
                raise CampaignError(f"{path}: {key} missing in the base scenario")
            node[key] = {}
        node = node[key]
        if index is not None:
            if not isinstance(node, list) or index >= len(node):
                size = len(node) if isinstance(node, list) else 0
                raise CampaignError(f"{path}: the base scenario's {key} has {size} entries")
            if last:
                return node, index
            node = node[index]
    raise CampaignError(f"{path}: empty path")


def get_value(data: dict, path: str):
    """The value at a field path in a raw scenario dict."""
    node, key = _walk(data, path, create=False)
    try:
        return node[key]
    except (KeyError, TypeError):
        raise CampaignError(f"{path}: missing in the base scenario") from None


def set_value(data: dict, path: str, value):
    """Set the value at a field path in a raw scenario dict (sections created as needed)."""
    node, key = _walk(data, path, create=True)
    node[key] = value
