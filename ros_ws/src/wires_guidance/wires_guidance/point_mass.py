"""Point-mass glide prediction, thesis (C-1) with its signs corrected, vectorised over a population.

Corrected equations (docs/DESIGN.md section 7, gamma positive up), air-relative V, gamma, chi:
  V_dot = -g sin(gamma) - D/m;  V gamma_dot = L cos(Phi)/m - g cos(gamma);
  V cos(gamma) chi_dot = L sin(Phi)/m;  h_dot = V sin(gamma);
  north_dot = V cos(gamma) cos(chi) + W_n(h);  east_dot = V cos(gamma) sin(chi) + W_e(h).
The steady horizontal wind W(h) moves the vehicle; its altitude gradient adds the wind-shear
inertial terms -dW/dt projected on the wind axes (the plant integrates the ground velocity, so a
shear changes the airspeed): omitted by the thesis, switchable here. A constant wind bias b
(`with_wind_bias`: the guidance's estimate of the truth minus its profile, vertical included)
adds to the kinematics only: north_dot += b_n, east_dot += b_e, h_dot = V sin(gamma) - b_d (a
constant wind has no inertial term; the shear term takes the ground h_dot, dW/dt = dW/dh h_dot).
A polar scale (`with_polar_scale`: the guidance's estimate of the truth's lift and drag per mass
against its model's, polar_estimate.py) multiplies the trimmed CL and CD.

The atmosphere (`wires_plant.atmosphere.us1976`), the CL/CD database
(`wires_plant.aero_database.AeroDatabase.trimmed_lift_drag`, the trimmed polar), the wind callable and the altitude-only
alpha schedule are sampled once into 1-D tables at construction. The CL/CD table of a schedule is
sampled at the database's own Mach breakpoints, so it reproduces the database's linear
interpolation exactly; atmosphere and wind are sampled every `table_step_m`.
Integration: fixed-step RK4 of the whole population (state arrays (N,)); the crossing of the
terminal altitude is located on the cubic Hermite interpolant of the last step.
Two integrators, one algorithm: `predict_series` (the GA's path: bank Fourier series under an
AlphaSchedule) runs the compiled kernel of kernels.py on the same tables; `predict` (numpy, any
bank/alpha callables: predict_trajectory) is the general path and the kernel's test reference.
"""
import copy
import dataclasses
import math

import numpy as np

from wires_guidance import kernels
from wires_plant.aero_database import AeroDatabase
from wires_plant.atmosphere import G0, MAX_ALTITUDE_M, MIN_ALTITUDE_M, us1976
from wires_plant.frames import quat_to_dcm, quat_to_euler
from wires_plant.vehicle import VehicleParameters

STATE_NAMES = ("airspeed", "flight_path_angle", "heading", "altitude", "north", "east")
V, GAMMA, CHI, H, NORTH, EAST = range(len(STATE_NAMES))
_KEY_OFFSET = 100.0        # Mach-key offset between the bands of a scheduled CL/CD table
MAX_BANK_RAD = math.radians(89.0)   # GlideState.from_odometry holds the roll within this


def _finite(name, value):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


@dataclasses.dataclass(frozen=True)
class GlideState:
    """Initial condition of a prediction: air-relative velocity (wind axes), NED position.

    heading_rad: azimuth chi of the air-relative velocity, clockwise from north;
    flight_path_angle_rad: gamma of the air-relative velocity, positive up;
    altitude_m: geometric altitude above sea level (the prediction's vertical coordinate).
    """
    north_m: float
    east_m: float
    altitude_m: float
    airspeed_mps: float
    flight_path_angle_rad: float
    heading_rad: float
    bank_rad: float = 0.0

    def __post_init__(self):
        for field in dataclasses.fields(self):
            object.__setattr__(self, field.name, _finite(field.name, getattr(self, field.name)))
        if not MIN_ALTITUDE_M <= self.altitude_m <= MAX_ALTITUDE_M:
            raise ValueError(f"altitude_m must be within [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m")
        if self.airspeed_mps <= 0.0:
            raise ValueError("airspeed_mps must be > 0")
        if abs(self.flight_path_angle_rad) >= 0.5 * math.pi:
            raise ValueError("flight_path_angle_rad must be within (-pi/2, pi/2)")
        if abs(self.bank_rad) >= 0.5 * math.pi:
            raise ValueError("bank_rad must be within (-pi/2, pi/2)")

    @classmethod
    def from_ground_velocity(cls, north_m, east_m, altitude_m, velocity_ned, wind_ned, bank_rad=0.0):
        """State from the ground velocity and the wind (both NED [m/s]): v_air = v_ground - wind."""
        air = np.asarray(velocity_ned, dtype=float) - np.asarray(wind_ned, dtype=float)
        if air.shape != (3,):
            raise ValueError("velocity_ned and wind_ned must be 3-vectors")
        speed = float(np.linalg.norm(air))
        if not speed > 0.0:
            raise ValueError("velocity_ned - wind_ned must be non-zero (airspeed > 0)")
        return cls(north_m, east_m, altitude_m, speed, math.asin(-air[2] / speed),
                   math.atan2(air[1], air[0]), bank_rad)

    @classmethod
    def from_odometry(cls, position_ned, altitude_m, quaternion_wxyz, velocity_body, wind_ned):
        """State from odometry (map_ned position, attitude, body ground velocity), an altitude
        and the wind NED; the bank is the Euler roll, held within +-MAX_BANK_RAD."""
        velocity_ned = quat_to_dcm(quaternion_wxyz) @ np.asarray(velocity_body, dtype=float)
        roll = float(np.clip(quat_to_euler(quaternion_wxyz)[0], -MAX_BANK_RAD, MAX_BANK_RAD))
        return cls.from_ground_velocity(float(position_ned[0]), float(position_ned[1]), altitude_m,
                                        velocity_ned, wind_ned, roll)

    def vector(self):
        """State vector in STATE_NAMES order."""
        return np.array([self.airspeed_mps, self.flight_path_angle_rad, self.heading_rad,
                         self.altitude_m, self.north_m, self.east_m])


