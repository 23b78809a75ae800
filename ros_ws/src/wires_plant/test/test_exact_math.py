"""exact_math: CPython's math.hypot and x ** y in compiled code, bit for bit."""
import math

import numpy as np
import pytest
from numba import njit

from wires_plant.exact_math import hypot, power


@njit(cache=True)
def _hypots(x, y, out):
    for i in range(x.shape[0]):
        out[i] = hypot(x[i], y[i])


@njit(cache=True)
def _squares(x, out):
    for i in range(x.shape[0]):
        out[i] = power(x[i], 2.0)          # a constant exponent: what LLVM would fold to x * x


@njit(cache=True)
def _powers(x, y, out):
    for i in range(x.shape[0]):
        out[i] = power(x[i], y[i])


def _random_doubles(rng, n):
    """Doubles over the whole exponent range, both signs, and the edge values."""
    mantissa = rng.uniform(0.5, 1.0, n) * rng.choice([-1.0, 1.0], n)
    values = np.ldexp(mantissa, rng.integers(-1074, 1024, n))
    near_one = rng.uniform(0.0, 2.0, n)                    # the scale of velocities in m/s / 100
    edges = np.array([0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1.0, 3.0,
                      4.0, 1e300, 1.7976931348623157e308, math.inf, -math.inf, math.nan])
    return np.concatenate([values, near_one, rng.normal(0.0, 300.0, n), edges])


def _same(a, b):
    """Bit for bit, NaN equal to NaN."""
    return np.array_equal(np.asarray(a).view(np.int64), np.asarray(b).view(np.int64)) or (
        np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b)))


def test_hypot_equals_cpython_bit_for_bit():
    """100 000 pairs plus every pair of edge values: compiled hypot == math.hypot exactly (the
    C library's hypot, numba's own, differs in the last bit for about 0.5 % of them)."""
    rng = np.random.default_rng(14)
    x, y = _random_doubles(rng, 25_000), _random_doubles(rng, 25_000)
    rng.shuffle(y)
    edges = x[-14:]
    x = np.concatenate([x, np.repeat(edges, 14), rng.normal(0.0, 80.0, 50_000)])
    y = np.concatenate([y, np.tile(edges, 14), rng.normal(0.0, 80.0, 50_000)])
    out = np.empty_like(x)
    _hypots(x, y, out)
    expected = np.array([math.hypot(a, b) for a, b in zip(x.tolist(), y.tolist())])
    assert _same(out, expected)
    assert hypot(3.0, 4.0) == 5.0 and math.isinf(hypot(math.nan, math.inf))


def test_power_equals_cpython_bit_for_bit():
    """x ** 2.0 with the constant exponent in compiled code, and x ** y, == CPython's ** (x * x,
    what LLVM folds the constant square to, differs for about 0.1 % of them)."""
    rng = np.random.default_rng(15)
    x = np.concatenate([rng.uniform(0.0, 0.1, 50_000), _random_doubles(rng, 10_000)])
    out = np.empty_like(x)
    _squares(x, out)
    squares = []
    for value in x.tolist():
        try:
            squares.append(value ** 2.0)
        except OverflowError:            # CPython raises where C's pow gives inf
            squares.append(math.inf)
    assert _same(out, np.array(squares))
    base, exponent = rng.uniform(0.0, 10.0, 20_000), rng.uniform(-3.0, 3.0, 20_000)
    _powers(base, exponent, out[:20_000])
    assert _same(out[:20_000], np.array([a ** b for a, b in zip(base.tolist(),
                                                                  exponent.tolist())]))


@pytest.mark.parametrize("x, y", [(0.3, 0.4), (1e-320, 3e-320), (math.inf, 1.0), (0.0731, 7.0)])
def test_python_and_compiled_agree(x, y):
    """Both run as plain Python too (exact_math.hypot's Python form, math.pow)."""
    assert hypot.py_func(x, y) == math.hypot(x, y) == hypot(x, y)
    if math.isfinite(x):
        assert power(x, 2.0) == x ** 2.0 and power(x, y) == x ** y
