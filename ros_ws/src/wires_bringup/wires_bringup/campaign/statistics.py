"""Campaign statistics (summary.json): success rate with its Wilson interval, miss-distance
percentiles, CEP, the landing points' 3-sigma ellipse, failures per criterion, throughput and
the rank correlation of the miss distance with each dispersed input."""
from __future__ import annotations

from collections import Counter
import math

import numpy as np
from scipy.stats import spearmanr

from wires_bringup.campaign.results import outcome
from wires_bringup.campaign.spec import CRITERIA, ERROR, CampaignSpec

Z95 = 1.959963984540054           # two-sided 95 % normal quantile
ELLIPSE_SIGMAS = 3.0
ELLIPSE_CONTAINMENT = 1.0 - math.exp(-ELLIPSE_SIGMAS**2 / 2.0)   # 2-D Gaussian: 98.9 %


def wilson_interval(successes: int, n: int, z: float = Z95) -> list:
    """Wilson score interval of a binomial proportion (Wilson 1927; Brown, Cai & DasGupta
    2001, eq. 4): sound at small n and at rates near 0 or 1, unlike the normal interval."""
    if n == 0:
        return [0.0, 1.0]
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [max(0.0, centre - half), min(1.0, centre + half)]


def flown(records) -> list:
    """Records of the runs that produced a summary (not `error`), by index."""
    return [r for r in sorted(records, key=lambda r: r["index"])
            if not r.get("error") and r["summary"] is not None]


def landing_offsets(records) -> np.ndarray:
    """(n, 2) landing points [north, east] relative to the target [m], runs with a final fix."""
    points = [np.subtract(r["summary"]["final_north_east_m"], r["summary"]["target_north_east_m"])
              for r in flown(records) if r["summary"].get("final_north_east_m") is not None]
    return np.array(points, dtype=float).reshape(-1, 2)


def ellipse(points: np.ndarray, sigmas: float = ELLIPSE_SIGMAS) -> dict | None:
    """The sigmas-sigma ellipse of 2-D points [north, east]: centre (mean), semi-axes
    sigmas * sqrt(eigenvalues of the covariance) and the major axis's azimuth from north."""
    if len(points) < 3:
        return None
    centre = points.mean(axis=0)
    eigenvalues, vectors = np.linalg.eigh(np.cov(points.T))
    major = vectors[:, 1]
    return {"center_north_m": float(centre[0]), "center_east_m": float(centre[1]),
            "semi_major_m": float(sigmas * math.sqrt(max(eigenvalues[1], 0.0))),
            "semi_minor_m": float(sigmas * math.sqrt(max(eigenvalues[0], 0.0))),
            "major_axis_azimuth_deg": float(math.degrees(math.atan2(major[1], major[0])) % 180.0),
            "sigmas": sigmas, "containment_gaussian": ELLIPSE_CONTAINMENT}


def _numeric(value):
    if isinstance(value, bool):
        return float(value)
    return float(value) if isinstance(value, (int, float)) else None


def rank_correlations(records, fields, output="miss_distance_m") -> list:
    """[{field, rho, p_value}] Spearman rank correlation of `output` with each numeric dispersed
    field, strongest first (fields that did not vary are left out)."""
    runs = [r for r in flown(records) if r["summary"].get(output) is not None]
    result = []
    y = [r["summary"][output] for r in runs]
    for name in fields:
        x = [_numeric(r["values"][name]) for r in runs]
        if len(runs) < 3 or any(v is None for v in x) or len(set(x)) < 2 or len(set(y)) < 2:
            continue
        rho, p_value = spearmanr(x, y)
        result.append({"field": name, "rho": float(rho), "p_value": float(p_value)})
    return sorted(result, key=lambda item: -abs(item["rho"]))


def _percentiles(values) -> dict:
    if not len(values):
        return {key: None for key in ("median", "p90", "p99", "max", "mean")}
    values = np.asarray(values, dtype=float)
    return {"median": float(np.median(values)), "p90": float(np.percentile(values, 90)),
            "p99": float(np.percentile(values, 99)), "max": float(values.max()),
            "mean": float(values.mean())}


def campaign_summary(spec: CampaignSpec, records, throughput: dict, engine: str) -> dict:
    """summary.json of a campaign's finished runs."""
    records = sorted(records, key=lambda r: r["index"])
    outcomes = [outcome(r, spec.criteria) for r in records]
    successes = sum(1 for ok, _ in outcomes if ok)
    n = len(records)
    miss = [r["summary"]["miss_distance_m"] for r in flown(records)
            if r["summary"].get("miss_distance_m") is not None]
    radii = np.array(miss)         # the miss is the landing point's distance to the target
    checked = [c for c in CRITERIA if getattr(spec.criteria, c)] + [ERROR]
    failures = Counter(name for _, failed in outcomes for name in failed)
    reasons = Counter((r["summary"] or {}).get("terminated_reason", ERROR) if not r.get("error")
                      else ERROR for r in records)
    return {
        "campaign": str(spec.source.name), "description": spec.description, "engine": engine,
        "runs": n, "runs_requested": spec.runs, "successes": successes,
        "success_rate": successes / n if n else None,
        "success_rate_wilson95": wilson_interval(successes, n),
        "miss_distance_m": _percentiles(miss),
        # CEP about the target (the aim point): the radius holding 50 % / 90 % of the landings
        "cep50_m": float(np.percentile(radii, 50)) if radii.size else None,
        "cep90_m": float(np.percentile(radii, 90)) if radii.size else None,
        "landing_ellipse_3sigma": ellipse(landing_offsets(records)),
        "failures": {name: failures.get(name, 0) for name in checked},
        "terminated_reason": dict(sorted(reasons.items())),
        "criteria": spec.criteria.to_dict(),
        "throughput": throughput,
        "rank_correlation_miss": rank_correlations(records, list(spec.dispersions)),
    }