@dataclasses.dataclass(frozen=True)
class AlphaSchedule:
    """Angle of attack by altitude (appendix C): high_alpha at and above the switch altitude."""
    switch_altitude_m: float = 12000.0
    high_alpha_rad: float = math.radians(20.0)
    low_alpha_rad: float = math.radians(12.0)

    def __post_init__(self):
        for field in dataclasses.fields(self):
            object.__setattr__(self, field.name, _finite(field.name, getattr(self, field.name)))
        for name in ("high_alpha_rad", "low_alpha_rad"):
            if not -0.5 * math.pi < getattr(self, name) < 0.5 * math.pi:
                raise ValueError(f"{name} must be within (-pi/2, pi/2)")

    def alpha(self, altitude_m):
        """Commanded alpha [rad] at altitude [m] (array in -> array out)."""
        if isinstance(altitude_m, float):       # one step's command: no array round trip
            return self.high_alpha_rad if altitude_m >= self.switch_altitude_m \
                else self.low_alpha_rad
        return np.where(np.asarray(altitude_m) >= self.switch_altitude_m,
                        self.high_alpha_rad, self.low_alpha_rad)


@dataclasses.dataclass
class Prediction:
    """Result of `PointMassModel.predict` for N individuals.

    landing_state[:, i]: state (STATE_NAMES) at the terminal-altitude crossing, or the last state
    where `landed[i]` is False (time limit reached, or a non-finite state: `valid[i]` False).
    path_length_m: flown ground-track length integral |v_ground| dt up to the landing.
    times (T,), states (T, 6, N): the recorded steps when `record=True` (else None); the last row
    of a landed individual is its landing state.
    """
    landing_time_s: np.ndarray
    landing_state: np.ndarray
    path_length_m: np.ndarray
    landed: np.ndarray
    valid: np.ndarray
    times: np.ndarray = None
    states: np.ndarray = None


class _ScheduledLiftDrag:
    """CL + i CD of an AlphaSchedule as one 1-D table over the key Mach + band * offset.

    Each band's segment is padded with its edge values out to Mach 0 and offset/2, so the key
    needs no clipping (the database clamps Mach the same way).
    """

    def __init__(self, aero, schedule, polar):
        mach = aero.mach if aero.mach.size > 1 else np.array([0.0, 1.0])
        if mach[-1] >= 0.5 * _KEY_OFFSET:
            raise ValueError(f"aero database Mach breakpoints must stay below {0.5 * _KEY_OFFSET}")
        keys, values = [], []
        for band, alpha in enumerate((schedule.low_alpha_rad, schedule.high_alpha_rad)):
            cl, cd = polar(np.full(mach.size, alpha), mach)
            padded_mach = np.concatenate([[mach[0] - 1.0], mach, [0.5 * _KEY_OFFSET]])
            keys.append(padded_mach + band * _KEY_OFFSET)
            table = cl + 1j * cd
            values.append(np.concatenate([table[:1], table, table[-1:]]))
        self.switch_altitude_m = schedule.switch_altitude_m
        self.keys, self.values = np.concatenate(keys), np.concatenate(values)

    def __call__(self, time_s, altitude_m, mach, band=None):
        """CL + i CD; `band` (key offsets, 0 or _KEY_OFFSET) forces the band, None: from altitude."""
        if band is None:
            band = _KEY_OFFSET * (altitude_m >= self.switch_altitude_m)
        return np.interp(mach + band, self.keys, self.values)


