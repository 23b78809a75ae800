"""CPython's float results in compiled (numba) code, bit for bit, where numba's differ.

- `hypot`: numba's is the C library's, which differs from CPython's math.hypot (its own
  algorithm) in the last bit in about 0.5 % of cases.
- `power`: x ** y with a constant y; LLVM folds pow(x, 2.0) into x * x, while CPython calls the
  C library's pow, which differs from x * x in the last bit in about 0.1 % of cases.

Both run as plain Python too (`power` is then math.pow, the same C call as CPython's `**`).
"""
import math

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

_VELTKAMP = 134217729.0            # 2^27 + 1: splits a double into two 26-bit halves


@njit(cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2) as CPython's math.hypot computes it: CPython's vector_norm
    (Modules/mathmodule.c), scaled by a power of two, squares and sums without rounding error
    (Veltkamp-Dekker splits, compensated sums), one square root and its differential
    correction."""
    x, y = abs(x), abs(y)
    largest = max(x, y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if largest == 0.0:
        return largest
    _, exponent = math.frexp(largest)
    if exponent < -1023:              # subnormal: 2^-exponent would overflow, divide instead
        total, frac1 = _compensated(1.0, (x / largest) * (x / largest), 0.0)
        total, frac1 = _compensated(total, (y / largest) * (y / largest), frac1)
        return largest * math.sqrt(total - 1.0 + frac1)
    scale = math.ldexp(1.0, -exponent)
    total, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    for value in (x * scale, y * scale):
        high, low = _split(value)
        total, frac1 = _compensated(total, high * high, frac1)
        total, frac2 = _compensated(total, 2.0 * high * low, frac2)
        frac3 += low * low
    h = math.sqrt(total - 1.0 + (frac1 + frac2 + frac3))
    high, low = _split(h)
    total, frac1 = _compensated(total, -high * high, frac1)
    total, frac2 = _compensated(total, -2.0 * high * low, frac2)
    total, frac3 = _compensated(total, -low * low, frac3)
    return (h + (total - 1.0 + (frac1 + frac2 + frac3)) / (2.0 * h)) / scale


@njit(cache=True)
def _split(value):
    """(high, low) halves of a double, high + low == value exactly (Veltkamp)."""
    t = value * _VELTKAMP
    high = t - (t - value)
    return high, value - high


@njit(cache=True)
def _compensated(total, value, error):
    """(total + value, error + the rounding error of that sum), |total| >= |value|."""
    new = total + value
    return new, error + ((total - new) + value)


def power(x, y):
    """x ** y as CPython computes it (the C library's pow), also for a constant y in compiled
    code."""
    return math.pow(x, y)


@intrinsic
def _c_pow(typingctx, x, y):
    """A call of the C library's pow that LLVM may not replace (nobuiltin)."""
    def codegen(context, builder, signature, arguments):
        double = ir.DoubleType()
        function = builder.module.globals.get("pow")
        if function is None:
            function = ir.Function(builder.module, ir.FunctionType(double, [double, double]), "pow")
            function.attributes.add("nobuiltin")
        return builder.call(function, arguments)
    return types.float64(types.float64, types.float64), codegen


@overload(power)
def _power_compiled(x, y):
    return lambda x, y: _c_pow(x, y)
