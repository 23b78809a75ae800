"""The 6-DOF plant: rigid body over WGS84, thesis Appendix A (assumptions of A-2: non-rotating
Earth, constant gravity along local down, constant mass and CG).

State: map_ned position (flat NED at the start point's latitude/longitude, origin at height 0,
so down = -height), WGS84 latitude/longitude (integrated from the NED ground velocity over the
ellipsoid), body-axis ground velocity (A-39-a), attitude quaternion body -> NED (normalised after
every sub-step), body rates (A-39-b, full inertia tensor). Air-relative velocity = ground
velocity - wind (A-9, A-10 on it); forces and moments of wires_plant.aerodynamics.
Integration: fixed-step RK4 with `substeps` sub-steps per `step`; inside a step the surfaces move
as position + rate (t - t_k) (docs/DESIGN.md section 4), clipped to `surface_limits_rad` if given.
The Cm_alphadot term uses alpha_dot of the air-relative acceleration; the wind's own time
derivative enters only if `wind_rate_ned` is given (else the wind is frozen in that term).
The equations are the compiled (numba) `rigid_body_rates`; wind and atmosphere stay Python
callables evaluated per stage.
"""
import dataclasses
import math

import numpy as np
from numba import njit

from wires_plant.aero_database import interpolate_coefficients
from wires_plant.aerodynamics import body_force_kernel, body_moment_kernel, force_coefficients_kernel
from wires_plant.atmosphere import G0, clamp_altitude, us1976
from wires_plant.frames import (flight_path_and_course, geodetic_rates, quat_from_euler,
                                quat_rate, quat_to_dcm_rows, quat_to_euler,
                                velocity_from_air_angles)
