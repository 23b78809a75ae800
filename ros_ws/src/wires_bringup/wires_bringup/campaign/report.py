"""report.md of a campaign with its figures (PNG): the landing points around the target with
the CEP circles and the 3-sigma ellipse, the miss-distance CDF, the miss against the most
influential dispersed inputs (Spearman rank correlation) and the worst runs with their rerun
command."""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402
import numpy as np  # noqa: E402

from wires_bringup.campaign.results import outcome  # noqa: E402
from wires_bringup.campaign.statistics import flown, landing_offsets  # noqa: E402

INFLUENTIAL_INPUTS = 4
WORST_RUNS = 10


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_landing(spec, records, summary, path):
    points = landing_offsets(records)
    ok = np.array([outcome(r, spec.criteria)[0] for r in flown(records)
                   if r["summary"].get("final_north_east_m") is not None], dtype=bool)
    fig, ax = plt.subplots(figsize=(7.5, 7))
    ax.plot(0.0, 0.0, "*", ms=16, color="0.3", label="target")
    if len(points):          # over the target marker: a landing close to it stays visible
        ax.plot(points[ok, 1], points[ok, 0], "o", ms=4, color="C0", label="success")
        ax.plot(points[~ok, 1], points[~ok, 0], "x", ms=6, color="C3", label="failed")
    for key, style in (("cep50_m", "-"), ("cep90_m", "--")):
        radius = summary.get(key)
        if radius:
            ax.add_patch(Circle((0.0, 0.0), radius, fill=False, ls=style, color="C1",
                                label=f"{key[:5].upper()} {radius:.0f} m"))
    ellipse = summary.get("landing_ellipse_3sigma")
    if ellipse:
        # matplotlib's angle is counter-clockwise from the +x (east) axis; the azimuth is
        # clockwise from north: angle = 90 deg - azimuth
        ax.add_patch(Ellipse((ellipse["center_east_m"], ellipse["center_north_m"]),
                             2 * ellipse["semi_major_m"], 2 * ellipse["semi_minor_m"],
                             angle=90.0 - ellipse["major_axis_azimuth_deg"], fill=False,
                             color="C2", lw=1.5, label="3-sigma ellipse"))
    ax.set(xlabel="east of target [m]", ylabel="north of target [m]",
           title=f"Landing points ({len(points)} runs)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.grid(True)
    ax.legend(loc="best", fontsize=8)
    _save(fig, path)


def plot_miss_cdf(spec, summary, records, path):
    miss = np.sort([r["summary"]["miss_distance_m"] for r in flown(records)
                    if r["summary"].get("miss_distance_m") is not None])
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    if miss.size:
        ax.step(np.concatenate([[miss[0]], miss]), np.arange(miss.size + 1) / miss.size,
                where="post", color="C0")
        stats = summary["miss_distance_m"]
        for key, color in (("median", "C1"), ("p90", "C2"), ("p99", "C4")):
            ax.axvline(stats[key], color=color, ls=":", label=f"{key} {stats[key]:.0f} m")
    if spec.criteria.miss_distance_m:
        ax.axvline(spec.criteria.miss_distance_m, color="C3", label="criterion")
    ax.set(xlabel="miss distance [m]", ylabel="fraction of runs", ylim=(0, 1.02),
           title="Miss-distance CDF")
    ax.grid(True)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_influence(summary, records, path) -> bool:
    top = summary["rank_correlation_miss"][:INFLUENTIAL_INPUTS]
    if not top:
        return False
    runs = [r for r in flown(records) if r["summary"].get("miss_distance_m") is not None]
    cols = min(2, len(top))
    rows = math.ceil(len(top) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.8 * rows), squeeze=False)
    for ax, item in zip(axes.flat, top):
        x = [float(r["values"][item["field"]]) for r in runs]
        ax.plot(x, [r["summary"]["miss_distance_m"] for r in runs], "o", ms=4)
        ax.set(xlabel=item["field"], ylabel="miss distance [m]",
               title=f"Spearman rho = {item['rho']:+.2f}")
        ax.grid(True)
    for ax in list(axes.flat)[len(top):]:
        ax.set_visible(False)
    _save(fig, path)
    return True


