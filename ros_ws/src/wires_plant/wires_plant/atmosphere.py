"""1976 US Standard Atmosphere, 0-86 km geometric (layer model of shared/aero/AERO.md section 5.1).

Valid input range: geometric altitude -5 km .. 86 km (the 1976 standard tabulates from -5 km; the
first layer's lapse rate is extended below sea level). Outside it `us1976` raises ValueError;
a caller that must keep running (the plant) uses `clamp_altitude` and reports the flag.
Above 80 km the molecular-scale temperature T_M is returned (<= 0.04 % above the kinetic one);
density and speed of sound are exact there because they use T_M / M0.
"""
from collections import namedtuple

import math

import numpy as np
from numba import njit

Atmosphere = namedtuple("Atmosphere", "temperature_K pressure_Pa density_kgm3 speed_of_sound_mps")

EARTH_RADIUS_M = 6356766.0          # r0 (US76), H = r0 Z / (r0 + Z)
G0 = 9.80665                        # m/s^2
MOLAR_MASS = 28.9644                # kg/kmol, M0
GAS_CONSTANT = 8314.32              # J/(kmol K), R*
GAMMA = 1.4
MIN_ALTITUDE_M = -5000.0            # geometric
MAX_ALTITUDE_M = 86000.0            # geometric (H = 84.852 km)

# layer base geopotential altitude [m], lapse rate [K/m], base T_M [K], base pressure [Pa]
_BASE_H = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
_LAPSE = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])
_BASE_T = np.array([288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65])
_BASE_P = np.array([101325.0, 22632.06, 5474.889, 868.0187, 110.9063, 66.93887, 3.956420])
_HYDRO = G0 * MOLAR_MASS / GAS_CONSTANT   # g0 M0 / R* [K/m]


def geopotential_altitude(altitude_m):
    """Geopotential altitude H [m] of a geometric altitude Z [m]."""
    z = np.asarray(altitude_m, dtype=float)
    return EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z)


def clamp_altitude(altitude_m):
    """(altitude clipped to the valid range, True where it was clipped)."""
    if isinstance(altitude_m, float):
        clipped, flag = clamp_altitude_kernel(altitude_m)
        return clipped, bool(flag)
    z = np.asarray(altitude_m, dtype=float)
    clipped = np.clip(z, MIN_ALTITUDE_M, MAX_ALTITUDE_M)
    flag = clipped != z
    if clipped.ndim == 0:
        return float(clipped), bool(flag)
    return clipped, flag


@njit(cache=True, inline='always')
def us1976_kernel(z):
    """(temperature, pressure, density, speed of sound) at geometric altitude z [m] inside the
    valid range: the compiled single source of the scalar path (plant integrators)."""
    h = EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z)
    i = max(np.searchsorted(_BASE_H, h, side="right") - 1, 0)
    base_h, lapse, base_t, base_p = _BASE_H[i], _LAPSE[i], _BASE_T[i], _BASE_P[i]
    dh = h - base_h
    if lapse == 0.0:
        temperature = base_t
        pressure = base_p * math.exp(-_HYDRO * dh / base_t)
    else:
        temperature = base_t + lapse * dh
        pressure = base_p * (base_t / temperature) ** (_HYDRO / lapse)
    return (temperature, pressure, pressure * MOLAR_MASS / (GAS_CONSTANT * temperature),
            math.sqrt(GAMMA * GAS_CONSTANT * temperature / MOLAR_MASS))


@njit(cache=True, inline='always')
def clamp_altitude_kernel(z):
    """(z clipped to the valid range, 1 if clipped else 0), the compiled clamp_altitude."""
    clipped = min(max(z, MIN_ALTITUDE_M), MAX_ALTITUDE_M)
    return clipped, 1 if clipped != z else 0


def _us1976_float(z):
    """Scalar path of us1976 (plain floats, for the integrators)."""
    return Atmosphere(*us1976_kernel(z))


def us1976(altitude_m):
    """Atmosphere at geometric altitude [m]; scalar in -> floats out, array in -> arrays out."""
    if isinstance(altitude_m, float | int) and MIN_ALTITUDE_M <= altitude_m <= MAX_ALTITUDE_M:
        return _us1976_float(float(altitude_m))
    z = np.asarray(altitude_m, dtype=float)
    if not np.all(np.isfinite(z)) or np.any(z < MIN_ALTITUDE_M) or np.any(z > MAX_ALTITUDE_M):
        raise ValueError(f"altitude_m must be finite and within [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m")
    h = geopotential_altitude(z)
    layer = np.clip(np.searchsorted(_BASE_H, h, side="right") - 1, 0, len(_BASE_H) - 1)
    lapse = _LAPSE[layer]
    base_t = _BASE_T[layer]
    dh = h - _BASE_H[layer]
    temperature = base_t + lapse * dh
    isothermal = lapse == 0.0
    safe_lapse = np.where(isothermal, 1.0, lapse)
    pressure = _BASE_P[layer] * np.where(
        isothermal,
        np.exp(-_HYDRO * dh / base_t),
        (base_t / temperature) ** (_HYDRO / safe_lapse),
    )
    density = pressure * MOLAR_MASS / (GAS_CONSTANT * temperature)
    speed_of_sound = np.sqrt(GAMMA * GAS_CONSTANT * temperature / MOLAR_MASS)
    if z.ndim == 0:
        return Atmosphere(float(temperature), float(pressure), float(density), float(speed_of_sound))
    return Atmosphere(temperature, pressure, density, speed_of_sound)
