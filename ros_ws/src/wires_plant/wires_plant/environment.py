"""Wind environment: steady profile + 1-cosine gusts + Dryden turbulence, in NED [m/s].

`Environment.wind_ned(t, position_ned)` is the callable SixDofPlant takes (and `wind_rate_ned`
its time derivative). Turbulence is sampled on a fixed time grid (`sample_time_s`) and linearly
interpolated, so the wind does not depend on how often or at which sub-steps it is queried
(lockstep determinism); queries may go back at most one grid interval. The frozen-field
quantities that need the flight state (gust penetration speed, turbulence axes) come from
`set_air_path(airspeed, heading)`, which the plant calls once per step.
"""
import math

import numpy as np
from numba import njit

from wires_plant.gusts import OneMinusCosineGust, gust_profile_kernel, gust_slope_kernel
from wires_plant.turbulence import (HIGH_ALTITUDE_SCALE_M, DrydenTurbulence, dryden_noise_rows,
                                    dryden_step_kernel, dryden_velocity_kernel)
from wires_plant.wind import WindProfile, profile_wind_kernel

GUST_AXES_NED = {"north": (1.0, 0.0, 0.0), "east": (0.0, 1.0, 0.0), "down": (0.0, 0.0, 1.0)}


# environment_kernel status bits (0: the wind is valid)
BEFORE_BUFFER = 8          # queried before the turbulence sample grid's interval
NOISE_EXHAUSTED = 16       # the turbulence filter needs more noise rows (turbulence_state)
# Environment.turbulence_grid: [started, k, v(k ts) (3), v((k + 1) ts) (3)] of the turbulence sample grid
_STARTED, _K, _PREVIOUS, _NEXT = 0, 1, 2, 5
_NO_TURBULENCE = np.zeros(0)