def _fmt(value, digits=1):
    return "-" if value is None else f"{value:.{digits}f}"


def _worst(spec, records) -> list:
    """Errors first, then failed runs, then by miss distance, largest first."""
    def key(r):
        miss = (r["summary"] or {}).get("miss_distance_m") if not r.get("error") else None
        return (0 if r.get("error") else 1, outcome(r, spec.criteria)[0],
                -(miss if miss is not None else math.inf))
    return sorted(records, key=key)[:WORST_RUNS]


def write_report(out_dir: Path, spec, records, summary):
    """report.md and its PNG figures in out_dir."""
    plot_landing(spec, records, summary, out_dir / "landing.png")
    plot_miss_cdf(spec, summary, records, out_dir / "miss_cdf.png")
    influence = plot_influence(summary, records, out_dir / "miss_vs_inputs.png")
    miss, rate = summary["miss_distance_m"], summary["success_rate"]
    low, high = summary["success_rate_wilson95"]
    throughput = summary["throughput"]
    lines = [f"# Campaign {summary['campaign']}", "", summary["description"] or "",
             "", f"Base scenario `{spec.scenario_file.name}`, seed {spec.seed}, "
             f"{summary['runs']} of {summary['runs_requested']} runs, engine {summary['engine']}.",
             "", "| figure | value |", "|---|---|",
             f"| success rate | {_fmt(None if rate is None else 100 * rate)} % "
             f"(95 % Wilson {100 * low:.1f} .. {100 * high:.1f} %) |",
             f"| miss median / P90 / P99 / max | {_fmt(miss['median'])} / {_fmt(miss['p90'])} / "
             f"{_fmt(miss['p99'])} / {_fmt(miss['max'])} m |",
             f"| CEP50 / CEP90 (about the target) | {_fmt(summary['cep50_m'])} / "
             f"{_fmt(summary['cep90_m'])} m |"]
    ellipse = summary["landing_ellipse_3sigma"]
    if ellipse:
        lines.append(f"| 3-sigma ellipse | centre {ellipse['center_north_m']:.0f} m N, "
                     f"{ellipse['center_east_m']:.0f} m E; semi-axes {ellipse['semi_major_m']:.0f}"
                     f" x {ellipse['semi_minor_m']:.0f} m, major axis at "
                     f"{ellipse['major_axis_azimuth_deg']:.0f} deg |")
    lines += ["| failures per criterion | " + ", ".join(
                  f"{k} {v}" for k, v in summary["failures"].items()) + " |",
              f"| throughput | {_fmt(throughput.get('flights_per_hour'))} flights/h "
              f"({throughput['flights']} flights, {throughput['workers']} workers) |", "",
              "![landing points](landing.png)", "", "![miss CDF](miss_cdf.png)", ""]
    if influence:
        lines += ["## Most influential inputs (Spearman rank correlation with the miss)", "",
                  "![miss against inputs](miss_vs_inputs.png)", "",
                  f"p: two-sided p-value of rho = 0 over {len(flown(records))} runs; among "
                  f"{len(spec.dispersions)} inputs some reach p < 0.05 by chance alone.", "",
                  "| input | rho | p |",
                  "|---|---|---|"]
        lines += [f"| `{c['field']}` | {c['rho']:+.3f} | {c['p_value']:.3g} |"
                  for c in summary["rank_correlation_miss"]]
        lines.append("")
    lines += ["## Worst runs", "", "| run | outcome | miss [m] | heading error [deg] | "
              "max n | rerun |", "|---|---|---|---|---|---|"]
    for r in _worst(spec, records):
        s = r["summary"] if not r.get("error") else {}
        ok, failed = outcome(r, spec.criteria)
        what = r["error"].replace("|", "\\|") if r.get("error") else (
            "success" if ok else ", ".join(failed))
        heading = (s or {}).get("final_heading_error_deg")
        lines.append(f"| {r['index']} | {what} | {_fmt((s or {}).get('miss_distance_m'))} | "
                     f"{_fmt(heading)} | {_fmt((s or {}).get('max_load_factor'), 2)} | "
                     f"`./scripts/fly --scenario {out_dir / 'runs' / str(r['index'])}"
                     f"/scenario.yaml` |")
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")
