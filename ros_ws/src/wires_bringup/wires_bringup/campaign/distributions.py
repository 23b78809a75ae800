"""The distributions a campaign draws a field from, checked against the field's schema range.

    normal:  {dist: normal, sigma: S, clip: [LOW, HIGH], mean: M}   truncated at the clip
             (inverse CDF, no rejection loop); mean defaults to the base scenario's value
    uniform: {dist: uniform, low: A, high: B}    integers inclusive on integer fields
    choice:  {dist: choice, values: [...], weights: [...]}   weights optional (equal)
    list:    {dist: list, values: [...]}         run i takes values[i mod len]
"""
from __future__ import annotations

from dataclasses import dataclass
import math

from scipy.special import ndtr, ndtri

from wires_bringup.campaign.fields import CampaignError
from wires_msgs.scenario import Choice, Number, ScenarioError


@dataclass(frozen=True)
class Normal:
    mean: float
    sigma: float
    clip: tuple

    def draw(self, rng, index):
        low, high = ((c - self.mean) / self.sigma for c in self.clip)
        a, b = ndtr(low), ndtr(high)
        return float(min(max(self.mean + self.sigma * ndtri(a + rng.random() * (b - a)),
                             self.clip[0]), self.clip[1]))


@dataclass(frozen=True)
class Uniform:
    low: float
    high: float
    integer: bool

    def draw(self, rng, index):
        if self.integer:
            return int(rng.integers(self.low, self.high, endpoint=True))
        return float(self.low + (self.high - self.low) * rng.random())


@dataclass(frozen=True)
class Pick:
    """choice (random, weighted) or list (values[index mod len])."""
    values: tuple
    weights: tuple | None      # None: list

    def draw(self, rng, index):
        if self.weights is None:
            return self.values[index % len(self.values)]
        return self.values[int(rng.choice(len(self.values), p=self.weights))]


PARAMETERS = {"normal": ({"sigma", "clip"}, {"mean"}), "uniform": ({"low", "high"}, set()),
              "choice": ({"values"}, {"weights"}), "list": ({"values"}, set())}


def _number(where, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CampaignError(f"{where}: {value!r} is not a finite number")
    return float(value)


def _in_range(spec, where, value):
    """value checked (and typed) by the field's schema specification."""
    try:
        return spec.check(where, value)
    except ScenarioError as error:
        raise CampaignError(f"{error} (the field's range)") from None


def parse_distribution(entry, path: str, spec, base_value):
    """A distribution of field `path` (schema `spec`) from its campaign-file entry."""
    where = f"dispersions.{path}"
    if not isinstance(entry, dict) or "dist" not in entry:
        raise CampaignError(f"{where}: expected a mapping with dist: "
                            f"{' | '.join(PARAMETERS)}, got {entry!r}")
    kind = entry["dist"]
    if kind not in PARAMETERS:
        raise CampaignError(f"{where}.dist: {kind!r} not one of {list(PARAMETERS)}")
    required, optional = PARAMETERS[kind]
    given = set(entry) - {"dist"}
    if given - required - optional:
        raise CampaignError(f"{where}: unknown parameter(s) {sorted(given - required - optional)} "
                            f"of {kind} (allowed: {sorted(required | optional)})")
    if required - given:
        raise CampaignError(f"{where}: {kind} needs {sorted(required - given)}")
    numeric = isinstance(spec, Number)
    if kind in ("normal", "uniform") and not numeric:
        raise CampaignError(f"{where}.dist: {kind} needs a number field; {path} takes "
                            f"{list(spec.choices) if isinstance(spec, Choice) else 'true/false'}"
                            " (use choice or list)")
    if kind == "normal":
        return _normal(entry, where, path, spec, base_value)
    if kind == "uniform":
        low, high = (_in_range(spec, f"{where}.{k}", _number(f"{where}.{k}", entry[k]))
                     for k in ("low", "high"))
        if not low < high:
            raise CampaignError(f"{where}: low {low!r} must be below high {high!r}")
        return Uniform(low, high, spec.integer)
    values = entry["values"]
    if not isinstance(values, list) or not values:
        raise CampaignError(f"{where}.values: expected a non-empty list, got {values!r}")
    values = tuple(_in_range(spec, f"{where}.values[{i}]", v) for i, v in enumerate(values))
    if kind == "list":
        return Pick(values, None)
    return Pick(values, _weights(entry.get("weights"), len(values), f"{where}.weights"))


def _normal(entry, where, path, spec, base_value) -> Normal:
    if spec.integer:
        raise CampaignError(f"{where}.dist: normal on the integer field {path}; use uniform, "
                            "choice or list")
    sigma = _number(f"{where}.sigma", entry["sigma"])
    if sigma <= 0.0:
        raise CampaignError(f"{where}.sigma: {sigma!r} must be > 0")
    mean = entry.get("mean", base_value)
    if mean is None:
        raise CampaignError(f"{where}.mean: the base scenario's value is null; give a mean")
    mean = _in_range(spec, f"{where}.mean", _number(f"{where}.mean", mean))
    clip = entry["clip"]
    if not isinstance(clip, list) or len(clip) != 2:
        raise CampaignError(f"{where}.clip: expected [low, high], got {clip!r}")
    clip = tuple(_in_range(spec, f"{where}.clip[{i}]", _number(f"{where}.clip[{i}]", c))
                 for i, c in enumerate(clip))
    if not clip[0] <= mean <= clip[1] or clip[0] == clip[1]:
        raise CampaignError(f"{where}.clip: {list(clip)} must contain the mean {mean!r} "
                            "and have low < high")
    return Normal(mean, sigma, clip)


def _weights(weights, count, where):
    if weights is None:
        return tuple([1.0 / count] * count)
    if not isinstance(weights, list) or len(weights) != count:
        raise CampaignError(f"{where}: expected {count} weights, got {weights!r}")
    weights = [_number(f"{where}[{i}]", w) for i, w in enumerate(weights)]
    if min(weights) < 0.0 or sum(weights) <= 0.0:
        raise CampaignError(f"{where}: weights must be >= 0 with a positive sum")
    total = sum(weights)
    return tuple(w / total for w in weights)


