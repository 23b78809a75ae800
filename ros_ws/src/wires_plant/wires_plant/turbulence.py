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
    linear in between.
    """
    if severity not in SEVERITIES:
        raise ValueError(f"severity must be one of {SEVERITIES}, got {severity!r}")
    if not math.isfinite(altitude_m):
        raise ValueError("altitude_m must be finite")
    if not (math.isfinite(high_altitude_scale_m) and high_altitude_scale_m > 0.0):
        raise ValueError("high_altitude_scale_m must be finite and > 0 m")
    h_ft = max(altitude_m / FT, MIN_ALTITUDE_FT)
    if h_ft <= LOW_ALTITUDE_FT:
        return _low_altitude(h_ft, severity)
    high = _high_altitude(min(h_ft, HIGH_ALTITUDE_FT) * FT, severity, high_altitude_scale_m)
    if h_ft >= HIGH_ALTITUDE_FT:
        return _high_altitude(h_ft * FT, severity, high_altitude_scale_m)
    low = _low_altitude(LOW_ALTITUDE_FT, severity)
    f = (h_ft - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)

    def blend(lo, hi):
        return tuple((1.0 - f) * x + f * y for x, y in zip(lo, hi))
    return DrydenParameters(blend(low.sigma_mps, high.sigma_mps), blend(low.scale_length_m, high.scale_length_m))


def _low_altitude(h_ft, severity):
    factor = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * WIND_20FT_MPS[severity]
    sigma_uv = sigma_w / factor ** 0.4
    length_uv = h_ft / factor ** 1.2 * FT
    return DrydenParameters((sigma_uv, sigma_uv, sigma_w), (length_uv, length_uv, h_ft * FT))


def _high_altitude(altitude_m, severity, scale_length_m):
    table = _SIGMA_TABLE
    sigma = 0.0 if altitude_m > table["alt_m"][-1] else float(
        np.interp(altitude_m, table["alt_m"], table[f"{severity}_mps"]))
    return DrydenParameters((sigma,) * 3, (scale_length_m,) * 3)


_SERIES_TERMS = 16


def _exp_moments(h):
    """I_k = integral_0^h s^k e^{-2 s} ds for k = 0, 1, 2 (series for small h: no cancellation)."""
    if h < 0.1:
        sums = [0.0, 0.0, 0.0]
        term = h           # (-2)^n h^(n+1) / n!
        for n in range(_SERIES_TERMS):
            for k in range(3):
                sums[k] += term * h ** k / (n + k + 1)
            term *= -2.0 * h / (n + 1)
        return tuple(sums)
    e = math.exp(-2.0 * h)
    return ((1.0 - e) / 2.0, (1.0 - e * (1.0 + 2.0 * h)) / 4.0, (1.0 - e * (1.0 + 2.0 * h + 2.0 * h * h)) / 4.0)


def _second_order_coefficients(h):
    """(p11, p12, p21, p22, l11, l21, l22) of second_order_step_matrices, as floats."""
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
    p11, p12, p21, p22, l11, l21, l22 = _second_order_coefficients(h)
    return np.array([[p11, p12], [p21, p22]]), np.array([[l11, 0.0], [l21, l22]])


class DrydenTurbulence:
    """Dryden gust velocity (u_g, v_g, w_g) [m/s] in turbulence axes (x along the horizontal
    flight path, y right, z down), seeded, stationary from t = 0.

    parameters: DrydenParameters (constant) or a callable altitude_m -> DrydenParameters.
    """

    _SQRT3 = math.sqrt(3.0)

    def __init__(self, seed, parameters):
        if callable(parameters):
            self._parameters, self._constant = parameters, None
        else:
            self._parameters = lambda _altitude: parameters
            self._constant = self._validated(parameters)
        self._rng = np.random.default_rng(seed)
        # normalised states: u (1st order, variance 1), v and w (2nd order, covariance I/4)
        self._u = float(self._rng.standard_normal())
        self._v = [float(x) for x in 0.5 * self._rng.standard_normal(2)]
        self._w = [float(x) for x in 0.5 * self._rng.standard_normal(2)]
        self._xi = np.empty(5)
        self._coefficients = {}          # h -> second-order step coefficients (constant airspeed: one entry)

    @classmethod
    def mil_f_8785c(cls, seed, severity="moderate", sigma_scale=1.0, high_altitude_scale_m=HIGH_ALTITUDE_SCALE_M):
        """Altitude-dependent MIL-F-8785C turbulence, sigma multiplied by sigma_scale."""
        mil_f_8785c_parameters(0.0, severity, high_altitude_scale_m)     # validates the arguments
        if not (math.isfinite(sigma_scale) and sigma_scale >= 0.0):
            raise ValueError("sigma_scale must be finite and >= 0")

        def parameters(altitude_m):
            sigma, length = mil_f_8785c_parameters(altitude_m, severity, high_altitude_scale_m)
            return DrydenParameters(tuple(sigma_scale * s for s in sigma), length)
        return cls(seed, parameters)

    @staticmethod
    def _validated(parameters):
        sigma, length = parameters
        if len(sigma) != 3 or len(length) != 3 or not all(math.isfinite(s) and s >= 0.0 for s in sigma):
            raise ValueError("DrydenParameters.sigma_mps must be three finite values >= 0")
        if not all(math.isfinite(x) and x > 0.0 for x in length):
            raise ValueError("DrydenParameters.scale_length_m must be three finite values > 0")
        return tuple(map(float, sigma)), tuple(map(float, length))

    def _checked_parameters(self, altitude_m):
        return self._constant or self._validated(self._parameters(altitude_m))

    def velocity(self, altitude_m):
        """Current gust velocity (u_g, v_g, w_g) [m/s] scaled by sigma at altitude_m."""
        sigma, _ = self._checked_parameters(altitude_m)
        return np.array([sigma[0] * self._u,
                         sigma[1] * (self._v[0] + self._SQRT3 * self._v[1]),
                         sigma[2] * (self._w[0] + self._SQRT3 * self._w[1])])

    def _second_order(self, h):
        coefficients = self._coefficients.get(h)
        if coefficients is None:
            if len(self._coefficients) > 64:
                self._coefficients.clear()
            coefficients = self._coefficients[h] = _second_order_coefficients(h)
        return coefficients

    def step(self, dt, airspeed, altitude_m):
        """Advance by dt [s] at airspeed [m/s] and altitude [m]; return the new velocity."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError("dt must be finite and >= 0 s")
        if not (math.isfinite(airspeed) and airspeed > 0.0):
            raise ValueError("airspeed must be finite and > 0 m/s")
        _, length = self._checked_parameters(altitude_m)
        if dt > 0.0:
            xi = self._rng.standard_normal(out=self._xi).tolist()
            h_u = airspeed * dt / length[0]
            self._u = math.exp(-h_u) * self._u + math.sqrt(-math.expm1(-2.0 * h_u)) * xi[0]
            for state, h, n1, n2 in ((self._v, airspeed * dt / length[1], xi[1], xi[2]),
                                     (self._w, airspeed * dt / length[2], xi[3], xi[4])):
                p11, p12, p21, p22, l11, l21, l22 = self._second_order(h)
                z1, z2 = state
                state[0] = p11 * z1 + p12 * z2 + l11 * n1
                state[1] = p21 * z1 + p22 * z2 + l21 * n1 + l22 * n2
        return self.velocity(altitude_m)
