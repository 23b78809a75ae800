"""Real-time glide planner of thesis appendix C: the GA re-plans the bank series from the current state.

`Planner.replan(state, t, wind_bias_ned)` runs the GA (genetic.py) on point-mass predictions
(point_mass.py) from the current GlideState, warm-started from the previous plan; `Plan.command(t)`
gives (alpha, bank) along the plan. A target out of reach yields the best-effort plan with
`reachable = False` and a message, never an exception. The node calls `replan` when `due(t)`
(every 20 s of glide).

Robust options (issue 15; all off by default, so the thesis's GA stays as it was):
- wind bias: the prediction flies the modelled profile plus the estimated difference
  (wind_estimate.WindEstimator, given by the caller), vertical component included; a bias
  that has moved by more than replan_bias_change_mps since the plan makes it due at once, and
  once more three filter time constants later, when the estimate has settled; such early
  re-plans (and those of a moved polar scale) come no sooner than replan_min_interval_s after
  the last plan;
- energy reserve (energy_reserve_m > 0): the plan arrives over the target reserve_at(h) above
  the terminal altitude, the reserve held in full above reserve_release_altitude_m and released
  linearly down to reserve_spent_altitude_m, so it is burned off late, by the re-plans near the
  end (wider turns and S-turns of the bank series, as TAEM's S-turns and heading-alignment
  cone do). An unforeseen sustained sink eats into the reserve instead of the reach; a plan
  that cannot keep its reserve on target (heading within its tolerance, miss within
  RESERVE_TOLERANCE of reach_tolerance_m) is re-planned with half of it, then without it (the
  reserve is spent for that plan; the next one tries again, so a GA that missed once does not
  cost the reserve);
- best reach (best_reach): a plan out of reach is re-planned without the heading term
  (w_azi = 0, the GA's own seeded stream); when that one misses too, the target is out of
  reach whatever the heading, and it is flown if it lands nearer by more than
  reach_tolerance_m (the heading is given up only for a gain that counts). Otherwise the
  heading-weighted plan is kept: the thesis's trade of miss against heading;
- node fallback (node_fallback): a GA plan out of reach or off the heading is re-planned as a
  piecewise-linear bank program (node_program.py) by the reach search's Levenberg-Marquardt
  (reach.heading_program), from the node program flown now when there is one, else from the
  one-turn and Sobol sweep; flown when it reaches the target on its heading (fallback_nearest:
  or, out of reach, when it lands nearer than the GA's plan by NEAREST_GAIN x
  reach_tolerance_m on its heading: the nearest approach on the heading, from which a
  better-than-predicted glide can still reach, where the GA's plan spends energy elsewhere).
  The Fourier series (C-2-b) cannot bank at the limit and roll out, the max-range shape when
  the vehicle is released heading away from the target with little energy to spare; the next re-plan
  tries the GA first again (not warm-started from a node program);
- heading band (heading_band_rad > 0): P_azi counts the heading error inside the band
  heading_band_weight times (genetic.fitness_terms), so the GA trades heading inside it for
  miss where the exact heading costs kilometres;
- range alpha (range_alpha_rad): a plan out of reach is re-planned with the schedule's low band
  at range_alpha_rad (near the trimmed polar's best glide ratio: 8-9 deg against the 12 deg of
  appendix C, +9 % of glide ratio at 9 deg); flown when it reaches or lands nearer by
  reach_tolerance_m, and from then on every re-plan keeps that schedule (the GA spends the
  extra range by bank, as it spends the energy reserve): the alpha command does not switch back
  and forth, and the polar estimate learns the new band once.
"""
import dataclasses
import math
import time

import numpy as np

from wires_guidance.genetic import (BankSeries, FitnessWeights, GeneticSettings, Target, evolve,
                                    fitness_terms, fitness_value, wrap_angle)
from wires_guidance.kernels import kernel_threads
from wires_guidance.node_program import NodeProgram
from wires_guidance.polar_estimate import REFERENCES as POLAR_REFERENCES
from wires_guidance.point_mass import (CHI, EAST, H, NORTH, AlphaSchedule, GlideState,
                                       PointMassModel)
from wires_guidance.reach import ReachProblem, heading_program

HEADING_REFERENCES = ("air", "ground")   # GuidanceConfig.heading_reference