class _CommandedLiftDrag:
    """CL, CD of the model's polar at alpha = alpha_of(time, altitude)."""

    switch_altitude_m = None

    def __init__(self, polar, alpha_of):
        self.polar, self.alpha_of = polar, alpha_of

    def __call__(self, time_s, altitude_m, mach, band=None):
        """CL + i CD."""
        cl, cd = self.polar(self.alpha_of(time_s, altitude_m), mach)
        return cl + 1j * cd


class PointMassModel:
    """Tables and integrator of the point-mass glide (C-1, corrected) for one vehicle and wind.

    wind_ned: callable altitude [m] -> (north, east, down) steady wind [m/s] (down is ignored:
    the steady wind is horizontal), or None for calm air; `with_wind_bias` adds a constant wind
    (NED, vertical included) to a copy sharing the tables. Tables span
    [min_altitude_m, max_altitude_m]; outside they are held constant. The sampled wind is
    averaged over wind_smoothing_m of altitude (a piecewise-linear profile's kinks and its
    gradient's jumps would reduce the fixed-step RK4 to low order; the average moves the wind by
    at most (slope change) * width / 8, a few cm/s for the shipped profiles).
    """

    def __init__(self, vehicle=None, aero=None, wind_ned=None, gravity_mps2=G0,
                 min_altitude_m=-1000.0, max_altitude_m=30000.0, table_step_m=10.0,
                 wind_shear=True, wind_smoothing_m=200.0):
        self.vehicle = vehicle if vehicle is not None else VehicleParameters.load()
        self.aero = aero if aero is not None else AeroDatabase.load()
        self.gravity = _finite("gravity_mps2", gravity_mps2)
        if self.gravity <= 0.0:
            raise ValueError("gravity_mps2 must be > 0")
        if not MIN_ALTITUDE_M <= min_altitude_m < max_altitude_m <= MAX_ALTITUDE_M:
            raise ValueError(f"min_altitude_m < max_altitude_m must lie within "
                             f"[{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m")
        if not (math.isfinite(wind_smoothing_m) and wind_smoothing_m >= 0.0):
            raise ValueError("wind_smoothing_m must be finite and >= 0")
        if not 0.0 < table_step_m <= 0.1 * (max_altitude_m - min_altitude_m):
            raise ValueError("table_step_m must be > 0 and at most a tenth of the altitude span")
        count = int(math.ceil((max_altitude_m - min_altitude_m) / table_step_m)) + 1
        self.altitude_grid = np.linspace(min_altitude_m, max_altitude_m, count)
        air = us1976(self.altitude_grid)
        # q S / m per V^2 (for L/m, D/m) and 1/a (for Mach), as one complex table
        self._air_table = (0.5 * air.density_kgm3 * self.vehicle.wing_area_m2 / self.vehicle.mass_kg
                           + 1j / air.speed_of_sound_mps)
        self.has_wind = wind_ned is not None
        self.wind_shear = bool(wind_shear) and self.has_wind
        if self.has_wind:
            wind = np.array([np.asarray(wind_ned(h), dtype=float).reshape(3)
                             for h in self.altitude_grid])
            if not np.all(np.isfinite(wind)):
                raise ValueError("wind_ned returned a non-finite value")
            horizontal = wind[:, 0] + 1j * wind[:, 1]
            cells = max(1, int(round(wind_smoothing_m / table_step_m)))
            if cells > 1:   # moving average: removes the profile's kinks, which cost RK4 its order
                padded = np.pad(horizontal, (cells // 2, cells - 1 - cells // 2), mode="edge")
                horizontal = np.convolve(padded, np.full(cells, 1.0 / cells), mode="valid")
            self._wind_table = horizontal
            self._shear_table = np.gradient(horizontal, self.altitude_grid)
        self._schedules = {}
        self._kernel_tables = {}
        columns = np.zeros((count, 6))   # the same tables as rows, for the compiled kernel
        columns[:, kernels.AIR_QSM] = self._air_table.real
        columns[:, kernels.AIR_INV_SOUND] = self._air_table.imag
        if self.has_wind:
            columns[:, kernels.WIND_N], columns[:, kernels.WIND_E] = horizontal.real, horizontal.imag
            columns[:, kernels.SHEAR_N] = self._shear_table.real
            columns[:, kernels.SHEAR_E] = self._shear_table.imag
        self._altitude_rows = columns
        self.wind_bias_ned = None
        self.polar_scale = None      # (lift, drag) multipliers of the trimmed polar; None: 1, 1

    def with_wind_bias(self, bias_ned):
        """A copy of the model (tables shared) whose wind is the profile plus the constant wind
        `bias_ned` (north, east, down) [m/s]; None or zeros: the profile alone."""
        model = copy.copy(self)
        model.wind_bias_ned = None
        if bias_ned is not None:
            bias = np.array(bias_ned, dtype=float).reshape(3)
            if not np.all(np.isfinite(bias)):
                raise ValueError("wind bias must be finite")
            if np.any(bias != 0.0):
                model.wind_bias_ned = bias
        return model

    def with_polar_scale(self, polar_scale):
        """A copy of the model whose trimmed CL and CD are multiplied by polar_scale = (lift,
        drag) (its own CL/CD tables; atmosphere and wind tables shared); None or (1, 1): this
        model's polar."""
        if polar_scale is None:
            return self
        lift, drag = (_finite("polar scale", v) for v in polar_scale)
        if not (lift > 0.0 and drag > 0.0):
            raise ValueError(f"polar scale must be > 0, got {polar_scale}")
        if (lift, drag) == (1.0, 1.0):
            return self
        model = copy.copy(self)
        model.polar_scale = (lift, drag)
        model._schedules, model._kernel_tables = {}, {}
        return model

    def trimmed_lift_drag(self, alpha_rad, mach):
        """(CL, CD) the prediction flies: the database's trimmed polar, times the polar scale."""
        cl, cd = self.aero.trimmed_lift_drag(alpha_rad, mach)
        if self.polar_scale is None:
            return cl, cd
        return cl * self.polar_scale[0], cd * self.polar_scale[1]

    def lift_drag_per_mass(self, airspeed_mps, alpha_rad, altitude_m):
        """(L/m, D/m) [m/s^2] of the prediction at one flight condition (trimmed polar at alpha,
        Mach from the model's atmosphere): what a measured specific force is compared with."""
        air = np.interp(float(altitude_m), self.altitude_grid, self._air_table)
        cl, cd = self.trimmed_lift_drag(float(alpha_rad), airspeed_mps * air.imag)
        dynamic = air.real * airspeed_mps * airspeed_mps       # q S / m
        return cl * dynamic, cd * dynamic

    def steady_wind_ned(self, altitude_m):
        """The prediction's profile wind (north, east, 0) [m/s] at altitude_m (smoothed table),
        without the bias: what a measured wind is compared with."""
        if not self.has_wind:
            return np.zeros(3)
        wind = np.interp(float(altitude_m), self.altitude_grid, self._wind_table)
        return np.array([wind.real, wind.imag, 0.0])

    def lift_drag_source(self, alpha):
        """CL + i CD provider for `derivative`: an AlphaSchedule (tabulated once) or a callable
        alpha_of(time_s, altitude_m) -> alpha [rad] (database called at every evaluation)."""
        if isinstance(alpha, AlphaSchedule):
            if alpha not in self._schedules:
                self._schedules[alpha] = _ScheduledLiftDrag(self.aero, alpha, self.trimmed_lift_drag)
            return self._schedules[alpha]
        if callable(alpha):
            return _CommandedLiftDrag(self.trimmed_lift_drag, alpha)
        raise ValueError("alpha must be an AlphaSchedule or a callable (time_s, altitude_m) -> rad")

    def derivative(self, time_s, y, cos_bank, sin_bank, lift_drag, band=None):
        """d/dt of the state y (6, N), (C-1) corrected; `band` forces the alpha-schedule band
        (key offsets of `band_keys`; None: from the altitude)."""
        g = self.gravity
        speed, altitude = y[V], y[H]
        sin_g, sin_c = np.sin(y[GAMMA:CHI + 1])
        cos_g, cos_c = np.cos(y[GAMMA:CHI + 1])
        air = np.interp(altitude, self.altitude_grid, self._air_table)  # q S/(m V^2) + i/a
        forces = lift_drag(time_s, altitude, speed * air.imag, band)    # CL + i CD
        dynamic = air.real * speed
        dynamic *= speed
        forces *= dynamic                                                # (L + i D) / m
        lift, drag = forces.real, forces.imag
        horizontal = speed * cos_g
        out = np.empty_like(y)
        np.multiply(sin_g, -g, out=out[V])
        out[V] -= drag                                                   # (C-1-a) corrected
        np.multiply(lift, cos_bank, out=out[GAMMA])
        out[GAMMA] -= g * cos_g
        out[GAMMA] /= speed                                              # (C-1-b) corrected
        np.multiply(lift, sin_bank, out=out[CHI])
        out[CHI] /= horizontal                                           # (C-1-c)
        np.multiply(speed, sin_g, out=out[H])                            # (C-1-d)
        np.multiply(horizontal, cos_c, out=out[NORTH])                   # (C-1-e) + wind
        np.multiply(horizontal, sin_c, out=out[EAST])                    # (C-1-f) + wind
        if self.wind_bias_ned is not None:                               # constant wind bias
            out[H] -= self.wind_bias_ned[2]
            out[NORTH] += self.wind_bias_ned[0]
            out[EAST] += self.wind_bias_ned[1]
        if self.has_wind:
            wind = np.interp(altitude, self.altitude_grid, self._wind_table)
            out[NORTH] += wind.real
            out[EAST] += wind.imag
            if self.wind_shear:
                # -dW/dt = -(dW/dh) h_dot on the wind axes; (dWn + i dWe) e^{-i chi} = along - i cross
                shear = np.interp(altitude, self.altitude_grid, self._shear_table) * out[H]
                shear *= cos_c - 1j * sin_c
                along = shear.real
                out[V] -= along * cos_g
                along *= sin_g
                along /= speed
                out[GAMMA] += along
                out[CHI] -= shear.imag / horizontal
        return out

    def band_keys(self, lift_drag, altitude_m):
        """Alpha-schedule band of each individual as the key offsets `derivative` takes."""
        if lift_drag.switch_altitude_m is None:
            return None
        return _KEY_OFFSET * (altitude_m >= lift_drag.switch_altitude_m)

    def _rk4(self, t, y, k1, step, banks, lift_drag, band=None):
        """One classical RK4 step (step: scalar or per individual);
        banks = ((cos, sin) at t + step/2, at t + step)."""
        half = 0.5 * step
        k2 = self.derivative(t + half, y + half * k1, *banks[0], lift_drag, band)
        k3 = self.derivative(t + half, y + half * k2, *banks[0], lift_drag, band)
        k4 = self.derivative(t + step, y + step * k3, *banks[1], lift_drag, band)
        k2 += k3
        k2 *= 2.0
        k2 += k1
        k2 += k4
        k2 *= step / 6.0
        return y + k2

    def _resolve_transient(self, y, k1, step, bank_source, lift_drag, band):
        """First step in geometrically growing sub-steps (lag/2, lag, 2 lag, ...) that resolve the
        exponential bank transient, which a coarse RK4 step would smear."""
        bounds = _transient_bounds(bank_source.transient[1], step)
        mids = 0.5 * (bounds[:-1] + bounds[1:])
        cos_b, sin_b = bank_source.cos_sin_times(np.concatenate([mids, bounds[1:]]))
        count = mids.size
        for i in range(count):
            banks = ((cos_b[i], sin_b[i]), (cos_b[count + i], sin_b[count + i]))
            y = self._rk4(bounds[i], y, k1, bounds[i + 1] - bounds[i], banks, lift_drag, band)
            if i + 1 < count:
                k1 = self.derivative(bounds[i + 1], y, *banks[1], lift_drag, band)
        return y

    def _split_at_switch(self, t, y, k1, y_new, k1_new, step, index, bank_source, lift_drag):
        """Re-integrate the individuals `index` whose alpha band changes in the step: RK4 to the
        switch altitude (Hermite estimate of the crossing) in the old band, then the rest of the
        step in the new band. Returns their (y_new, k1_new)."""
        switch = lift_drag.switch_altitude_m
        y0, f0 = y[:, index], k1[:, index]
        old_band = self.band_keys(lift_drag, y0[H])
        new_band = _KEY_OFFSET - old_band
        theta, _ = _hermite_crossing(y0, f0, y_new[:, index], k1_new[:, index], step, switch)
        first = theta * step
        # the split point differs per individual: the bank is evaluated at their own times
        times = t + np.stack([0.5 * first, first, first + 0.5 * (step - first), np.full_like(first, step)])
        cos_b, sin_b = bank_source.cos_sin_individual(times, index)
        y_mid = self._rk4(t, y0, f0, first, ((cos_b[0], sin_b[0]), (cos_b[1], sin_b[1])),
                          lift_drag, old_band)
        f_mid = self.derivative(t + first, y_mid, cos_b[1], sin_b[1], lift_drag, new_band)
        y_end = self._rk4(t + first, y_mid, f_mid, step - first,
                          ((cos_b[2], sin_b[2]), (cos_b[3], sin_b[3])), lift_drag, new_band)
        f_end = self.derivative(t + step, y_end, cos_b[3], sin_b[3], lift_drag, new_band)
        return y_end, f_end

    def _check_run(self, initial, step_s, max_time_s, terminal_altitude_m, bank_lag_s, population):
        step = _finite("step_s", step_s)
        max_time = _finite("max_time_s", max_time_s)
        terminal = _finite("terminal_altitude_m", terminal_altitude_m)
        lag = _finite("bank_lag_s", bank_lag_s)
        if step <= 0.0 or max_time <= step:
            raise ValueError("step_s must be > 0 and max_time_s > step_s")
        if lag < 0.0:
            raise ValueError("bank_lag_s must be >= 0")
        if not isinstance(population, (int, np.integer)) or population < 1:
            raise ValueError("population must be an integer >= 1")
        if not isinstance(initial, GlideState):
            raise ValueError("initial must be a GlideState")
        if initial.altitude_m > self.altitude_grid[-1]:
            raise ValueError(f"initial altitude_m must be <= the model's max_altitude_m "
                             f"{self.altitude_grid[-1]} m")
        if not self.altitude_grid[0] <= terminal < initial.altitude_m:
            raise ValueError(f"terminal_altitude_m must be within [{self.altitude_grid[0]}, "
                             f"initial altitude {initial.altitude_m}) m")
        return step, max_time, terminal, lag

    def _tables(self, schedule):
        """Kernel tables of an AlphaSchedule (layout: kernels._derivative): CL, CD sampled from
        the database at its own Mach breakpoints for the two alpha bands, so the kernel's linear
        interpolation in Mach reproduces the database; a uniform Mach cell grid (cells no wider
        than the narrowest breakpoint interval) indexes the breakpoints."""
        if schedule not in self._kernel_tables:
            mach = np.array(self.aero.mach if self.aero.mach.size > 1 else [0.0, 1.0], dtype=float)
            lift, drag = np.empty((2, mach.size)), np.empty((2, mach.size))
            for band, alpha in enumerate((schedule.low_alpha_rad, schedule.high_alpha_rad)):
                lift[band], drag[band] = self.trimmed_lift_drag(np.full(mach.size, alpha), mach)
            cell = 0.5 * np.diff(mach).min()
            starts = mach[0] + cell * np.arange(int(math.ceil((mach[-1] - mach[0]) / cell)) + 1)
            index = np.clip(np.searchsorted(mach, starts, side="right") - 1, 0, mach.size - 2)
            grid = self.altitude_grid
            blob, offsets = kernels.table_blob(self._altitude_rows, mach, index, lift, drag)
            self._kernel_tables[schedule] = (
                (self.gravity, float(grid[0]), float((grid.size - 1) / (grid[-1] - grid[0])),
                 grid.size, mach.size, float(mach[0]), 1.0 / cell, index.size, self.has_wind,
                 self.wind_shear), offsets + (blob,))
        head, tail = self._kernel_tables[schedule]
        # the wind bias sits between (zeros: no bias; x - 0.0 and x + 0.0 are x)
        bias = (0.0, 0.0, 0.0) if self.wind_bias_ned is None else tuple(map(float, self.wind_bias_ned))
        return head + bias + tail

    def predict_series(self, initial, genes, series, schedule, step_s, terminal_altitude_m=0.0,
                       max_time_s=3000.0, bank_lag_s=0.0, record=False):
        """Compiled `predict` for the bank Fourier series (C-2-b): genes (N, n_genes) of the
        genetic.BankSeries `series`, alpha from the AlphaSchedule `schedule`; same arguments and
        result as predict(initial, lambda t: series.bank(genes, t), schedule, ...) (to rounding;
        a diverging individual stops at once instead of at max_time_s)."""
        genes = np.ascontiguousarray(np.atleast_2d(genes), dtype=float)
        if genes.ndim != 2 or genes.shape[1] != series.n_genes or not np.all(np.isfinite(genes)):
            raise ValueError(f"genes must be finite with shape (N, {series.n_genes})")
        return self.series_predictor(initial, series, schedule, step_s, terminal_altitude_m,
                                     max_time_s, bank_lag_s, genes.shape[0])(genes, record)

    def series_predictor(self, initial, series, schedule, step_s, terminal_altitude_m=0.0,
                         max_time_s=3000.0, bank_lag_s=0.0, population=1):
        """predict_series with everything but the genes checked and prepared once: a callable
        (genes (N, n_genes) float C-contiguous, record=False) -> Prediction, for the GA's many
        populations from one state."""
        if not isinstance(schedule, AlphaSchedule):
            raise ValueError("schedule must be an AlphaSchedule")
        step, max_time, terminal, lag = self._check_run(initial, step_s, max_time_s,
                                                        terminal_altitude_m, bank_lag_s, population)
        n_steps = int(math.ceil(max_time / step))
        fixed = (initial.vector(), initial.bank_rad)
        rest = (float(series.bank_limit_rad), lag, _transient_bounds(lag, step), step, n_steps,
                terminal, float(schedule.switch_altitude_m), self._tables(schedule))

        def run(genes, record=False):
            if genes.shape[1:] != (series.n_genes,):
                raise ValueError(f"genes must have shape (N, {series.n_genes})")
            time_, state, path, landed, valid, states, rows = kernels.integrate_population(
                *fixed, genes, *rest, bool(record))
            times = None
            if record:
                count = int(rows.max())
                states = states[:count]
                for i, last in enumerate(rows):   # a landed individual stays at its landing state
                    states[last:, :, i] = states[last - 1, :, i]
                times = step * np.arange(count)
                if landed.all():
                    times[-1] = time_.max()
            return Prediction(time_, state, path, landed, valid, times, states if record else None)
        return run

    def warm_up(self, schedule=None):
        """Compile (or load from the on-disk cache) the kernels with a two-step glide; returns the
        time taken [s]. Called once per process by the planner, before the first plan."""
        import time
        clock = time.perf_counter()
        start = GlideState(0.0, 0.0, 5000.0, 100.0, 0.0, 0.0, 0.1)
        series = _WarmUpSeries()
        self.predict_series(start, np.zeros((1, series.n_genes)) + 0.01, series,
                            schedule or AlphaSchedule(), 1.0, max_time_s=2.0, bank_lag_s=0.4, record=True)
        kernels.series_values(np.zeros((1, series.n_genes)), np.zeros((1, 1)), 1.0)
        return time.perf_counter() - clock

    def predict(self, initial, bank_of_time, alpha, step_s, population=1,
                terminal_altitude_m=0.0, max_time_s=3000.0, bank_lag_s=0.0, record=False):
        """Glide of `population` individuals from `initial` (GlideState) to the terminal altitude.

        bank_of_time: callable times -> bank [rad]: times (T,) [s from the start] -> (T, N), and
        times (T, N) (one time per individual) -> (T, N).
        alpha: AlphaSchedule (tabulated; the band switch is integrated exactly) or a
        callable (time_s, altitude_m (N,)) -> alpha [rad] (database called at every stage).
        bank_lag_s > 0 adds the first-order transient from initial.bank_rad to the commanded bank
        (exact for a command that is constant over the lag), as the command filter does.
        """
        step, max_time, terminal, lag = self._check_run(initial, step_s, max_time_s,
                                                        terminal_altitude_m, bank_lag_s, population)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return self._integrate(initial, bank_of_time, self.lift_drag_source(alpha), step,
                                   int(population), terminal, max_time, lag, record)

    def _integrate(self, initial, bank_of_time, lift_drag, step, n, terminal, max_time, lag, record):
        bank_source = _BankTable(bank_of_time, step, n, initial.bank_rad, lag)
        y = np.repeat(initial.vector()[:, None], n, axis=1)
        band = self.band_keys(lift_drag, y[H])
        k1 = self.derivative(0.0, y, *bank_source.cos_sin(0), lift_drag, band)
        path = np.zeros(n)
        landed = np.zeros(n, dtype=bool)
        landing_time = np.full(n, np.nan)
        landing_state = np.full((6, n), np.nan)
        landing_path = np.full(n, np.nan)
        times, states = ([0.0], [y.copy()]) if record else (None, None)
        n_steps = int(math.ceil(max_time / step))
        for k in range(n_steps):
            t = k * step
            banks = (bank_source.cos_sin(2 * k + 1), bank_source.cos_sin(2 * k + 2))
            if k == 0 and bank_source.transient is not None:
                y_new = self._resolve_transient(y, k1, step, bank_source, lift_drag, band)
            else:
                y_new = self._rk4(t, y, k1, step, banks, lift_drag, band)
            if band is None:
                k1_new = self.derivative(t + step, y_new, *banks[1], lift_drag)
            else:
                new_band = self.band_keys(lift_drag, y_new[H])
                k1_new = self.derivative(t + step, y_new, *banks[1], lift_drag, new_band)
                changed = new_band != band
                if changed.any():
                    index = np.flatnonzero(changed)
                    y_new[:, index], k1_new[:, index] = self._split_at_switch(
                        t, y, k1, y_new, k1_new, step, index, bank_source, lift_drag)
                band = new_band
            delta = y_new[H:] - y[H:]
            delta *= delta
            path += np.sqrt(delta.sum(axis=0))
            crossing = y_new[H] <= terminal
            crossing &= ~landed
            if crossing.any():
                index = np.flatnonzero(crossing)
                theta, state = _hermite_crossing(y[:, index], k1[:, index], y_new[:, index],
                                                 k1_new[:, index], step, terminal)
                landing_time[index] = t + theta * step
                landing_state[:, index] = state
                landing_path[index] = path[index] - np.sqrt(delta[:, index].sum(axis=0)) + np.sqrt(
                    np.square(state[H:] - y[H:, index]).sum(axis=0))
                landed |= crossing
            y, k1 = y_new, k1_new
            if record:
                row = y.copy()
                row[:, landed] = landing_state[:, landed]
                times.append(t + step)
                states.append(row)
            if landed.all():
                break
        valid = np.all(np.isfinite(landing_state), axis=0) | ~landed
        valid &= np.all(np.isfinite(y), axis=0) | landed
        open_ = ~landed
        landing_state[:, open_] = y[:, open_]
        landing_path[open_] = path[open_]
        landing_time[open_] = (k + 1) * step
        if record:
            times, states = np.array(times), np.array(states)
            if landed.all():   # last row: the landing itself, at the latest landing time
                times[-1] = landing_time.max()
        return Prediction(landing_time, landing_state, landing_path, landed, valid, times, states)


def _transient_bounds(lag, step):
    """Sub-step bounds of the first step: 0, lag/2, 3 lag/2, 7 lag/2, ... up to step (lag = 0: 0, step)."""
    bounds = [0.0]
    while bounds[-1] < step:
        bounds.append(min(step, 0.5 * lag * (2.0 ** len(bounds) - 1.0)) if lag > 0.0 else step)
    return np.array(bounds)


@dataclasses.dataclass(frozen=True)
class _WarmUpSeries:
    """Minimal bank-series description (what predict_series reads) for the compile warm-up."""
    bank_limit_rad: float = 1.0
    n_genes: int = 8


class _BankTable:
    """cos/sin of the bank at the half-step times k * step / 2 (computed in chunks), or at any times."""

    _CHUNK = 48   # half steps per chunk

    def __init__(self, bank_of_time, step, population, initial_bank, lag):
        self.bank_of_time, self.half = bank_of_time, 0.5 * step
        self.population = population
        self.start = -1
        self.transient = None
        if lag > 0.0:
            error = initial_bank - self._evaluate(np.zeros(1))[0]
            if np.any(error != 0.0):
                self.transient = (error, lag)

    def _evaluate(self, times):
        bank = np.asarray(self.bank_of_time(times), dtype=float)
        if bank.shape != (times.shape[0], self.population):
            raise ValueError(f"bank_of_time must return shape {(times.shape[0], self.population)}, "
                             f"got {bank.shape}")
        if self.transient is not None:
            error, lag = self.transient
            decay = np.exp(-times / lag)
            bank = bank + error * (decay[:, None] if decay.ndim == 1 else decay)
        return bank

    def cos_sin(self, index):
        """(cos, sin) (N,) at half-step `index`."""
        offset = index - self.start
        if self.start < 0 or offset >= self._CHUNK:
            self.start, offset = index, 0
            bank = self._evaluate((index + np.arange(self._CHUNK)) * self.half)
            self.cos, self.sin = np.cos(bank), np.sin(bank)
        return self.cos[offset], self.sin[offset]

    def cos_sin_times(self, times):
        """(cos, sin) (T, N) at times (T,) [s]."""
        bank = self._evaluate(times)
        return np.cos(bank), np.sin(bank)

    def cos_sin_individual(self, times, index):
        """(cos, sin) (K, M) at times (K, M) of the M individuals `index`."""
        full = np.zeros((times.shape[0], self.population))
        full[:, index] = times
        bank = self._evaluate(full)[:, index]
        return np.cos(bank), np.sin(bank)


def _hermite_crossing(y0, f0, y1, f1, step, terminal, iterations=3):
    """(theta, state) where the cubic Hermite interpolant of one step reaches the terminal altitude."""
    h0, h1 = y0[H], y1[H]
    theta = np.clip((h0 - terminal) / np.maximum(h0 - h1, 1e-12), 0.0, 1.0)
    for _ in range(iterations):   # Newton on h(theta) = terminal from the linear guess
        value, slope = _hermite(theta, h0, step * f0[H], h1, step * f1[H], derivative=True)
        theta = np.clip(theta - (value - terminal) / np.where(slope < 0.0, slope, -1e-12), 0.0, 1.0)
    state = _hermite(theta, y0, step * f0, y1, step * f1)
    state[H] = terminal
    return theta, state


def _hermite(theta, p0, m0, p1, m1, derivative=False):
    t2, t3 = theta * theta, theta * theta * theta
    value = ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + theta) * m0
             + (3 * t2 - 2 * t3) * p1 + (t3 - t2) * m1)
    if not derivative:
        return value
    slope = (6 * t2 - 6 * theta) * p0 + (3 * t2 - 4 * theta + 1) * m0 \
        + (6 * theta - 6 * t2) * p1 + (3 * t2 - 2 * theta) * m1
    return value, slope


