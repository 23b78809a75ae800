"""What the physics allows from a glide state, found without the guidance's GA (issue 15).

The glide is the guidance's own point-mass model (point_mass.PointMassModel: (C-1) corrected,
trimmed polar, alpha schedule, steady wind profile plus a constant wind such as a sustained
draft), the one source of those equations. The bank program is not the GA's Fourier series: a
piecewise-linear bank through `nodes` values spread evenly over the straight glide's duration
(held after the last node), |bank| <= bank limit. The search is not evolutionary: a dense sweep
(one-turn programs "bank phi for tau seconds, then wings level" and a Sobol set of programs)
picks the starts, and a bounded Levenberg-Marquardt on the landing residuals refines them, all
starts in one population glide per iteration:
- `best`: the smallest miss, any landing heading;
- `best_with_heading`: the smallest miss with |heading error| <= the heading tolerance (the
  heading enters as a residual beyond heading_margin (0.8) x the tolerance, its weight raised step by step).
The footprint is the outer boundary of the one-turn programs' landing points (the farthest
landing per bearing from the start: the max-range family of a single turn), an inner bound of
the true footprint.
"""
import dataclasses
import math

import numpy as np

from wires_guidance.genetic import Target, wrap_angle
from wires_guidance.node_program import NodeProgram
from wires_guidance.point_mass import CHI, EAST, H, NORTH, AlphaSchedule, GlideState

TURN_FRACTIONS = (-1.0, -0.75, -0.5, -0.25, 0.25, 0.5, 0.75, 1.0)   # one-turn banks / limit
TURN_TIMES = 48                 # turn durations per bank, up to the straight glide's duration
SOBOL_LOG2 = 10                 # 2^10 Sobol programs in the sweep (unscrambled: deterministic)
FOOTPRINT_BEARINGS = 72         # bearing bins of the footprint boundary (5 deg)
DIFFERENCE_STEP = 1.0e-3        # forward-difference step of the node values (fraction of the limit)
HEADING_WEIGHTS = (0.03, 0.3, 3.0)   # [km/deg] heading residual weights, raised in turn
DAMPING_FACTORS = np.array([0.1, 1.0, 10.0, 100.0])   # trial dampings per LM iteration


@dataclasses.dataclass(frozen=True)
class ReachProblem:
    """A reach question: from `state` to `target` with the model's wind plus `wind_bias_ned`."""
    model: object                  # point_mass.PointMassModel (steady wind profile inside)
    schedule: AlphaSchedule
    state: GlideState
    target: Target
    bank_limit_rad: float
    heading_tolerance_rad: float
    reach_tolerance_m: float = 500.0
    wind_bias_ned: tuple = (0.0, 0.0, 0.0)
    terminal_altitude_m: float = 0.0
    step_s: float = 2.0
    bank_lag_s: float = 0.4
    max_time_s: float = 3000.0
    nodes: int = 12
    starts: int = 3                # LM starts per search (the sweep's best)
    iterations: int = 25           # LM iterations per weight
    heading_margin: float = 0.8    # the heading residual starts at this fraction of the tolerance

    def __post_init__(self):
        if not 0.0 < self.bank_limit_rad < 0.5 * math.pi:
            raise ValueError("bank_limit_rad must be within (0, pi/2)")
        if not 0.0 < self.heading_tolerance_rad < math.pi:
            raise ValueError("heading_tolerance_rad must be within (0, pi)")
        if not self.reach_tolerance_m > 0.0:
            raise ValueError("reach_tolerance_m must be > 0")
        for name, low, high in (("nodes", 2, 60), ("starts", 1, 20), ("iterations", 1, 1000)):
            value = getattr(self, name)
            if not (isinstance(value, int) and low <= value <= high):
                raise ValueError(f"{name} must be an integer within [{low}, {high}]")
        bias = np.asarray(self.wind_bias_ned, dtype=float)
        if bias.shape != (3,) or not np.all(np.isfinite(bias)):
            raise ValueError("wind_bias_ned must be a finite 3-vector")


