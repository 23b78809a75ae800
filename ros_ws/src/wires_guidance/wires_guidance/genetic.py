"""Genetic algorithm of thesis appendix C: bank Fourier genes (C-2-b), fitness (C-3), simple GA.

Table C-1: 8 genes, 50 individuals, 200 generations, SGA selection (the best of parents and
children survive), blend crossover, uniform mutation probability 0.3. Choices the thesis leaves
open (documented here, configurable in GuidanceConfig): BLX-alpha extent 0.5; the population is
paired at random and every pair gives two children; a mutated child is redrawn uniformly in the
gene box (all genes); fitness is minimised (C-3 is a penalty).
"""
import dataclasses
import math

import numpy as np

from wires_guidance import kernels
from wires_guidance.kernels import series_value, series_values


@dataclasses.dataclass(frozen=True)
class BankSeries:
    """Bank angle as the normalised Fourier series (C-2-b) of time since the plan start.

    Genes per individual: a0, a1..az, b1..bz, omega (z = harmonics), with a0max = amax = bmax = 1
    so every coefficient lies in [-1, 1]:
      Phi(t) = Phi_lim / (z + 1) * (a0 + sum_n (a_n cos(n w t) + b_n sin(n w t)) / sqrt(2)),
    hence |Phi| <= Phi_lim. omega lies in [omega_min, omega_max] [rad/s].
    """
    bank_limit_rad: float
    omega_min_radps: float
    omega_max_radps: float
    harmonics: int = 3

    @property
    def n_genes(self):
        return 2 * self.harmonics + 2

    @property
    def names(self):
        z = range(1, self.harmonics + 1)
        return ("a0",) + tuple(f"a{n}" for n in z) + tuple(f"b{n}" for n in z) + ("omega",)

    def bounds(self):
        """(lower, upper) gene bounds."""
        lower = np.full(self.n_genes, -1.0)
        upper = np.full(self.n_genes, 1.0)
        lower[-1], upper[-1] = self.omega_min_radps, self.omega_max_radps
        return lower, upper

    def bank(self, genes, times):
        """Bank [rad] (T, N) of the individuals genes (N, n_genes) at times (T,) [s], or at
        times (T, N) (one column per individual)."""
        genes = np.ascontiguousarray(np.atleast_2d(genes), dtype=float)
        if genes.ndim != 2 or genes.shape[1] != self.n_genes:
            raise ValueError(f"genes must have shape (N, {self.n_genes})")
        t = np.asarray(times, dtype=float)
        t = np.ascontiguousarray(np.broadcast_to(t[:, None] if t.ndim == 1 else t,
                                                 (t.shape[0], genes.shape[0])))
        return series_values(genes, t, float(self.bank_limit_rad))   # (C-2-b), kernels.py

    def bank_at(self, genes, t) -> float:
        """Bank [rad] of one individual's genes (n_genes,) at one time t [s] (C-2-b)."""
        phase = float(genes[-1]) * float(t)
        return float(series_value(genes, math.cos(phase), math.sin(phase),
                                  float(self.bank_limit_rad)))

    def shift(self, genes, delay_s):
        """Genes of the same bank history started `delay_s` later: Phi_new(t) = Phi(t + delay).

        Each harmonic (a_n, b_n) rotates by n omega delay: its magnitude, hence the bound
        |Phi| <= Phi_lim, is kept, but a component may leave [-1, 1] (the planner clips)."""
        genes = np.array(genes, dtype=float, copy=True)
        z = self.harmonics
        angle = genes[-1] * delay_s * np.arange(1, z + 1)
        a, b = genes[1:z + 1].copy(), genes[z + 1:2 * z + 1].copy()
        genes[1:z + 1] = a * np.cos(angle) + b * np.sin(angle)
        genes[z + 1:2 * z + 1] = b * np.cos(angle) - a * np.sin(angle)
        return genes


@dataclasses.dataclass(frozen=True)
class Target:
    """Target position (map_ned north, east [m]) and heading [rad, clockwise from north]."""
    north_m: float
    east_m: float
    heading_rad: float


@dataclasses.dataclass(frozen=True)
class FitnessWeights:
    """Weights of (C-3-a): thesis values w_range = 1, w_dis = 1, w_azi = 1000."""
    range: float = 1.0
    distance: float = 1.0
    azimuth: float = 1000.0


NOT_LANDED_PENALTY = 1.0e6   # added to the fitness of an individual still airborne at the time limit