from wires_plant.vehicle import MASS, angular_acceleration_kernel


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Start state; angles [rad], height [m] (geometric = WGS84 ellipsoidal here)."""
    latitude_rad: float
    longitude_rad: float
    height_m: float
    airspeed_mps: float
    alpha_rad: float
    beta_rad: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rates_body: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for field in dataclasses.fields(self)[:-1]:
            value = float(getattr(self, field.name))
            if not math.isfinite(value):
                raise ValueError(f"{field.name} must be finite")
            object.__setattr__(self, field.name, value)
        limits = {"latitude_rad": math.pi / 2, "alpha_rad": math.pi / 2, "beta_rad": math.pi / 2,
                  "pitch_rad": math.pi / 2, "roll_rad": math.pi, "longitude_rad": math.pi,
                  "yaw_rad": 2 * math.pi}
        for name, limit in limits.items():
            if abs(getattr(self, name)) > limit:
                raise ValueError(f"{name} must be within +-{limit:.6g} rad")
        if not self.airspeed_mps > 0.0:
            raise ValueError("airspeed_mps must be > 0")
        rates = tuple(float(v) for v in self.rates_body)
        if len(rates) != 3 or not all(math.isfinite(v) for v in rates):
            raise ValueError("rates_body must be three finite numbers [rad/s]")
        object.__setattr__(self, "rates_body", rates)


@dataclasses.dataclass(frozen=True)
class PlantOutputs:
    """Plant outputs at `time` (SI, rad). Air-data names follow wires_msgs.contract.AIR_DATA_NAMES."""
    time: float
    position_ned: np.ndarray
    latitude_rad: float
    longitude_rad: float
    height_m: float
    quaternion_wxyz: np.ndarray
    velocity_body: np.ndarray          # ground velocity, body axes
    velocity_ned: np.ndarray
    rates_body: np.ndarray
    specific_force_body: np.ndarray    # aerodynamic force / mass (what an accelerometer measures)
    angular_accel_body: np.ndarray
    euler: np.ndarray                  # [roll, pitch, yaw] ZYX
    airspeed: float
    alpha: float
    beta: float
    mach: float
    dynamic_pressure: float
    density: float
    altitude: float
    flight_path_angle: float           # of the ground velocity, climb positive
    course: float
    wind_ned: np.ndarray
    aero_force_body: np.ndarray
    aero_moment_body: np.ndarray
    load_factor_body: np.ndarray       # specific force / g: axial = [0], normal = -[2]
    surfaces: np.ndarray               # [elevon_left, elevon_right, rudder] applied at `time`
    atmosphere_clamped: bool           # altitude outside 1976 US Standard Atmosphere range


def _zero_wind(t, position_ned):
    return (0.0, 0.0, 0.0)


class SixDofPlant:
    """6-DOF rigid-body plant with `step(dt, surface_state)` and `outputs()`."""

    def __init__(self, vehicle, db, initial, substeps=4, wind_ned=None, wind_rate_ned=None,
                 gravity_mps2=G0, surface_limits_rad=None, atmosphere=us1976):
        """wind_ned(t, position_ned) -> NED wind [m/s] (position_ned as an array; altitude is
        -position_ned[2]); wind_rate_ned(t, position_ned) -> its time derivative [m/s^2];
        atmosphere(height_m) -> atmosphere.Atmosphere (default US76; height clamped to its range)."""
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError("substeps must be an integer >= 1")
        if not (math.isfinite(gravity_mps2) and gravity_mps2 > 0.0):
            raise ValueError("gravity_mps2 must be finite and > 0")
        self.vehicle, self.db, self.substeps, self.gravity = vehicle, db, substeps, float(gravity_mps2)
        self.wind_ned = wind_ned or _zero_wind
        self.wind_rate_ned = wind_rate_ned
        self.atmosphere = atmosphere
        if surface_limits_rad is None:
            self._limits = None
        else:
            low, high = (np.asarray(v, dtype=float) for v in surface_limits_rad)
            if low.shape != (3,) or high.shape != (3,) or np.any(low >= high):
                raise ValueError("surface_limits_rad must be (lower[3], upper[3]) with lower < upper")
            self._limits = (low.tolist(), high.tolist())
        self.time = 0.0
        self._surface_state = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        self._t_k = 0.0
        self.reset(initial)

    def reset(self, initial, time=0.0):
        """Set the state from an InitialCondition (the wind at the start is taken into account)."""
        if not isinstance(initial, InitialCondition):
            raise ValueError("initial must be an InitialCondition")
        q = quat_from_euler(initial.roll_rad, initial.pitch_rad, initial.yaw_rad)
        position = np.array([0.0, 0.0, -initial.height_m])
        air_body = velocity_from_air_angles(initial.airspeed_mps, initial.alpha_rad, initial.beta_rad)
        rotation = quat_to_dcm_rows(q.tolist())
        wind = [float(v) for v in self.wind_ned(time, position)]
        wind_body = [sum(rotation[i][j] * wind[i] for i in range(3)) for j in range(3)]
        self.state = np.concatenate([position, [initial.latitude_rad, initial.longitude_rad],
                                     air_body + np.array(wind_body), q, initial.rates_body])
        self.time = float(time)
        self._t_k = self.time
        self._check_state()

    # ------------------------------------------------------------------ integration
    def step(self, dt, surface_state):
        """Advance by dt [s]; surface_state = (positions[3], rates[3]) [rad, rad/s] in wire order
        elevon_left, elevon_right, rudder, valid at the current time."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError("dt must be finite and > 0 s")
        positions, rates = surface_state
        positions = tuple(float(v) for v in positions)
        rates = tuple(float(v) for v in rates)
        if len(positions) != 3 or len(rates) != 3 or not all(map(math.isfinite, positions + rates)):
            raise ValueError("surface_state must be (positions[3], rates[3]), finite")
        self._surface_state, self._t_k = (positions, rates), self.time
        h = dt / self.substeps
        s, t = self.state, self.time
        for _ in range(self.substeps):
            k1 = self._derivative(t, s)
            k2 = self._derivative(t + 0.5 * h, _shifted(s, 0.5 * h, k1))
            k3 = self._derivative(t + 0.5 * h, _shifted(s, 0.5 * h, k2))
            k4 = self._derivative(t + h, _shifted(s, h, k3))
            s = _rk4_update(s, h, k1, k2, k3, k4)
            t += h
        self.state, self.time = s, self._t_k + dt
        self._check_state()

    def _check_state(self):
        if not np.all(np.isfinite(self.state)):
            raise ValueError(f"plant state became non-finite at t = {self.time} s")

    def _surfaces(self, t):
        positions, rates = self._surface_state
        tau = t - self._t_k
        values = [p + r * tau for p, r in zip(positions, rates)]
        if self._limits is not None:
            values = [min(max(v, lo), hi) for v, lo, hi in zip(values, *self._limits)]
        return values

    def _derivative(self, t, s, details=False):
        """State derivative (and, with details, the intermediate quantities for outputs)."""
        down = float(s[2])
        position = s[0:3].copy()
        wn, we, wd = self.wind_ned(t, position)
        wind = (float(wn), float(we), float(wd))
        if self.wind_rate_ned is None:
            has_rate, wind_rate = False, (0.0, 0.0, 0.0)
        else:
            has_rate, wind_rate = True, tuple(float(x) for x in self.wind_rate_ned(t, position))
        height, clamped = clamp_altitude(-down)
        atm = self.atmosphere(height)
        surfaces = self._surfaces(t)
        derivative, extra = np.empty(15), np.empty(_EXTRA_SIZE)
        db = self.db
        clamps = db._clamps
        status = rigid_body_rates(s, *wind, has_rate, *wind_rate, atm.density_kgm3,
                                  atm.speed_of_sound_mps, self.gravity, *surfaces,
                                  self.vehicle.kernel_geometry, self.vehicle.inertia_kgm2,
                                  self.vehicle.inertia_inverse, *db.kernel_tables, derivative,
                                  extra, clamps)
        if status:
            db.add_clamps(clamps)
        if status < 0:
            raise ValueError(f"air-relative speed vanished at t = {t} s")
        if not details:
            return derivative
        (vn, ve, vd, airspeed, alpha, beta, mach, dynamic_pressure,
         fx, fy, fz, ml, mm, mn) = extra.tolist()
        return derivative, dict(
            v_ned=(vn, ve, vd), wind=wind, airspeed=airspeed, alpha=alpha, beta=beta, mach=mach,
            dynamic_pressure=dynamic_pressure, density=atm.density_kgm3, height=-down,
            clamped=clamped, force=(fx, fy, fz), moment=(ml, mm, mn), surfaces=tuple(surfaces))

    # ------------------------------------------------------------------ outputs
    def outputs(self):
        """PlantOutputs at the current time (surfaces extrapolated from the last surface state)."""
        s = self.state
        derivative, d = self._derivative(self.time, s, details=True)
        quaternion = s[8:12].copy()
        force = np.array(d["force"])
        specific_force = force / self.vehicle.mass_kg
        gamma, course = flight_path_and_course(d["v_ned"])
        return PlantOutputs(
            time=self.time, position_ned=s[0:3].copy(), latitude_rad=float(s[3]),
            longitude_rad=float(s[4]), height_m=d["height"], quaternion_wxyz=quaternion,
            velocity_body=s[5:8].copy(), velocity_ned=np.array(d["v_ned"]), rates_body=s[12:15].copy(),
            specific_force_body=specific_force, angular_accel_body=derivative[12:15].copy(),
            euler=np.array(quat_to_euler(quaternion)), airspeed=d["airspeed"], alpha=d["alpha"],
            beta=d["beta"], mach=d["mach"], dynamic_pressure=d["dynamic_pressure"],
            density=d["density"], altitude=d["height"], flight_path_angle=gamma, course=course,
            wind_ned=np.array(d["wind"]), aero_force_body=force, aero_moment_body=np.array(d["moment"]),
            load_factor_body=specific_force / self.gravity, surfaces=np.array(d["surfaces"]),
            atmosphere_clamped=bool(d["clamped"]))

    def state_derivative(self, surfaces=None):
        """d/dt of the 15-state vector at the current state (for tests and linearisation);
        surfaces [eL, eR, rudder] held constant (default: the last surface state's positions)."""
        if surfaces is not None:
            self._surface_state, self._t_k = (tuple(map(float, surfaces)), (0.0, 0.0, 0.0)), self.time
        return self._derivative(self.time, self.state)