class _Glides:
    """Landings of bank programs (rows: node values / bank limit) for one problem, counted."""

    def __init__(self, problem):
        self.problem = problem
        self.model = problem.model.with_wind_bias(problem.wind_bias_ned)
        self.program = NodeProgram(problem.bank_limit_rad, problem.nodes)
        self.evaluations = 0
        self.span_s = 1.0
        straight = self.run(np.zeros((1, problem.nodes)))
        if not straight.landed[0]:
            raise ValueError(f"the straight glide is still airborne after {problem.max_time_s} s")
        self.span_s = float(straight.landing_time_s[0])
        self.node_times_s = np.linspace(0.0, self.span_s, problem.nodes)

    def genes(self, programs):
        """NodeProgram genes of programs (rows: node values / bank limit) over this span."""
        return np.column_stack([programs, np.full(len(programs), self.span_s)])

    def run(self, programs, record=False):
        p = self.problem
        self.evaluations += programs.shape[0]
        return self.model.predict(
            p.state, self.program.bank_of_time(self.genes(programs)), p.schedule, p.step_s,
            population=programs.shape[0], terminal_altitude_m=p.terminal_altitude_m,
            max_time_s=p.max_time_s, bank_lag_s=p.bank_lag_s, record=record)

    def errors(self, programs):
        """(landing (2, N) [m], miss (N,) [m], heading error (N,) [rad]); inf / pi if not landed."""
        landing = self.run(programs)
        t = self.problem.target
        state = landing.landing_state
        ok = landing.landed & landing.valid
        miss = np.where(ok, np.hypot(state[NORTH] - t.north_m, state[EAST] - t.east_m), np.inf)
        heading = np.where(ok, wrap_angle(state[CHI] - t.heading_rad), math.pi)
        return np.where(ok, state[[NORTH, EAST]], np.nan), miss, heading

    def residuals(self, programs, weights):
        """Landing minus target (north, east) [km] and the heading error beyond
        heading_margin x the tolerance [deg] times each row's weight [km/deg]: (N, 3)."""
        landing, miss, heading = self.errors(programs)
        t = self.problem.target
        excess = np.maximum(np.degrees(np.abs(heading))
                            - self.problem.heading_margin
                            * math.degrees(self.problem.heading_tolerance_rad), 0.0)
        r = np.column_stack([(landing[0] - t.north_m) * 1e-3, (landing[1] - t.east_m) * 1e-3,
                             weights * excess])
        return np.where(np.isfinite(miss)[:, None], r, 1.0e3)


def _sweep(problem, node_times_s):
    """Programs of the dense sweep: (wings level and the one-turn programs, the Sobol set)."""
    nodes, span = problem.nodes, node_times_s[-1]
    turns = [np.clip((tau - node_times_s) / (span / (nodes - 1)) + 0.5, 0.0, 1.0) * fraction
             for fraction in TURN_FRACTIONS
             for tau in np.linspace(span / TURN_TIMES, span, TURN_TIMES)]
    from scipy.stats import qmc   # on use: the guidance node imports this module, rarely sweeps
    sobol = 2.0 * qmc.Sobol(nodes, scramble=False).random_base2(SOBOL_LOG2) - 1.0
    return np.vstack([np.zeros((1, nodes)), np.array(turns)]), sobol