def predict_trajectory(model, initial, times_s, alpha_rad, bank_rad, step_s=0.5,
                       terminal_altitude_m=0.0, max_time_s=3000.0, bank_lag_s=0.0):
    """Prediction (recorded, one individual) for given alpha and bank time histories.

    times_s (K,) [s since `initial`], increasing; alpha_rad, bank_rad (K,) interpolated linearly
    and held beyond the ends. For comparing the point-mass model with a recorded 6-DOF flight.
    """
    times = np.asarray(times_s, dtype=float)
    alpha = np.asarray(alpha_rad, dtype=float)
    bank = np.asarray(bank_rad, dtype=float)
    if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0.0) or not np.all(np.isfinite(times)):
        raise ValueError("times_s must be a finite, strictly increasing 1-D array")
    for name, values in (("alpha_rad", alpha), ("bank_rad", bank)):
        if values.shape != times.shape or not np.all(np.isfinite(values)):
            raise ValueError(f"{name} must be finite with the shape of times_s")

    def alpha_of(time_s, altitude_m):
        return np.interp(time_s, times, alpha) + np.zeros(np.shape(altitude_m))

    def bank_of_time(at):
        values = np.interp(at, times, bank)
        return values[:, None] if values.ndim == 1 else values

    return model.predict(initial, bank_of_time, alpha_of, step_s, terminal_altitude_m=terminal_altitude_m,
                         max_time_s=max_time_s, bank_lag_s=bank_lag_s, record=True)
