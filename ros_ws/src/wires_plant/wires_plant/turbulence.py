"""Dryden continuous turbulence by shaping filters (TM-600 2.4, MIL-F-8785C form).

Spectra in spatial frequency Omega [rad/m], one-sided (integral over 0..inf = sigma^2), with the
MIL-F-8785C form of the scale lengths (L_u, L_v, L_w appear as written; L_u = L_v = L_w = 1750 ft
above 2000 ft; NOT the MIL-HDBK-1797 form with 2 L_v, 2 L_w inside the spectra):
    Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
    Phi_v = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2
    Phi_w = sigma_w^2 (L_w / pi) (1 + 3 (L_w Omega)^2) / (1 + (L_w Omega)^2)^2     TM-600 (2.10)
Time domain with a = V / L: w_g is the output of TM-600 (2.11)-(2.13) driven by white noise of
two-sided intensity N = sigma^2 L / V (E[n(t) n(t+tau)] = N delta(tau)), which gives the
configured sigma in the time domain. The paper's N = sigma^2 L / (pi V) is the one-sided PSD level
and would give sigma / sqrt(pi) (REFERENCE A.2 item 7).

Simulation: each filter runs in normalised time tau = a t with unit-variance output, so the
state stays stationary when airspeed or altitude (a, sigma) change. Every step is discretised
exactly (transition e^{F h}, noise covariance integral of e^{F s} g g^T e^{F^T s}, h = a dt), so
the sampled output has exactly the configured sigma for any dt.
"""
import math
from collections import namedtuple
import numpy as np
from numba import njit

from .exact_math import power
from .wind import DATA_DIR, read_csv_columns

FT = 0.3048
KNOT = 0.514444
SEVERITIES = ("light", "moderate", "severe")
WIND_20FT_MPS = {"light": 15.0 * KNOT, "moderate": 30.0 * KNOT, "severe": 45.0 * KNOT}  # W20
HIGH_ALTITUDE_SCALE_M = 1750.0 * FT     # L_u = L_v = L_w above 2000 ft (MIL-F-8785C form)
LOW_ALTITUDE_FT, HIGH_ALTITUDE_FT, MIN_ALTITUDE_FT = 1000.0, 2000.0, 10.0

DrydenParameters = namedtuple("DrydenParameters", "sigma_mps scale_length_m")
"""Per component (u, v, w): sigma [m/s] and scale length [m], each a 3-tuple."""

_SIGMA_TABLE = read_csv_columns(DATA_DIR / "dryden_sigma_mil8785c.csv")


def vertical_shaping_filter(airspeed, scale_length_m, sigma_mps):
    """TM-600 (2.11)-(2.14): (F, g, c, N) with w_g = c z, z' = F z + g n, N two-sided intensity."""
    if not (math.isfinite(airspeed) and airspeed > 0.0):
        raise ValueError("airspeed must be finite and > 0 m/s")
    if not (math.isfinite(scale_length_m) and scale_length_m > 0.0):
        raise ValueError("scale_length_m must be finite and > 0 m")
    if not (math.isfinite(sigma_mps) and sigma_mps >= 0.0):
        raise ValueError("sigma_mps must be finite and >= 0 m/s")
    a = airspeed / scale_length_m
    F = np.array([[0.0, 1.0], [-a * a, -2.0 * a]])
    g = np.array([0.0, 1.0])
    c = np.array([a * a, math.sqrt(3.0) * a])          # TM-600 (2.13)
    return F, g, c, noise_intensity(airspeed, scale_length_m, sigma_mps)


def noise_intensity(airspeed, scale_length_m, sigma_mps):
    """Two-sided white-noise intensity N = sigma^2 L / V giving output sigma (REFERENCE A.2-7)."""
    return sigma_mps ** 2 * scale_length_m / airspeed