def _refine(glides, programs, weights, iterations):
    """Bounded Levenberg-Marquardt (Marquardt-scaled, steps clipped to the bounds) on every row
    at once: per iteration one population glide for the forward-difference Jacobians and one
    for the trial steps (DAMPING_FACTORS). Returns the refined rows."""
    x = np.array(programs, dtype=float)
    count, nodes = x.shape
    damping = np.full(count, 1.0e-2)
    r = glides.residuals(x, weights)
    cost = np.sum(r * r, axis=1)
    for _ in range(iterations):
        steps = np.where(x + DIFFERENCE_STEP <= 1.0, DIFFERENCE_STEP, -DIFFERENCE_STEP)
        probes = (x[:, None, :] + steps[:, :, None] * np.eye(nodes)).reshape(-1, nodes)
        jacobian = (glides.residuals(probes, np.repeat(weights, nodes)).reshape(count, nodes, 3)
                    - r[:, None, :]) / steps[:, :, None]                      # (rows, K, 3)
        trials = np.empty((count, DAMPING_FACTORS.size, nodes))
        for row in range(count):
            scale = np.diag(np.sqrt(np.sum(jacobian[row] ** 2, axis=1)) + 1e-6)
            for f, factor in enumerate(DAMPING_FACTORS):
                system = np.vstack([jacobian[row].T, math.sqrt(damping[row] * factor) * scale])
                step = np.linalg.lstsq(system, np.concatenate([-r[row], np.zeros(nodes)]),
                                       rcond=None)[0]
                trials[row, f] = np.clip(x[row] + step, -1.0, 1.0)
        trial_r = glides.residuals(trials.reshape(-1, nodes),
                                   np.repeat(weights, DAMPING_FACTORS.size)).reshape(
            count, DAMPING_FACTORS.size, 3)
        trial_cost = np.sum(trial_r * trial_r, axis=2)
        pick = np.argmin(trial_cost, axis=1)
        improved = trial_cost[np.arange(count), pick] < cost * (1.0 - 1e-9)
        if not improved.any():
            break
        rows = np.flatnonzero(improved)
        x[rows], r[rows] = trials[rows, pick[rows]], trial_r[rows, pick[rows]]
        cost[rows] = trial_cost[rows, pick[rows]]
        damping = np.where(improved, damping * DAMPING_FACTORS[pick] * 0.3, damping * 10.0)
    return x


def _best(miss, heading, tolerance=None):
    """Index of the smallest miss; with a tolerance, among the rows meeting the heading (or the
    smallest heading error if none does)."""
    if tolerance is None:
        return int(np.argmin(miss))
    feasible = np.abs(heading) <= tolerance * (1.0 + 1e-9)
    return int(np.lexsort((np.where(feasible, miss, np.abs(heading)), ~feasible))[0])


def _footprint(landing, start):
    """Farthest landing per bearing bin around the start: (north [m], east [m]) arrays."""
    north, east = landing
    bearing = np.arctan2(east - start[1], north - start[0])
    distance = np.hypot(north - start[0], east - start[1])
    bins = np.floor((bearing + math.pi) / (2.0 * math.pi) * FOOTPRINT_BEARINGS).astype(int)
    far = [index[np.argmax(distance[index])] for b in range(FOOTPRINT_BEARINGS)
           if (index := np.flatnonzero((bins == b) & np.isfinite(distance))).size]
    return north[far], east[far]


def _program_result(glides, program, tolerance):
    p = glides.problem
    path = glides.run(program[None, :], record=True)
    _, miss, heading = glides.errors(program[None, :])
    return {"miss_m": float(miss[0]), "heading_error_deg": math.degrees(float(heading[0])),
            "heading_met": bool(abs(heading[0]) <= tolerance * (1.0 + 1e-9)),
            "landing_north_east_m": [float(path.landing_state[NORTH, 0]),
                                     float(path.landing_state[EAST, 0])],
            "landing_time_s": float(path.landing_time_s[0]),
            "bank_program_deg": (math.degrees(p.bank_limit_rad) * program).tolist(),
            "path": {"time_s": path.times.tolist(), "north_m": path.states[:, NORTH, 0].tolist(),
                     "east_m": path.states[:, EAST, 0].tolist(),
                     "altitude_m": path.states[:, H, 0].tolist()}}


def _aligned(glides, starts, iterations):
    """The refinements of `starts` as the heading weight grows (continuation), stacked."""
    candidates = []
    for weight in HEADING_WEIGHTS:
        starts = _refine(glides, starts, np.full(len(starts), weight), iterations)
        candidates.append(starts)
    return np.vstack(candidates)