class Environment:
    """wind: WindProfile or None; gusts: OneMinusCosineGust list; turbulence: DrydenTurbulence or None."""

    def __init__(self, wind=None, gusts=(), turbulence=None, airspeed_mps=100.0, heading_rad=0.0,
                 sample_time_s=0.01, origin_height_m=0.0):
        if not (math.isfinite(sample_time_s) and sample_time_s > 0.0):
            raise ValueError("sample_time_s must be finite and > 0 s")
        if not math.isfinite(origin_height_m):
            raise ValueError("origin_height_m must be finite")
        self.wind, self.gusts, self.turbulence = wind, tuple(gusts), turbulence
        self.sample_time_s, self.origin_height_m = float(sample_time_s), float(origin_height_m)
        empty = np.zeros(0)
        self._profile = wind.kernel_tables if wind is not None else (empty, empty, empty)
        self._gust_table = np.array([g.kernel_row for g in self.gusts]).reshape(-1, 6)
        self._turbulence_parameters = (turbulence.kernel_parameters if turbulence is not None
                                       else _NO_TURBULENCE)
        self.set_air_path(airspeed_mps, heading_rad)
        self.turbulence_grid = np.zeros(8)

    @classmethod
    def from_scenario(cls, environment, airspeed_mps, heading_rad=0.0, sample_time_s=0.01):
        """From the scenario's `environment` section (wires_msgs.scenario attribute layout)."""
        w = environment.wind
        wind = WindProfile.scaled_preset(w.profile, w.direction_from_deg, w.scale)
        gusts = []
        for i, g in enumerate(environment.gusts):
            if g.axis not in GUST_AXES_NED:
                raise ValueError(f"environment.gusts[{i}].axis: '{g.axis}' not supported by the NED "
                                 f"environment (use one of {tuple(GUST_AXES_NED)})")
            gusts.append(OneMinusCosineGust(g.amplitude_mps, g.length_m, g.start_s, GUST_AXES_NED[g.axis]))
        t = environment.turbulence
        turbulence = None
        if t.enabled:
            turbulence = DrydenTurbulence.mil_f_8785c(t.seed, t.intensity, t.sigma_scale,
                                                      t.scale_length_m or HIGH_ALTITUDE_SCALE_M)
        return cls(wind, gusts, turbulence, airspeed_mps, heading_rad, sample_time_s)

    def set_air_path(self, airspeed_mps, heading_rad=0.0):
        """Airspeed [m/s] (gust penetration, turbulence filter speed) and heading [rad] of the
        turbulence x axis (horizontal flight path) for the following queries."""
        if not (math.isfinite(airspeed_mps) and airspeed_mps > 0.0):
            raise ValueError("airspeed_mps must be finite and > 0 m/s")
        if not math.isfinite(heading_rad):
            raise ValueError("heading_rad must be finite")
        self.airspeed_mps = float(airspeed_mps)
        self.cos_heading, self.sin_heading = math.cos(heading_rad), math.sin(heading_rad)

    @property
    def kernel_parameters(self):
        """(origin height, profile tables (3, empty without a profile), gust table [n, 6] of
        OneMinusCosineGust.kernel_row, turbulence sample time, DrydenTurbulence.kernel_parameters
        (empty without turbulence)): environment_kernel's constant arguments."""
        return (self.origin_height_m, *self._profile, self._gust_table, self.sample_time_s,
                self._turbulence_parameters)

    def turbulence_state(self, duration_s):
        """DrydenTurbulence.state (empty without turbulence), environment_kernel's argument,
        with noise for the queries of the next duration_s [s] (a compiled plant step cannot
        stop to draw)."""
        if self.turbulence is None:
            return _NO_TURBULENCE
        self.turbulence.reserve_noise(int(duration_s / self.sample_time_s) + 2)
        return self.turbulence.state

    def _wind(self, t, position_ned, airspeed, with_rate):
        if not math.isfinite(t):
            raise ValueError("t must be finite")
        airspeed = self.airspeed_mps if airspeed is None else airspeed
        if (self.gusts or self.turbulence is not None) and not (math.isfinite(airspeed)
                                                                and airspeed > 0.0):
            raise ValueError("airspeed must be finite and > 0 m/s")
        down = float(position_ned[2])
        if self.turbulence is not None and not math.isfinite(down):
            raise ValueError("position_ned must be finite")
        while True:
            *wind, status = environment_kernel(t, down, *self.kernel_parameters, airspeed,
                                               with_rate, self.cos_heading, self.sin_heading,
                                               self.turbulence_grid, self.turbulence_state(0.0))
            if status != NOISE_EXHAUSTED:     # a long way ahead of the grid: more noise, go on
                break
        if status:
            raise ValueError(f"wind queried at t = {t} s before the turbulence buffer "
                             f"({self.turbulence_grid[_K] * self.sample_time_s} s)")
        return wind

    def wind_ned(self, t, position_ned, airspeed=None):
        """Total wind velocity NED [m/s] at time t [s] and map_ned position [m]."""
        return np.array(self._wind(t, position_ned, airspeed, False)[:3])

    def wind_rate_ned(self, t, position_ned, airspeed=None):
        """d/dt of the gust and turbulence wind [m/s^2] (steady profile's altitude change excluded)."""
        return np.array(self._wind(t, position_ned, airspeed, True)[3:])