def mil_f_8785c_parameters(altitude_m, severity="moderate", high_altitude_scale_m=HIGH_ALTITUDE_SCALE_M):
    """Dryden sigma and scale lengths (u, v, w) at an altitude (AERO.md 5.3, MIL-F-8785C).

    Below 1000 ft the low-altitude model (altitude taken as height above ground, >= 10 ft),
    above 2000 ft the isotropic model with the figure-7 sigma table and L = high_altitude_scale_m,
    linear in between (dryden_parameters_kernel).
    """
    if not math.isfinite(altitude_m):
        raise ValueError("altitude_m must be finite")
    values = dryden_parameters_kernel(float(altitude_m),
                                      _mil_f_8785c_row(severity, 1.0, high_altitude_scale_m))
    return DrydenParameters(values[:3], values[3:])


def _mil_f_8785c_row(severity, sigma_scale, high_altitude_scale_m):
    """The kernel parameter row of MIL-F-8785C turbulence (DrydenTurbulence.kernel_parameters)."""
    if severity not in SEVERITIES:
        raise ValueError(f"severity must be one of {SEVERITIES}, got {severity!r}")
    if not (math.isfinite(high_altitude_scale_m) and high_altitude_scale_m > 0.0):
        raise ValueError("high_altitude_scale_m must be finite and > 0 m")
    if not (math.isfinite(sigma_scale) and sigma_scale >= 0.0):
        raise ValueError("sigma_scale must be finite and >= 0")
    altitudes, sigmas = _SIGMA_TABLE["alt_m"], _SIGMA_TABLE[f"{severity}_mps"]
    return np.concatenate([[_MIL_F_8785C, WIND_20FT_MPS[severity], sigma_scale,
                            high_altitude_scale_m, altitudes.size], altitudes, sigmas])


def _constant_row(parameters):
    """The kernel parameter row of constant parameters (validated)."""
    sigma, length = parameters
    if len(sigma) != 3 or len(length) != 3 or not all(math.isfinite(s) and s >= 0.0 for s in sigma):
        raise ValueError("DrydenParameters.sigma_mps must be three finite values >= 0")
    if not all(math.isfinite(x) and x > 0.0 for x in length):
        raise ValueError("DrydenParameters.scale_length_m must be three finite values > 0")
    return np.array([_CONSTANT, *map(float, sigma), *map(float, length)])


# kind (first value) of a kernel parameter row:
#   constant    [0, sigma_u, sigma_v, sigma_w, L_u, L_v, L_w]
#   MIL-F-8785C [1, W20, sigma scale, high-altitude L, n, table altitude [n], table sigma [n]]
_CONSTANT, _MIL_F_8785C = 0.0, 1.0


@njit(cache=True)
def dryden_parameters_kernel(altitude_m, parameters):
    """(sigma_u, sigma_v, sigma_w [m/s], L_u, L_v, L_w [m]) at a geometric altitude [m] of a
    kernel parameter row: the compiled single source of the Dryden parameters (MIL-F-8785C:
    mil_f_8785c_parameters, sigma times the row's scale)."""
    if parameters[0] == _CONSTANT:
        return (parameters[1], parameters[2], parameters[3], parameters[4], parameters[5],
                parameters[6])
    w20, scale, high_length, n = parameters[1], parameters[2], parameters[3], int(parameters[4])
    h_ft = max(altitude_m / FT, MIN_ALTITUDE_FT)
    if h_ft <= LOW_ALTITUDE_FT:
        su, sv, sw, lu, lv, lw = _low_altitude(h_ft, w20)
    elif h_ft >= HIGH_ALTITUDE_FT:
        sigma = _high_altitude_sigma(h_ft * FT, parameters[5:5 + n], parameters[5 + n:5 + 2 * n])
        su, sv, sw, lu, lv, lw = sigma, sigma, sigma, high_length, high_length, high_length
    else:              # linear from the low-altitude model at 1000 ft to the high-altitude one
        su0, sv0, sw0, lu0, lv0, lw0 = _low_altitude(LOW_ALTITUDE_FT, w20)
        sigma = _high_altitude_sigma(h_ft * FT, parameters[5:5 + n], parameters[5 + n:5 + 2 * n])
        f = (h_ft - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)
        su, sv, sw = (1.0 - f) * su0 + f * sigma, (1.0 - f) * sv0 + f * sigma, (1.0 - f) * sw0 + f * sigma
        lu = (1.0 - f) * lu0 + f * high_length
        lv = (1.0 - f) * lv0 + f * high_length
        lw = (1.0 - f) * lw0 + f * high_length
    return scale * su, scale * sv, scale * sw, lu, lv, lw


