"""Genetic algorithm pieces (appendix C): Fourier bank genes (C-2-b), fitness (C-3), simple GA."""
import math

import numpy as np
import pytest

from wires_guidance.genetic import (BankSeries, FitnessWeights, GeneticSettings, Target, evolve,
                                    fitness_terms, fitness_value, wrap_angle)
from wires_guidance.point_mass import CHI, EAST, NORTH, GlideState, Prediction

SERIES = BankSeries(math.radians(60.0), 0.002, 0.05)


def test_bank_series_formula_and_limit():
    genes = np.array([[0.5, 0.2, -0.4, 0.1, 0.3, 0.0, -0.6, 0.01]])
    t = np.array([0.0, 37.0, 400.0])
    w = 0.01
    expected = (0.5 + (0.2 * np.cos(w * t) + 0.3 * np.sin(w * t) - 0.4 * np.cos(2 * w * t)
                       + 0.1 * np.cos(3 * w * t) - 0.6 * np.sin(3 * w * t)) / math.sqrt(2.0)) \
        * math.radians(60.0) / 4.0                                                      # (C-2-b)
    assert np.allclose(SERIES.bank(genes, t)[:, 0], expected, rtol=1e-12)
    lower, upper = SERIES.bounds()
    random = lower + np.random.default_rng(0).random((500, 8)) * (upper - lower)
    assert np.abs(SERIES.bank(random, np.linspace(0.0, 1000.0, 200))).max() <= math.radians(60.0)
    # per-individual times give the same values as the shared time axis
    shared = SERIES.bank(random[:3], t)
    assert np.allclose(SERIES.bank(random[:3], np.repeat(t[:, None], 3, axis=1)), shared)


def test_shift_continues_the_same_bank_history():
    genes = np.array([0.1, 0.9, -0.3, 0.5, -0.7, 0.2, 0.4, 0.02])
    later = SERIES.shift(genes, 20.0)
    t = np.linspace(0.0, 300.0, 31)
    assert np.allclose(SERIES.bank(later, t)[:, 0], SERIES.bank(genes, t + 20.0)[:, 0], atol=1e-12)
    z = SERIES.harmonics
    assert np.allclose(np.hypot(later[1:z + 1], later[z + 1:2 * z + 1]),
                       np.hypot(genes[1:z + 1], genes[z + 1:2 * z + 1]))


def _prediction(north, east, heading, path, landed=True):
    state = np.zeros((6, 1))
    state[NORTH], state[EAST], state[CHI] = north, east, heading
    return Prediction(np.array([100.0]), state, np.array([path]), np.array([landed]), np.array([True]))


def test_fitness_terms_match_c3():
    start = GlideState(0.0, 0.0, 4000.0, 100.0, 0.0, 0.0)
    target = Target(3000.0, 0.0, math.radians(10.0))
    prediction = _prediction(3000.0, 400.0, math.radians(350.0), 6000.0)
    p_range, p_dis, p_azi = fitness_terms(prediction, start, target, 0.0)
    assert p_range[0] == pytest.approx(400.0)                                  # (C-3-b)
    assert p_dis[0] == pytest.approx(6000.0 / 5000.0)                          # (C-3-c)
    assert p_azi[0] == pytest.approx(20.0 ** 2 / (2 * math.pi))                 # (C-3-d) deg, wrapped
    radians = fitness_terms(prediction, start, target, 0.0, azimuth_in_degrees=False)[2]
    assert radians[0] == pytest.approx(math.radians(20.0) ** 2 / (2 * math.pi))
    value = fitness_value((p_range, p_dis, p_azi), FitnessWeights(), prediction)
    assert value[0] == pytest.approx(400.0 + 1.2 + 1000.0 * 400.0 / (2 * math.pi))  # (C-3-a)
    airborne = _prediction(3000.0, 400.0, 0.0, 6000.0, landed=False)
    assert fitness_value(fitness_terms(airborne, start, target, 0.0), FitnessWeights(), airborne)[0] > 1e6


def test_wrap_angle():
    assert wrap_angle(math.radians(350.0)) == pytest.approx(math.radians(-10.0))
    assert wrap_angle(-math.pi) == pytest.approx(-math.pi)


def _sphere(genes):
    return np.sum((genes - 0.3) ** 2, axis=1)


def test_bank_series_needs_its_gene_count():
    with pytest.raises(ValueError, match="genes"):
        SERIES.bank(np.zeros((2, 5)), [0.0])


def test_simple_ga_converges_keeps_the_best_and_is_deterministic():
    lower, upper = -np.ones(4), np.ones(4)
    settings = GeneticSettings(population=20, generations=60)
    first = evolve(_sphere, lower, upper, settings, np.random.default_rng(5))
    again = evolve(_sphere, lower, upper, settings, np.random.default_rng(5))
    assert np.array_equal(first.genes, again.genes)
    assert np.all(np.diff(first.best_history) <= 0.0)          # elitist: never worse
    assert first.fitness[0] < 1e-3 and np.allclose(first.best, 0.3, atol=0.03)
    assert np.all(first.genes >= lower) and np.all(first.genes <= upper)
    assert np.all(np.diff(first.fitness) >= 0.0)


def test_fitness_limit_stops_the_evolution_at_the_first_generation_meeting_it():
    """The limited run is the fixed-count run cut at the first best fitness <= the limit."""
    lower, upper = -np.ones(4), np.ones(4)
    full = evolve(_sphere, lower, upper, GeneticSettings(population=20, generations=60),
                  np.random.default_rng(5))
    limit = 1e-2
    first = int(np.argmax(full.best_history <= limit))
    assert 0 < first < 60
    limited = evolve(_sphere, lower, upper,
                     GeneticSettings(population=20, generations=60, fitness_limit=limit),
                     np.random.default_rng(5))
    assert np.array_equal(limited.best_history, full.best_history[:first + 1])
    assert limited.fitness[0] <= limit < full.best_history[first - 1]
    met = evolve(_sphere, lower, upper, GeneticSettings(population=10, generations=60,
                                                        fitness_limit=0.0),
                 np.random.default_rng(1), seeds=np.full((1, 4), 0.3))
    assert met.best_history.tolist() == [0.0]          # met by the seeds: no generation


def test_seeds_enter_the_initial_population():
    lower, upper = -np.ones(4), np.ones(4)
    seed = np.full((1, 4), 0.3)
    result = evolve(_sphere, lower, upper, GeneticSettings(population=10, generations=0),
                    np.random.default_rng(1), seeds=seed)
    assert result.fitness[0] == 0.0 and np.allclose(result.best, 0.3)


def test_heading_band_weighs_the_error_inside_it_less():
    """guidance.heading_band: inside the band the error counts band_weight times, beyond it in
    full; band 0 is (C-3-d) bit for bit."""
    start = GlideState(0.0, 0.0, 4000.0, 100.0, 0.0, 0.0)
    target = Target(3000.0, 0.0, math.radians(10.0))
    for error_deg, expected in ((3.0, 0.05 * 9.0), (6.0, 0.05 * 16.0 + 4.0), (-6.0, 0.05 * 16.0 + 4.0)):
        prediction = _prediction(3000.0, 0.0, math.radians(10.0 + error_deg), 4000.0)
        banded = fitness_terms(prediction, start, target, 0.0, True, math.radians(4.0), 0.05)[2]
        assert banded[0] == pytest.approx(expected / (2 * math.pi), rel=1e-9)
        thesis = fitness_terms(prediction, start, target, 0.0)[2]
        assert np.array_equal(fitness_terms(prediction, start, target, 0.0, True, 0.0, 0.3)[2], thesis)