@njit(cache=True, inline='always')
def environment_kernel(t, down, origin_height, heights, speeds, directions, gusts, sample_time,
                       turbulence_parameters, airspeed, with_rate, cos_heading, sin_heading, grid,
                       turbulence):
    """(wind north, east, down [m/s], and with_rate its gust and turbulence rate [m/s^2], else
    zeros, status) at time t, altitude origin_height - down: the steady profile, the 1-cosine
    gusts (penetration speed `airspeed`) and the turbulence sample grid (turbulence_samples_kernel,
    axes x along the heading); the compiled single source of Environment.wind_ned /
    wind_rate_ned and the plant's compiled step. heights.size == 0: no steady profile;
    turbulence.size == 0: no turbulence. status BEFORE_BUFFER / NOISE_EXHAUSTED: no wind."""
    if heights.shape[0]:
        n, e, d = profile_wind_kernel(origin_height - down, heights, speeds, directions)
    else:
        n, e, d = 0.0, 0.0, 0.0
    rn, re, rd = 0.0, 0.0, 0.0
    for i in range(gusts.shape[0]):
        amplitude, length, start = gusts[i, 0], gusts[i, 1], gusts[i, 2]
        distance = airspeed * (t - start)
        speed = gust_profile_kernel(distance, amplitude, length)
        n, e, d = n + speed * gusts[i, 3], e + speed * gusts[i, 4], d + speed * gusts[i, 5]
        if with_rate:
            rate = airspeed * gust_slope_kernel(distance, amplitude, length)   # TM-600 (2.8)
            rn, re, rd = rn + rate * gusts[i, 3], re + rate * gusts[i, 4], rd + rate * gusts[i, 5]
    if turbulence.shape[0] == 0:
        return n, e, d, rn, re, rd, 0
    f, status = turbulence_samples_kernel(t, origin_height - down, airspeed, sample_time, grid,
                                          turbulence, turbulence_parameters)
    if status:
        return n, e, d, rn, re, rd, status
    v0, v1 = grid[_PREVIOUS:_NEXT], grid[_NEXT:]
    x, y, z = ((1.0 - f) * v0[0] + f * v1[0], (1.0 - f) * v0[1] + f * v1[1],
               (1.0 - f) * v0[2] + f * v1[2])
    n, e, d = (n + (cos_heading * x - sin_heading * y), e + (sin_heading * x + cos_heading * y),
               d + z)
    if with_rate:
        x, y, z = ((v1[0] - v0[0]) / sample_time, (v1[1] - v0[1]) / sample_time,
                   (v1[2] - v0[2]) / sample_time)
        rn, re, rd = (rn + (cos_heading * x - sin_heading * y),
                      re + (sin_heading * x + cos_heading * y), rd + z)
    return n, e, d, rn, re, rd, 0


@njit(cache=True)
def turbulence_samples_kernel(t, altitude, airspeed, sample_time, grid, turbulence, parameters):
    """(fraction, status) of the grid interval k ts <= t <= (k + 1) ts holding t: the filter
    (dryden_step_kernel) advanced sample by sample to it, at this query's altitude and airspeed
    (grid from t = 0, started by the first query); grid[2:8] the velocities at both ends.
    Queries may go back at most one interval (else BEFORE_BUFFER)."""
    ts = sample_time
    if grid[_STARTED] == 0.0:
        if dryden_noise_rows(turbulence) < 1:
            return 0.0, NOISE_EXHAUSTED
        _store_velocity(grid, _PREVIOUS, dryden_velocity_kernel(turbulence, parameters, altitude))
        _store_velocity(grid, _NEXT, dryden_step_kernel(turbulence, parameters, ts, airspeed,
                                                        altitude))
        grid[_STARTED], grid[_K] = 1.0, 0.0
    k = grid[_K]
    if t < k * ts - 1e-9 * ts:
        return 0.0, BEFORE_BUFFER
    while t > (k + 1.0) * ts + 1e-9 * ts:
        if dryden_noise_rows(turbulence) < 1:
            return 0.0, NOISE_EXHAUSTED
        _store_velocity(grid, _PREVIOUS, (grid[_NEXT], grid[_NEXT + 1], grid[_NEXT + 2]))
        _store_velocity(grid, _NEXT, dryden_step_kernel(turbulence, parameters, ts, airspeed,
                                                        altitude))
        k += 1.0
        grid[_K] = k
    return min(max(t / ts - k, 0.0), 1.0), 0


@njit(cache=True)
def _store_velocity(grid, at, velocity):
    grid[at], grid[at + 1], grid[at + 2] = velocity