@njit(cache=True)
def _low_altitude(h_ft, w20):
    factor = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / factor ** 0.4
    length_uv = h_ft / factor ** 1.2 * FT
    return sigma_uv, sigma_uv, sigma_w, length_uv, length_uv, h_ft * FT


@njit(cache=True)
def _high_altitude_sigma(altitude_m, altitudes, sigmas):
    """Figure-7 sigma [m/s], zero above the table."""
    return 0.0 if altitude_m > altitudes[-1] else np.interp(altitude_m, altitudes, sigmas)


_SERIES_TERMS = 16


@njit(cache=True)
def _exp_moments(h):
    """I_k = integral_0^h s^k e^{-2 s} ds for k = 0, 1, 2 (series for small h: no cancellation)."""
    if h < 0.1:
        i0, i1, i2 = 0.0, 0.0, 0.0
        term = h           # (-2)^n h^(n+1) / n!
        for n in range(_SERIES_TERMS):
            i0 += term / (n + 1)
            i1 += term * h / (n + 2)
            i2 += term * power(h, 2.0) / (n + 3)        # CPython's h ** 2 (exact_math)
            term *= -2.0 * h / (n + 1)
        return i0, i1, i2
    e = math.exp(-2.0 * h)
    return ((1.0 - e) / 2.0, (1.0 - e * (1.0 + 2.0 * h)) / 4.0, (1.0 - e * (1.0 + 2.0 * h + 2.0 * h * h)) / 4.0)


@njit(cache=True)
def _second_order_coefficients(h):
    """(p11, p12, p21, p22, l11, l21, l22) of second_order_step_matrices."""
    e = math.exp(-h)
    i0, i1, i2 = _exp_moments(h)
    q11, q12, q22 = i2, i1 - i2, i0 - 2.0 * i1 + i2
    l11 = math.sqrt(q11)
    l21 = q12 / l11
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    return e * (1.0 + h), e * h, -e * h, e * (1.0 - h), l11, l21, l22


def second_order_step_matrices(h):
    """Exact discretisation of dz/dtau = [[0,1],[-1,-2]] z + [0,1]^T n (unit intensity) over h.

    Returns (Phi, Lchol): z+ = Phi z + Lchol xi, xi ~ N(0, I); stationary covariance I/4, so
    y = z1 + sqrt(3) z2 has unit variance (TM-600 (2.11)-(2.13) in normalised time).
    """
    p11, p12, p21, p22, l11, l21, l22 = _second_order_coefficients(float(h))
    return np.array([[p11, p12], [p21, p22]]), np.array([[l11, 0.0], [l21, l22]])


# DrydenTurbulence.state: normalised filter states u (1st order, variance 1), v and w (2nd order,
# covariance I/4), the next unused noise row, then rows of 5 standard normal draws
_U, _V, _W, _CURSOR, _NOISE = 0, 1, 3, 5, 6
NOISE_ROWS = 256
_SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def dryden_noise_rows(state):
    """Unused noise rows of a DrydenTurbulence.state."""
    return (state.shape[0] - _NOISE) // 5 - int(state[_CURSOR])


@njit(cache=True)
def dryden_velocity_kernel(state, parameters, altitude_m):
    """Gust velocity (u_g, v_g, w_g) [m/s] of the filter state, scaled by sigma at altitude_m."""
    su, sv, sw, _, _, _ = dryden_parameters_kernel(altitude_m, parameters)
    return (su * state[_U], sv * (state[_V] + _SQRT3 * state[_V + 1]),
            sw * (state[_W] + _SQRT3 * state[_W + 1]))


