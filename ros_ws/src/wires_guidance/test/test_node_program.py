"""Piecewise-linear bank program (node_program.py): values at and between the nodes, hold."""
import math

import numpy as np
import pytest

from wires_guidance.node_program import NodeProgram

PROGRAM = NodeProgram(math.radians(60.0), 4)


def test_nodes_interpolation_and_hold():
    genes = np.array([[1.0, 0.5, -0.5, 0.0, 90.0]])       # nodes at 0, 30, 60, 90 s
    times = np.array([0.0, 15.0, 30.0, 45.0, 90.0, 200.0])
    expected = math.radians(60.0) * np.array([1.0, 0.75, 0.5, 0.0, 0.0, 0.0])
    assert np.allclose(PROGRAM.bank(genes, times)[:, 0], expected, atol=1e-15)
    assert PROGRAM.bank_at(genes[0], 15.0) == pytest.approx(math.radians(45.0))
    assert PROGRAM.n_genes == 5


def test_per_program_times_and_limit():
    rng = np.random.default_rng(1)
    genes = np.column_stack([rng.uniform(-1.0, 1.0, (20, 4)), rng.uniform(50.0, 300.0, 20)])
    times = np.linspace(0.0, 400.0, 81)
    shared = PROGRAM.bank(genes, times)
    assert np.abs(shared).max() <= math.radians(60.0)
    assert np.allclose(PROGRAM.bank(genes, np.repeat(times[:, None], 20, axis=1)), shared)
    assert np.allclose(PROGRAM.bank_of_time(genes)(times), shared)