def _aligned_starts(glides, sweep, count):
    """(landing, miss, heading error of the sweep (Glides.errors), its `count` rows nearest the
    target within the heading tolerance)."""
    landing, miss, heading = glides.errors(sweep)
    score = np.where(np.abs(heading) <= glides.problem.heading_tolerance_rad, miss,
                     miss + 1.0e7 * np.abs(heading))
    return landing, miss, heading, sweep[np.argsort(score, kind="stable")[:count]]


def heading_program(problem: ReachProblem, previous=None):
    """(NodeProgram, genes, miss [m], heading error [rad]) of the nearest program meeting the
    heading (best_with_heading of `reach`, cheaper: no free search, no footprint). previous: a
    callable times [s from the state] -> bank [rad] (the program flown now); its node values
    are refined first, and the sweep searched only when that one misses."""
    glides = _Glides(problem)
    tolerance = problem.heading_tolerance_rad
    candidates = np.zeros((0, problem.nodes))
    if previous is not None:
        start = np.clip(previous(glides.node_times_s) / problem.bank_limit_rad, -1.0, 1.0)
        candidates = _aligned(glides, start[None, :], problem.iterations)
        _, miss, heading = glides.errors(candidates)
        best = _best(miss, heading, tolerance)
        if abs(heading[best]) <= tolerance and miss[best] <= problem.reach_tolerance_m:
            return glides.program, glides.genes(candidates[best:best + 1])[0], miss[best], heading[best]
    turns, sobol = _sweep(problem, glides.node_times_s)
    starts = _aligned_starts(glides, np.vstack([turns, sobol]), problem.starts)[3]
    candidates = np.vstack([candidates, starts, _aligned(glides, starts, problem.iterations)])
    _, miss, heading = glides.errors(candidates)
    best = _best(miss, heading, tolerance)
    return glides.program, glides.genes(candidates[best:best + 1])[0], miss[best], heading[best]


def reach(problem: ReachProblem) -> dict:
    """Best achievable miss with and without the heading constraint, and the footprint."""
    glides = _Glides(problem)
    tolerance = problem.heading_tolerance_rad
    turns, sobol = _sweep(problem, glides.node_times_s)
    sweep = np.vstack([turns, sobol])
    landing, miss, heading, aligned_starts = _aligned_starts(glides, sweep, problem.starts)
    starts = np.vstack([sweep[np.argsort(miss, kind="stable")[:problem.starts]], aligned_starts])
    free = _refine(glides, starts[:problem.starts], np.zeros(problem.starts), problem.iterations)
    aligned = np.vstack([free, starts[problem.starts:]])     # from the free optimum, and aligned
    candidates = np.vstack([starts, free, _aligned(glides, aligned, problem.iterations)])
    _, c_miss, c_heading = glides.errors(candidates)
    best = _program_result(glides, candidates[_best(c_miss, c_heading)], tolerance)
    best_heading = _program_result(glides, candidates[_best(c_miss, c_heading, tolerance)],
                                   tolerance)
    start = (problem.state.north_m, problem.state.east_m)
    north, east = _footprint(landing[:, :len(turns)], start)
    t = problem.target
    return {
        "reachable": bool(best_heading["heading_met"]
                          and best_heading["miss_m"] <= problem.reach_tolerance_m),
        "best": best, "best_with_heading": best_heading,
        "footprint": {"north_m": north.tolist(), "east_m": east.tolist(),
                      "max_range_m": float(np.max(np.hypot(north - start[0], east - start[1])))},
        "target": {"north_m": t.north_m, "east_m": t.east_m,
                   "heading_deg": math.degrees(t.heading_rad)},
        "straight_glide_s": glides.span_s, "node_times_s": glides.node_times_s.tolist(),
        "evaluations": glides.evaluations,
    }