@njit(cache=True)
def dryden_step_kernel(state, parameters, dt, airspeed, altitude_m):
    """Advance the filter state by dt [s] at airspeed [m/s] and altitude [m] (one noise row if
    dt > 0; the caller leaves at least one) and return the new velocity: the compiled single
    source of the Dryden filter (DrydenTurbulence.step, the environment's sample grid)."""
    _, _, _, lu, lv, lw = dryden_parameters_kernel(altitude_m, parameters)
    if dt > 0.0:
        row = _NOISE + 5 * int(state[_CURSOR])
        state[_CURSOR] += 1.0
        h_u = airspeed * dt / lu
        state[_U] = math.exp(-h_u) * state[_U] + math.sqrt(-math.expm1(-2.0 * h_u)) * state[row]
        _second_order_step(state, _V, airspeed * dt / lv, state[row + 1], state[row + 2])
        _second_order_step(state, _W, airspeed * dt / lw, state[row + 3], state[row + 4])
    return dryden_velocity_kernel(state, parameters, altitude_m)


@njit(cache=True)
def _second_order_step(state, i, h, n1, n2):
    """state[i:i + 2] of a second-order filter over normalised time h, noise draws n1, n2."""
    p11, p12, p21, p22, l11, l21, l22 = _second_order_coefficients(h)
    z1, z2 = state[i], state[i + 1]
    state[i] = p11 * z1 + p12 * z2 + l11 * n1
    state[i + 1] = p21 * z1 + p22 * z2 + l21 * n1 + l22 * n2


class DrydenTurbulence:
    """Dryden gust velocity (u_g, v_g, w_g) [m/s] in turbulence axes (x along the horizontal
    flight path, y right, z down), seeded, stationary from t = 0.

    parameters: DrydenParameters (constant); `mil_f_8785c` gives the altitude-dependent form.
    The filter state and the noise drawn ahead (`state`, dryden_step_kernel) are one array the
    compiled plant step advances in place; the noise is drawn from the seeded generator in
    blocks, the same sequence as one draw of 5 per step.
    """

    def __init__(self, seed, parameters, _row=None):
        self.kernel_parameters = _constant_row(parameters) if _row is None else _row
        self.kernel_parameters.setflags(write=False)
        self._rng = np.random.default_rng(seed)
        self.state = np.zeros(_NOISE)
        self.state[_U] = self._rng.standard_normal()
        self.state[_V:_V + 2] = 0.5 * self._rng.standard_normal(2)
        self.state[_W:_W + 2] = 0.5 * self._rng.standard_normal(2)
        self.reserve_noise(NOISE_ROWS)

    @classmethod
    def mil_f_8785c(cls, seed, severity="moderate", sigma_scale=1.0, high_altitude_scale_m=HIGH_ALTITUDE_SCALE_M):
        """Altitude-dependent MIL-F-8785C turbulence, sigma multiplied by sigma_scale."""
        return cls(seed, None, _mil_f_8785c_row(severity, sigma_scale, high_altitude_scale_m))

    def reserve_noise(self, rows):
        """At least `rows` unused noise rows: when fewer are left, a new state array holds the
        unused rows first, then new draws (NOISE_ROWS or `rows` in all)."""
        left = dryden_noise_rows(self.state)
        if left >= rows:
            return
        capacity = max(NOISE_ROWS, rows)
        state = np.empty(_NOISE + 5 * capacity)
        state[:_NOISE] = self.state[:_NOISE]
        noise = state[_NOISE:].reshape(capacity, 5)
        noise[:left] = self.state[self.state.size - 5 * left:].reshape(left, 5)
        noise[left:] = self._rng.standard_normal((capacity - left, 5))
        state[_CURSOR] = 0.0
        self.state = state

    def velocity(self, altitude_m):
        """Current gust velocity (u_g, v_g, w_g) [m/s] scaled by sigma at altitude_m."""
        return np.array(dryden_velocity_kernel(self.state, self.kernel_parameters, float(altitude_m)))

    def step(self, dt, airspeed, altitude_m):
        """Advance by dt [s] at airspeed [m/s] and altitude [m]; return the new velocity."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError("dt must be finite and >= 0 s")
        if not (math.isfinite(airspeed) and airspeed > 0.0):
            raise ValueError("airspeed must be finite and > 0 m/s")
        if not math.isfinite(altitude_m):
            raise ValueError("altitude_m must be finite")
        self.reserve_noise(1)
        return np.array(dryden_step_kernel(self.state, self.kernel_parameters, float(dt),
                                           float(airspeed), float(altitude_m)))