_quat_to_dcm_rows = njit(cache=True)(quat_to_dcm_rows)     # compiled from the one Python source
_quat_rate = njit(cache=True)(quat_rate)
_geodetic_rates = njit(cache=True)(geodetic_rates)
_EXTRA_SIZE = 14   # v_ned[3], airspeed, alpha, beta, mach, dynamic pressure, force[3], moment[3]


@njit(cache=True)
def _shifted(s, factor, k):
    """s + factor k (an RK4 stage's state)."""
    return s + factor * k


@njit(cache=True)
def _rk4_update(s, h, k1, k2, k3, k4):
    """The RK4 step s + h/6 (k1 + 2 (k2 + k3) + k4), quaternion re-normalised."""
    new = s + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    new[8:12] /= math.sqrt(new[8] ** 2 + new[9] ** 2 + new[10] ** 2 + new[11] ** 2)
    return new


@njit(cache=True)
def rigid_body_rates(s, wind_n, wind_e, wind_d, has_wind_rate, rate_n, rate_e, rate_d, density,
                     speed_of_sound, gravity, left, right, rudder, geometry, inertia, inverse,
                     alpha_grid, mach_grid, by_cell, derivative, extra, clamps):
    """d/dt of the 15-state vector s into derivative, the intermediate quantities into extra
    (_EXTRA_SIZE); returns the number of table clamps, -1 if the air-relative speed vanished.
    NED wind [m/s] and its rate at the state's position, atmosphere at its height, surfaces
    [eL, eR, rudder] given; tables of AeroDatabase.kernel_tables (clamps[4] counts their
    clamps), vehicle arrays of VehicleParameters. The compiled single source of the plant's
    equations."""
    down, latitude = s[2], s[3]
    u, v, w = s[5], s[6], s[7]
    quaternion = (s[8], s[9], s[10], s[11])
    p, q, r = s[12], s[13], s[14]
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = _quat_to_dcm_rows(quaternion)  # body -> NED
    v_ned = (r00 * u + r01 * v + r02 * w, r10 * u + r11 * v + r12 * w, r20 * u + r21 * v + r22 * w)
    wn, we, wd = wind_n, wind_e, wind_d
    wind_body = (r00 * wn + r10 * we + r20 * wd, r01 * wn + r11 * we + r21 * wd,
                 r02 * wn + r12 * we + r22 * wd)
    ua, va, wa = u - wind_body[0], v - wind_body[1], w - wind_body[2]
    airspeed = math.sqrt(ua * ua + va * va + wa * wa)
    if not airspeed > 1e-6:
        return -1
    alpha, beta = math.atan2(wa, ua), math.asin(va / airspeed)
    mach = airspeed / speed_of_sound
    da, de, dr = 0.5 * (right - left), 0.5 * (left + right), rudder                   # (5.4-1)
    c = np.empty(by_cell.shape[2])
    clamped = interpolate_coefficients(alpha_grid, mach_grid, by_cell, alpha, mach, c, clamps)
    cl, cd, cy = force_coefficients_kernel(c, beta, airspeed, p, q, r, da, de, dr, geometry,
                                           True, True, True)
    dynamic_pressure = 0.5 * density * airspeed * airspeed
    fx, fy, fz = body_force_kernel(cl, cd, cy, alpha, dynamic_pressure, geometry)
    inv_m, g = 1.0 / geometry[MASS], gravity
    # (A-39-a), (A-42-a): ground-velocity derivative in body axes
    u_dot = fx * inv_m + g * r20 - (q * w - r * v)
    v_dot = fy * inv_m + g * r21 - (r * u - p * w)
    w_dot = fz * inv_m + g * r22 - (p * v - q * u)
    # air-relative acceleration: d/dt(R^T wind) = -omega x wind_body + R^T wind_rate
    ua_dot = u_dot + (q * wind_body[2] - r * wind_body[1])
    wa_dot = w_dot + (p * wind_body[1] - q * wind_body[0])
    if has_wind_rate:
        ua_dot -= r00 * rate_n + r10 * rate_e + r20 * rate_d
        wa_dot -= r02 * rate_n + r12 * rate_e + r22 * rate_d
    alpha_dot = (ua * wa_dot - wa * ua_dot) / (ua * ua + wa * wa)
    ml, mm, mn = body_moment_kernel(c, beta, airspeed, p, q, r, da, de, dr, alpha_dot,
                                    fx, fy, fz, dynamic_pressure, geometry)
    p_dot, q_dot, r_dot = angular_acceleration_kernel(inertia, inverse, p, q, r,
                                                      ml, mm, mn)                       # (A-39-b)
    lat_dot, lon_dot, _ = _geodetic_rates(latitude, -down, v_ned)
    q_rate = _quat_rate(quaternion, (p, q, r))
    values = (v_ned[0], v_ned[1], v_ned[2], lat_dot, lon_dot, u_dot, v_dot, w_dot,
              q_rate[0], q_rate[1], q_rate[2], q_rate[3], p_dot, q_dot, r_dot)
    for i in range(15):
        derivative[i] = values[i]
    details = (v_ned[0], v_ned[1], v_ned[2], airspeed, alpha, beta, mach, dynamic_pressure,
               fx, fy, fz, ml, mm, mn)
    for i in range(_EXTRA_SIZE):
        extra[i] = details[i]
    return clamped


STATE_NAMES = ("north", "east", "down", "latitude", "longitude", "u", "v", "w",
               "qw", "qx", "qy", "qz", "p", "q", "r")