def wrap_angle(angle):
    """Angle wrapped to [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def fitness_terms(prediction, initial, target, terminal_altitude_m, azimuth_in_degrees=True,
                  heading_band_rad=0.0, band_weight=1.0):
    """(P_range, P_dis, P_azi) arrays of (C-3-b..d) for a Prediction from GlideState `initial`.

    P_range: landing miss distance [m]; P_dis: flown ground path / straight distance from the
    current point to the target (h0 taken above the terminal altitude); P_azi: squared heading
    error / 2 pi, the error wrapped to [-pi, pi) (the thesis leaves the wrap implicit) and taken
    in degrees (azimuth_in_degrees, default) or radians. The thesis does not state the unit;
    degrees are the reading consistent with it: with w_azi = 1000 ("the heading weight is made
    large", C-3) a 1 deg error costs as much as a 159 m miss, whereas in radians the whole
    heading term would stay below 1.6 km and 5 deg would cost 1.2 m, so the plans would ignore
    the heading, which the thesis reports as achieved.
    heading_band_rad > 0 (an option; 0 is the thesis's term): the error e inside the band counts
    band_weight times, beyond it in full, P_azi = (band_weight min(|e|, b)^2 + max(|e| - b, 0)^2)
    / 2 pi: where the target cannot be reached on the exact heading, the plan trades heading
    inside the band for miss (a 4 deg error then costs 0.05 x 2.5 km, not 2.5 km of miss).
    Computed by kernels.fitness_terms.
    """
    return kernels.fitness_terms(np.ascontiguousarray(prediction.landing_state, dtype=float),
                                 np.ascontiguousarray(prediction.path_length_m, dtype=float),
                                 float(target.north_m), float(target.east_m),
                                 float(target.heading_rad),
                                 straight_distance(initial, target, terminal_altitude_m),
                                 bool(azimuth_in_degrees), float(heading_band_rad),
                                 float(band_weight))


def straight_distance(initial, target, terminal_altitude_m):
    """Straight distance [m] from the GlideState `initial` to the target at the terminal
    altitude (the denominator of P_dis, C-3-c)."""
    return math.sqrt((initial.north_m - target.north_m) ** 2 + (initial.east_m - target.east_m) ** 2
                     + (initial.altitude_m - terminal_altitude_m) ** 2)


def fitness_value(terms, weights, prediction):
    """(C-3-a) weighted sum; +NOT_LANDED_PENALTY when airborne at the time limit, inf if invalid
    (kernels.fitness_value)."""
    p_range, p_dis, p_azi = terms
    return kernels.fitness_value(p_range, p_dis, p_azi, np.asarray(prediction.landed, dtype=bool),
                                 np.asarray(prediction.valid, dtype=bool), float(weights.range),
                                 float(weights.distance), float(weights.azimuth),
                                 NOT_LANDED_PENALTY)


@dataclasses.dataclass(frozen=True)
class GeneticSettings:
    """Table C-1 values by default. fitness_limit (an option; None: table C-1's fixed count):
    the evolution stops once its best fitness is at or below it, at most `generations` on
    (MATLAB ga's FitnessLimit)."""
    population: int = 50
    generations: int = 200
    mutation_rate: float = 0.3
    blend_alpha: float = 0.5
    fitness_limit: float = None


@dataclasses.dataclass
class Evolution:
    """Result of `evolve`: final population sorted best first, with the best fitness per
    generation evolved (fewer than `generations` when the fitness limit stopped it)."""
    genes: np.ndarray          # (population, n_genes)
    fitness: np.ndarray        # (population,)
    best_history: np.ndarray   # (generations + 1,)

    @property
    def best(self):
        return self.genes[0]


def _offspring(parents, rng, settings, lower, upper):
    """Children of one generation: two BLX-alpha children per random pair (as many children as
    parents), then uniform mutation: with probability `mutation_rate` a child is overwritten by
    genes drawn uniformly in range (appendix C: mutation "generates an entirely different
    individual"). The draws come from `rng` in this order, the arithmetic is kernels.offspring."""
    n, genes = parents.shape
    order = rng.permutation(n)
    if n % 2:
        order = np.append(order, rng.integers(n))
    blend = rng.random((2, order.size // 2, genes))
    mutated = np.flatnonzero(rng.random(n) < settings.mutation_rate)
    fresh = rng.random((mutated.size, genes))
    return kernels.offspring(parents, order, blend, mutated, fresh, float(settings.blend_alpha),
                             lower, upper)


def evolve(fitness, lower, upper, settings, rng, seeds=None):
    """Minimise fitness(genes (M, n) -> (M,)) over the box [lower, upper] with the simple GA.

    seeds: optional (K, n) individuals that replace the first K random ones (warm start).
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    n = settings.population
    genes = lower + rng.random((n, lower.size)) * (upper - lower)
    if seeds is not None and len(seeds):
        seeds = np.clip(np.atleast_2d(seeds)[:n], lower, upper)
        genes[:seeds.shape[0]] = seeds
    values = np.asarray(fitness(genes), dtype=float)
    history = [values.min()]
    limit = settings.fitness_limit
    for _ in range(settings.generations):
        if limit is not None and history[-1] <= limit:
            break
        children = _offspring(genes, rng, settings, lower, upper)
        genes, values = kernels.select(genes, values, children,   # SGA: best of parents + children
                                       np.asarray(fitness(children), dtype=float))
        history.append(values[0])
    order = np.argsort(values, kind="stable")
    return Evolution(genes[order], values[order], np.array(history))