def _check(name, value, low, high, low_open=False, high_open=False):
    value = float(value)
    ok = math.isfinite(value) and (value > low if low_open else value >= low) and (
        value < high if high_open else value <= high)
    if not ok:
        bounds = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        raise ValueError(f"{name} must be within {bounds}, got {value}")
    return value


def _check_int(name, value, low, high):
    if isinstance(value, bool) or not float(value).is_integer() or not low <= int(value) <= high:
        raise ValueError(f"{name} must be an integer within [{low}, {high}], got {value}")
    return int(value)


@dataclasses.dataclass(frozen=True)
class GuidanceConfig:
    """Every guidance parameter, SI units and radians (the YAML uses degrees, see `from_mapping`)."""
    target_north_m: float = 0.0
    target_east_m: float = 29924.0
    target_heading_rad: float = math.radians(90.0)
    population: int = 50
    generations: int = 200
    warm_start_generations: int = 0      # generations of a warm-started re-plan; 0: `generations`
    fitness_limit: float = None          # the GA stops at this best fitness (None: `generations`)
    range_alpha_rad: float = None        # low band's alpha of an out-of-reach re-plan (None: none)
    mutation_rate: float = 0.3
    blend_alpha: float = 0.5
    harmonics: int = 3
    bank_limit_rad: float = math.radians(60.0)
    omega_min_radps: float = 0.002
    omega_max_radps: float = 0.015
    alpha_high_rad: float = math.radians(20.0)
    alpha_low_rad: float = math.radians(12.0)
    alpha_switch_altitude_m: float = 12000.0
    weight_range: float = 1.0
    weight_distance: float = 1.0
    weight_azimuth: float = 1000.0
    terminal_altitude_m: float = 0.0
    prediction_step_s: float = 6.0
    max_prediction_time_s: float = 3000.0
    replan_period_s: float = 20.0
    warm_start_fraction: float = 0.2
    warm_start_spread: float = 0.05
    bank_lag_s: float = 0.4
    filter_time_constant_s: float = 0.4
    reach_tolerance_m: float = 500.0
    heading_tolerance_rad: float = math.radians(5.0)
    wind_shear: bool = True
    ned_origin_altitude_m: float = 0.0
    seed: int = 3
    kernel_threads: int = 1              # threads of the population glide (kernels.kernel_threads)
    azimuth_in_degrees: bool = True      # heading error of P_azi (C-3-d) in degrees (genetic.py)
    heading_band_rad: float = 0.0        # P_azi counts the error inside it heading_band_weight
    heading_band_weight: float = 1.0     #   times (genetic.fitness_terms); 0: the thesis's term
    wind_estimation: bool = False        # the node learns the wind (wind_estimate.py)
    wind_time_constant_s: float = 3.0    # its filter's time constant
    replan_bias_change_mps: float = 2.0  # re-plan at once when the bias moved this much (0: never)
    polar_estimation: bool = False       # the node learns its lift and drag (polar_estimate.py)
    polar_time_constant_s: float = 10.0  # its filter's time constant
    polar_min_dynamic_pressure_pa: float = 1000.0   # samples below it are skipped
    replan_polar_change: float = 0.03    # re-plan at once when a scale moved this much (0: never)
    polar_reference: str = "commanded"   # the alpha its model is taken at (polar_estimate.REFERENCES)
    polar_restart: bool = False          # each steady command restarts its filter
    polar_prior: tuple = (1.0, 1.0)      # (lift, drag) scale flown before its first sample
    polar_warm_up_s: float = 0.0         # a (re)started estimate is given after this much of it
    replan_min_interval_s: float = 0.0   # early re-plans (bias, polar moved) no sooner after a plan
    energy_reserve_m: float = 0.0        # arrival height over the target (0: none)
    reserve_release_altitude_m: float = 10000.0  # below it the reserve shrinks ...
    reserve_spent_altitude_m: float = 3000.0     # ... to 0 at this altitude
    best_reach: bool = False             # re-plan an out-of-reach plan without the heading term
    node_fallback: bool = False          # a GA plan off target is re-planned as a node program
    fallback_nodes: int = 8              #   of this many nodes (reach.heading_program)
    fallback_nearest: bool = False       #   flown out of reach too when it lands nearer
    heading_reference: str = "air"       # the landing heading aimed at: air-relative chi (C-1) or
                                         #   the ground course (landing_target)

    def __post_init__(self):
        big = 1.0e7
        checks = {
            "target_north_m": (-big, big), "target_east_m": (-big, big),
            "target_heading_rad": (-2 * math.pi, 2 * math.pi),
            "mutation_rate": (0.0, 1.0), "blend_alpha": (0.0, 10.0),
            "bank_limit_rad": (0.0, math.radians(89.0), True),
            "omega_min_radps": (0.0, 10.0, True), "omega_max_radps": (0.0, 10.0, True),
            "alpha_high_rad": (math.radians(-30.0), math.radians(45.0)),
            "alpha_low_rad": (math.radians(-30.0), math.radians(45.0)),
            "alpha_switch_altitude_m": (-1000.0, 86000.0),
            "weight_range": (0.0, big), "weight_distance": (0.0, big), "weight_azimuth": (0.0, big),
            "terminal_altitude_m": (-1000.0, 29000.0),
            "prediction_step_s": (0.0, 60.0, True), "max_prediction_time_s": (1.0, 1.0e5),
            "replan_period_s": (0.0, 1.0e4, True), "warm_start_fraction": (0.0, 1.0),
            "warm_start_spread": (0.0, 1.0), "bank_lag_s": (0.0, 10.0), "filter_time_constant_s": (0.0, 10.0),
            "reach_tolerance_m": (0.0, big, True), "heading_tolerance_rad": (0.0, math.pi, True),
            "heading_band_rad": (0.0, math.pi), "heading_band_weight": (0.0, 1.0),
            "ned_origin_altitude_m": (-1000.0, 86000.0),
            "wind_time_constant_s": (0.0, 1000.0, True), "replan_bias_change_mps": (0.0, 100.0),
            "polar_time_constant_s": (0.0, 1000.0, True),
            "polar_min_dynamic_pressure_pa": (0.0, 1e6), "replan_polar_change": (0.0, 1.0),
            "polar_warm_up_s": (0.0, 1000.0), "replan_min_interval_s": (0.0, 1.0e4),
            "energy_reserve_m": (0.0, 10000.0),
            "reserve_release_altitude_m": (-1000.0, 86000.0),
            "reserve_spent_altitude_m": (-1000.0, 86000.0),
        }
        for name, limits in checks.items():
            object.__setattr__(self, name, _check(name, getattr(self, name), *limits))
        if self.range_alpha_rad is not None:
            object.__setattr__(self, "range_alpha_rad", _check(
                "range_alpha_rad", self.range_alpha_rad, 0.0, math.radians(45.0), low_open=True))
        if self.fitness_limit is not None:
            object.__setattr__(self, "fitness_limit",
                               _check("fitness_limit", self.fitness_limit, 0.0, big))
        for name, low, high in (("population", 2, 10000), ("generations", 0, 100000),
                                ("warm_start_generations", 0, 100000),
                                ("harmonics", 0, 20), ("seed", 0, 2 ** 32 - 1),
                                ("kernel_threads", 1, 256), ("fallback_nodes", 2, 60)):
            object.__setattr__(self, name, _check_int(name, getattr(self, name), low, high))
        if not self.omega_min_radps < self.omega_max_radps:
            raise ValueError("omega_min_radps must be < omega_max_radps")
        if self.max_prediction_time_s <= self.prediction_step_s:
            raise ValueError("max_prediction_time_s must be > prediction_step_s")
        if self.energy_reserve_m > 0.0 and not (
                self.terminal_altitude_m <= self.reserve_spent_altitude_m < self.reserve_release_altitude_m):
            raise ValueError("the energy reserve needs terminal_altitude_m <= "
                             "reserve_spent_altitude_m < reserve_release_altitude_m")
        for name in ("wind_shear", "azimuth_in_degrees", "wind_estimation", "polar_estimation",
                     "polar_restart", "best_reach", "node_fallback", "fallback_nearest"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false")
        prior = tuple(float(v) for v in self.polar_prior)
        if len(prior) != 2 or not all(0.5 <= v <= 2.0 for v in prior):
            raise ValueError(f"polar_prior must be (lift, drag) within [0.5, 2], got {self.polar_prior}")
        object.__setattr__(self, "polar_prior", prior)
        if self.heading_reference not in HEADING_REFERENCES:
            raise ValueError(f"heading_reference must be one of {HEADING_REFERENCES}")
        if self.polar_reference not in POLAR_REFERENCES:
            raise ValueError(f"polar_reference must be one of {POLAR_REFERENCES}")

    _DEGREE_FIELDS = {"target_heading_deg": "target_heading_rad", "bank_limit_deg": "bank_limit_rad",
                      "alpha_high_deg": "alpha_high_rad", "alpha_low_deg": "alpha_low_rad",
                      "heading_tolerance_deg": "heading_tolerance_rad",
                      "heading_band_deg": "heading_band_rad", "range_alpha_deg": "range_alpha_rad"}

    @classmethod
    def from_mapping(cls, mapping):
        """Config from flat fields (`*_deg` fields are converted); unknown fields raise ValueError."""
        fields = {f.name for f in dataclasses.fields(cls)}
        values = {}
        for key, value in mapping.items():
            if key in cls._DEGREE_FIELDS:
                values[cls._DEGREE_FIELDS[key]] = None if value is None else math.radians(float(value))
            elif key in fields:
                values[key] = value
            else:
                raise ValueError(f"unknown guidance field {key!r}")
        return cls(**values)

    @property
    def target(self):
        return Target(self.target_north_m, self.target_east_m, self.target_heading_rad)

    @property
    def bank_series(self):
        return BankSeries(self.bank_limit_rad, self.omega_min_radps, self.omega_max_radps,
                          self.harmonics)

    @property
    def alpha_schedule(self):
        return AlphaSchedule(self.alpha_switch_altitude_m, self.alpha_high_rad, self.alpha_low_rad)

    @property
    def range_schedule(self):
        """The alpha schedule with the low band at range_alpha_rad (None without it)."""
        if self.range_alpha_rad is None:
            return None
        return dataclasses.replace(self.alpha_schedule, low_alpha_rad=self.range_alpha_rad)

    @property
    def weights(self):
        return FitnessWeights(self.weight_range, self.weight_distance, self.weight_azimuth)

    @property
    def genetic(self):
        return GeneticSettings(self.population, self.generations, self.mutation_rate,
                               self.blend_alpha, self.fitness_limit)


@dataclasses.dataclass
class Plan:
    """One GA plan, valid from `start_time_s`; times below are relative to the simulation clock."""
    start_time_s: float
    genes: np.ndarray
    bank_series: object         # genetic.BankSeries (the GA's) or node_program.NodeProgram
    alpha_schedule: AlphaSchedule
    fitness: float
    terms: dict                 # P_range [m], P_dis [-], P_azi [deg^2 or rad^2] of (C-3)
    predicted_miss_m: float
    heading_error_rad: float    # predicted landing heading minus target heading, wrapped
    landing_time_s: float
    landed: bool
    reachable: bool             # landed within reach_tolerance_m of the target
    heading_met: bool           # landing heading within heading_tolerance_rad
    message: str                # human-readable diagnostic ("on target: ..." or the problems)
    times_s: np.ndarray         # predicted path of the plan (step resolution)
    north_m: np.ndarray
    east_m: np.ndarray
    altitude_m: np.ndarray
    heading_rad: np.ndarray
    ned_origin_altitude_m: float = 0.0
    compute_time_s: float = 0.0
    best_history: np.ndarray = None
    reserve_m: float = 0.0      # the plan arrives this high over the target (energy reserve)
    best_reach: bool = False    # flown without the heading term: no plan reached with it
    node_fallback: bool = False  # a node program of the fallback (bank_series: NodeProgram)
    wind_bias_ned: np.ndarray = None   # constant wind added to the profile in the prediction
    polar_scale: tuple = None          # (lift, drag) multipliers of the prediction's polar

    def _relative(self, t):
        tau = float(t) - self.start_time_s
        if not math.isfinite(tau) or tau < -1e-9:
            raise ValueError(f"t must be >= the plan start {self.start_time_s} s, got {t}")
        return max(tau, 0.0)

    def bank(self, t):
        """Planned bank [rad] at simulation time t (C-2-b)."""
        return self.bank_series.bank_at(self.genes, self._relative(t))

    def command(self, t, altitude_m=None):
        """(alpha, bank) [rad] at simulation time t; alpha from the schedule at `altitude_m`
        (the measured altitude) or, when None, at the plan's predicted altitude."""
        tau = self._relative(t)
        if altitude_m is None:
            altitude_m = np.interp(tau + self.start_time_s, self.times_s, self.altitude_m)
        return (float(self.alpha_schedule.alpha(altitude_m)),
                self.bank_series.bank_at(self.genes, tau))

    @property
    def status(self):
        """'ok', 'heading_missed' or 'out_of_reach' (the diagnostic level of the plan)."""
        if not self.reachable:
            return "out_of_reach"
        return "ok" if self.heading_met else "heading_missed"

    @property
    def predicted_path(self):
        """(times [s] (T,), positions map_ned [m] (T, 3)); down = origin altitude - altitude."""
        down = self.ned_origin_altitude_m - self.altitude_m
        return self.times_s, np.column_stack([self.north_m, self.east_m, down])


RESERVE_TOLERANCE = 0.2   # a plan keeps its reserve only within this share of reach_tolerance_m
RESERVE_SHARES = (1.0, 0.5, 0.0)   # the reserve tried in turn: the whole, half, none
LANDING_SPEED_GUESS_MPS = 90.0   # landing_target's first guess of the glide speed
NEAREST_GAIN = 0.2   # an out-of-reach node program is flown when nearer by this share of
                     # reach_tolerance_m (fallback_nearest)
FALLBACK_STARTS = 2        # node fallback: sweep programs refined (reach.heading_program)
FALLBACK_ITERATIONS = 15   # and Levenberg-Marquardt iterations per heading weight
FALLBACK_HEADING_MARGIN = 0.4   # its heading residual from 0.4 x the tolerance (2 deg): the
                                # flight adds its tracking to the planned landing heading


def landing_target(config, model, schedule=None):
    """The target the prediction aims at: config.target, or with heading_reference "ground"
    the air-relative heading chi* whose ground course at landing is the target's: the wind
    W at the terminal altitude (profile plus bias) blows the course off chi by the crab
    angle, V_h sin(chi* - c) + W_cross = 0, W_cross = -W_n sin c + W_e cos c, with V_h the
    glide speed of the low alpha there (L = m g; the low band of `schedule`, default the
    config's); chi = c in calm air. The summary's
    heading error is the ground course's (wires_bringup.summary): a 5 m/s crosswind at
    85 m/s is 3.4 deg of it."""
    c = config
    target = c.target
    if c.heading_reference == "air":
        return target
    terminal = c.terminal_altitude_m
    wind = model.steady_wind_ned(terminal)
    if model.wind_bias_ned is not None:
        wind = wind + model.wind_bias_ned
    cross = -wind[0] * math.sin(target.heading_rad) + wind[1] * math.cos(target.heading_rad)
    speed = LANDING_SPEED_GUESS_MPS
    for _ in range(3):          # L/m = g at the low alpha (Mach from the speed: iterated)
        lift = model.lift_drag_per_mass(speed, (schedule or c.alpha_schedule).low_alpha_rad,
                                        terminal)[0]
        speed *= math.sqrt(model.gravity / lift)
    crab = math.asin(max(-1.0, min(1.0, cross / speed)))
    return dataclasses.replace(target, heading_rad=target.heading_rad - crab)


class Planner:
    """GA planner; keeps the last plan for the warm start and the re-plan schedule."""

    def __init__(self, config=None, wind_ned=None, model=None):
        if config is None:
            from wires_guidance.configure import default_guidance_config
            config = default_guidance_config()
        self.config = config
        self.model = model if model is not None else PointMassModel(
            wind_ned=wind_ned, wind_shear=self.config.wind_shear)
        self.series = self.config.bank_series
        self.schedule = self.config.alpha_schedule
        self.rng = np.random.default_rng(self.config.seed)
        self.reach_rng = np.random.default_rng([self.config.seed, 1])   # best-reach GA's stream
        self.plan = None
        self.target = self.config.target   # the target of the plan being made (landing_target)
        self.periodic_due_s = None         # next periodic re-plan (early re-plans leave it)
        self.settled_due_s = None          # re-plan once the wind estimate has settled
        # compile the kernels (or load them from the on-disk cache) now, not in the first re-plan;
        # on the re-plans' thread count, so that no idle pool thread is left spinning
        with kernel_threads(self.config.kernel_threads):
            self.warm_up_s = self.model.warm_up(self.schedule)

    def due(self, t, wind_bias_ned=None, polar_scale=None):
        """True when no plan exists, replan_period_s has passed since the last periodic plan, or
        the wind bias has moved (bias_moved): an early re-plan, which leaves the periodic
        schedule as it was and is followed by one more once the estimate has settled (three
        filter time constants later); or the polar scale has moved (polar_moved): an early
        re-plan too. Early re-plans come no sooner than replan_min_interval_s after the last
        plan (a plan a flight computer could not have computed yet, and a bank command that
        jumps at every estimate's sample, are not flown)."""
        t = float(t)
        if self.plan is None or t >= self.periodic_due_s - 1e-9:
            return True
        if t - self.plan.start_time_s < self.config.replan_min_interval_s - 1e-9:
            return False
        if self.settled_due_s is not None and t >= self.settled_due_s - 1e-9:
            return True
        return self.bias_moved(wind_bias_ned) or self.polar_moved(polar_scale)

    def polar_moved(self, polar_scale):
        """True when replan_polar_change > 0 and a scale differs from the last plan's by more."""
        change = self.config.replan_polar_change
        if change <= 0.0 or polar_scale is None or self.plan is None:
            return False
        planned = (1.0, 1.0) if self.plan.polar_scale is None else self.plan.polar_scale
        return max(abs(a - b) for a, b in zip(polar_scale, planned)) > change

    def bias_moved(self, wind_bias_ned):
        """True when replan_bias_change_mps > 0 and the bias differs from the last plan's by more."""
        change = self.config.replan_bias_change_mps
        if change <= 0.0 or wind_bias_ned is None or self.plan is None:
            return False
        planned = np.zeros(3) if self.plan.wind_bias_ned is None else self.plan.wind_bias_ned
        return bool(np.linalg.norm(np.asarray(wind_bias_ned, dtype=float) - planned) > change)

    def predict(self, state, genes, record=False, step_s=None):
        """Point-mass prediction of the bank series `genes` (N, n_genes) from GlideState `state`."""
        c = self.config
        return self.model.predict_series(
            state, genes, self.series, self.schedule, c.prediction_step_s if step_s is None else step_s,
            terminal_altitude_m=c.terminal_altitude_m, max_time_s=c.max_prediction_time_s,
            bank_lag_s=c.bank_lag_s, record=record)

    def reserve_at(self, altitude_m):
        """Energy reserve [m] of a plan made at altitude_m: energy_reserve_m at and above
        reserve_release_altitude_m, 0 at and below reserve_spent_altitude_m, linear between."""
        c = self.config
        if c.energy_reserve_m <= 0.0:
            return 0.0
        share = (altitude_m - c.reserve_spent_altitude_m) / (
            c.reserve_release_altitude_m - c.reserve_spent_altitude_m)
        return c.energy_reserve_m * min(max(share, 0.0), 1.0)

    def _seeds(self, t):
        """Warm-start individuals: the previous plan shifted to t, then noisy copies of it."""
        c = self.config
        count = int(round(c.warm_start_fraction * c.population))
        if self.plan is None or count == 0 or self.plan.bank_series is not self.series:
            return None
        lower, upper = self.series.bounds()
        shifted = np.clip(self.series.shift(self.plan.genes, t - self.plan.start_time_s), lower, upper)
        noise = self.rng.normal(0.0, c.warm_start_spread, (count - 1, shifted.size)) * (upper - lower)
        return np.clip(np.vstack([shifted, shifted + noise]), lower, upper)

    def replan(self, state, t, wind_bias_ned=None, polar_scale=None):
        """New Plan from GlideState `state` at simulation time t [s] with the prediction's wind
        the model's profile plus `wind_bias_ned` (NED [m/s], None: none) and its trimmed CL, CD
        times `polar_scale` = (lift, drag) (None: the model's); kept as `self.plan`."""
        if not isinstance(state, GlideState):
            raise ValueError("state must be a GlideState")
        t = _check("t", t, -1.0e9, 1.0e9)
        c = self.config
        clock = time.perf_counter()
        if state.altitude_m <= c.terminal_altitude_m:
            return self._keep_plan("altitude at or below the terminal altitude: plan kept")
        model = self.model.with_wind_bias(wind_bias_ned).with_polar_scale(polar_scale)
        seeds = self._seeds(t)
        reserve = self.reserve_at(state.altitude_m)
        if reserve >= state.altitude_m - c.terminal_altitude_m:
            reserve = 0.0
        plan = self._decide(state, t, model, seeds, reserve)
        if c.range_schedule is not None and not plan.reachable and self.schedule != c.range_schedule:
            nominal = self.schedule
            self.schedule = c.range_schedule
            ranged = self._decide(state, t, model, seeds, reserve)
            if ranged.reachable or (ranged.predicted_miss_m
                                    < plan.predicted_miss_m - c.reach_tolerance_m):
                plan = ranged
            else:                       # no gain: the schedule and its target as they were
                self.schedule = nominal
                self.target = landing_target(c, model, nominal)
        if self.schedule == c.range_schedule:
            plan = dataclasses.replace(plan, message="range alpha: " + plan.message)
        plan.compute_time_s = time.perf_counter() - clock
        if self.plan is None or t >= self.periodic_due_s - 1e-9:
            self.periodic_due_s, self.settled_due_s = t + c.replan_period_s, None
        elif self.bias_moved(wind_bias_ned):
            self.settled_due_s = t + 3.0 * c.wind_time_constant_s
        else:
            self.settled_due_s = None
        self.plan = plan
        return plan

    def _decide(self, state, t, model, seeds, reserve):
        """The plan of the current schedule: the GA's with the most of `reserve` it can keep,
        else the node fallback's, else the best reach's (the module docstring)."""
        c = self.config
        self.target = landing_target(c, model, self.schedule)
        for share in RESERVE_SHARES if reserve > 0.0 else (0.0,):   # the most it can keep
            plan = self._evolve(state, t, model, seeds, c.weights, self.rng, share * reserve)
            if share == 0.0 or (plan.heading_met and plan.predicted_miss_m
                                <= RESERVE_TOLERANCE * c.reach_tolerance_m):
                break
        if c.node_fallback and not (plan.reachable and plan.heading_met):
            fallback = self._node_plan(state, t, model)
            nearer = c.fallback_nearest and (fallback.predicted_miss_m < plan.predicted_miss_m
                                             - NEAREST_GAIN * c.reach_tolerance_m)
            if fallback.heading_met and (fallback.reachable or nearer):
                plan = fallback
        if c.best_reach and not plan.reachable:
            weights = dataclasses.replace(c.weights, azimuth=0.0)
            reach = self._evolve(state, t, model, seeds, weights, self.reach_rng, 0.0)
            if not reach.reachable and (reach.predicted_miss_m
                                        < plan.predicted_miss_m - c.reach_tolerance_m):
                plan = dataclasses.replace(
                    reach, best_reach=True, message="best reach (no heading term): " + reach.message)
        return plan

    def _evolve(self, state, t, model, seeds, weights, rng, reserve):
        """One GA run (appendix C) and its Plan: predictions end `reserve` above the terminal
        altitude, fitness (C-3) with `weights`, random draws from `rng`."""
        c = self.config
        target = self.target
        terminal = c.terminal_altitude_m + reserve

        predict = model.series_predictor(state, self.series, self.schedule, c.prediction_step_s,
                                         terminal, c.max_prediction_time_s, c.bank_lag_s)

        azimuth = (c.azimuth_in_degrees, c.heading_band_rad, c.heading_band_weight)

        def fitness(genes):
            prediction = predict(genes)
            return fitness_value(fitness_terms(prediction, state, target, terminal,
                                               *azimuth), weights, prediction)

        lower, upper = self.series.bounds()
        settings = c.genetic
        if seeds is not None and c.warm_start_generations:
            settings = dataclasses.replace(settings, generations=c.warm_start_generations)
        with kernel_threads(c.kernel_threads):
            evolution = evolve(fitness, lower, upper, settings, rng, seeds)
            best = evolution.best
            path = predict(best[None, :], record=True)
        return self._plan(state, t, model, path, best, self.series, reserve,
                          fitness=float(evolution.fitness[0]), best_history=evolution.best_history)

    def _node_plan(self, state, t, model):
        """The node fallback's Plan (reach.heading_program on the prediction's model, to the
        terminal altitude: no reserve), refined from the node program flown now if there is one."""
        c = self.config
        previous = None
        if self.plan is not None and isinstance(self.plan.bank_series, NodeProgram):
            flown = self.plan

            def flown_bank(times):     # the flown program's bank at times from now
                return flown.bank_series.bank(flown.genes[None, :],
                                              np.asarray(times) + (t - flown.start_time_s))[:, 0]
            previous = flown_bank
        problem = ReachProblem(
            model, self.schedule, state, self.target, c.bank_limit_rad, c.heading_tolerance_rad,
            reach_tolerance_m=c.reach_tolerance_m,
            wind_bias_ned=tuple(model.wind_bias_ned if model.wind_bias_ned is not None else (0.0,) * 3),
            terminal_altitude_m=c.terminal_altitude_m, step_s=c.prediction_step_s,
            bank_lag_s=c.bank_lag_s, max_time_s=c.max_prediction_time_s, nodes=c.fallback_nodes,
            starts=FALLBACK_STARTS, iterations=FALLBACK_ITERATIONS,
            heading_margin=FALLBACK_HEADING_MARGIN)
        program, genes, _, _ = heading_program(problem, previous)
        path = model.predict(state, program.bank_of_time(genes[None, :]), self.schedule,
                             c.prediction_step_s, terminal_altitude_m=c.terminal_altitude_m,
                             max_time_s=c.max_prediction_time_s, bank_lag_s=c.bank_lag_s,
                             record=True)
        plan = self._plan(state, t, model, path, genes, program, 0.0)
        return dataclasses.replace(plan, node_fallback=True,
                                   message="node fallback: " + plan.message)

    def _plan(self, state, t, model, path, genes, series, reserve, fitness=None, best_history=None):
        """The Plan of the program `genes` of `series` whose recorded prediction is `path`;
        fitness (C-3) computed when not given."""
        c = self.config
        target = self.target
        terminal = c.terminal_altitude_m + reserve
        azimuth = (c.azimuth_in_degrees, c.heading_band_rad, c.heading_band_weight)
        terms = fitness_terms(path, state, target, terminal, *azimuth)
        if fitness is None:
            fitness = float(fitness_value(terms, c.weights, path)[0])
        p_range, p_dis, p_azi = (float(v[0]) for v in terms)
        heading_error = float(wrap_angle(path.landing_state[CHI, 0] - target.heading_rad))
        landed = bool(path.landed[0])
        reachable = landed and p_range <= c.reach_tolerance_m
        heading_met = abs(heading_error) <= c.heading_tolerance_rad
        problems = []
        if not landed:
            problems.append(f"still airborne after {c.max_prediction_time_s} s of prediction")
        if p_range > c.reach_tolerance_m:
            problems.append(f"target out of reach: predicted miss {p_range:.0f} m "
                            f"> {c.reach_tolerance_m:.0f} m")
        if not heading_met:
            problems.append(f"target heading missed by {math.degrees(heading_error):.1f} deg "
                            f"> {math.degrees(c.heading_tolerance_rad):.1f} deg")
        if problems:
            message = "; ".join(problems) + "; flying the best effort"
        else:
            message = (f"on target: predicted miss {p_range:.0f} m, "
                       f"heading error {math.degrees(heading_error):.1f} deg")
        if reserve > 0.0:
            message += f" (arriving {reserve:.0f} m above the terminal altitude: energy reserve)"
        states = path.states[:, :, 0]
        return Plan(
            start_time_s=t, genes=np.array(genes, dtype=float), bank_series=series,
            alpha_schedule=self.schedule, fitness=fitness,
            terms={"range": p_range, "distance": p_dis, "azimuth": p_azi},
            predicted_miss_m=p_range, heading_error_rad=heading_error,
            landing_time_s=t + float(path.landing_time_s[0]), landed=landed, reachable=reachable,
            heading_met=heading_met, message=message, times_s=t + path.times,
            north_m=states[:, NORTH], east_m=states[:, EAST], altitude_m=states[:, H],
            heading_rad=states[:, CHI],
            ned_origin_altitude_m=c.ned_origin_altitude_m, best_history=best_history,
            reserve_m=reserve, wind_bias_ned=model.wind_bias_ned, polar_scale=model.polar_scale)

    def _keep_plan(self, message):
        if self.plan is None:
            raise ValueError("state altitude must be above terminal_altitude_m for the first plan")
        self.plan = dataclasses.replace(self.plan, message=message)
        return self.plan
