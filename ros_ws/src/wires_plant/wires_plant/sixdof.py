"""The 6-DOF plant: rigid body on the flat Earth of thesis appendix A (assumptions of A-2:
non-rotating Earth, constant gravity along local down, constant mass and CG) or on a round
rotating Earth (`earth`: wires_plant.earth.EarthModel, WGS-84 with J2 or a sphere).

Flat state (15): map_ned position (flat NED at the start point's latitude/longitude, origin at
height 0, so down = -height), WGS84 latitude/longitude (integrated from the NED ground velocity
over the ellipsoid), body-axis ground velocity (A-39-a), attitude quaternion body -> NED
(normalised after every sub-step), body rates (A-39-b, full inertia tensor).
Round state (13): ECEF position, velocity relative to the Earth in ECEF axes, quaternion body ->
ECEF, body rates relative to inertial space (round_earth_rates). Its outputs are those of the
flat plant (docs/DESIGN.md, "Earth models"): position, orientation and velocity in map_ned, the
local tangent NED frame at the scenario origin (latitude/longitude of the start, height 0);
rates_body relative to the Earth (= map_ned, the derivative of the odometry's orientation;
rates_inertial_body what a gyro measures, rates_body + the Earth rate); Euler angles, NED
velocity, flight-path angle and course in the local NED frame at the vehicle; altitude = the
geodetic height (atmosphere, wind profile).
Air-relative velocity = ground velocity - wind (A-9, A-10 on it); forces and moments of
wires_plant.aerodynamics, well defined at zero airspeed (ZERO_AIRSPEED_MPS).
Integration: fixed-step RK4 with `substeps` sub-steps per `step`; inside a step the surfaces move
as position + rate (t - t_k) (docs/DESIGN.md section 4), clipped to `surface_limits_rad` if given.
The Cm_alphadot term uses alpha_dot of the air-relative acceleration; the wind's own time
derivative enters only if `wind_rate_ned` is given (else the wind is frozen in that term).
The equations are the compiled (numba) `rigid_body_rates` / `round_earth_rates`. With an
`environment` (wires_plant.environment.Environment) and the US76 atmosphere the whole step is
one compiled call (`_entry`: RK4, surfaces, steady wind, gusts, Dryden turbulence and atmosphere
inside), and `advance` is the step and its outputs in one call; otherwise wind and atmosphere
are Python callables evaluated per stage.
"""
import dataclasses
import functools
import math
from collections import namedtuple

import numpy as np
from numba import njit, types

from wires_plant.aero_database import COEFFICIENT_NAMES, interpolate_coefficients
from wires_plant.aerodynamics import body_force_axes_kernel, body_moment_kernel, force_coefficients_kernel
from wires_plant.atmosphere import (G0, clamp_altitude, clamp_altitude_kernel, us1976,
                                    us1976_kernel)
from wires_plant.earth import OMEGA, geodetic_of_ecef, gravitation, ned_rows
from wires_plant.environment import BEFORE_BUFFER, NOISE_EXHAUSTED, environment_kernel
from wires_plant.frames import (dcm_ecef_to_ned, flight_path_and_course, geodetic_rates,
                                quat_from_dcm, quat_from_dcm_rows, quat_from_euler, quat_rate,
                                quat_to_dcm, quat_to_dcm_rows, quat_to_euler,
                                velocity_from_air_angles)
from wires_plant.vehicle import MASS, angular_acceleration_kernel

_ANGLE_LIMITS = {"latitude_rad": math.pi / 2, "pitch_rad": math.pi / 2, "roll_rad": math.pi,
                 "longitude_rad": math.pi, "yaw_rad": 2 * math.pi}


def _check_angles(condition, names):
    for field in dataclasses.fields(condition):
        if field.name in names:
            value = float(getattr(condition, field.name))
            if not math.isfinite(value):
                raise ValueError(f"{field.name} must be finite")
            object.__setattr__(condition, field.name, value)
    for name, limit in _ANGLE_LIMITS.items():
        if abs(getattr(condition, name)) > limit:
            raise ValueError(f"{name} must be within +-{limit:.6g} rad")


def _three(name, values):
    values = tuple(float(v) for v in values)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"{name} must be three finite numbers")
    return values


@dataclasses.dataclass(frozen=True)
class InitialCondition:
    """Start state; angles [rad], height [m] (geometric = WGS84 ellipsoidal here); attitude in
    the local NED frame, rates_body relative to the Earth (= inertial on the flat Earth)."""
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
        _check_angles(self, [f.name for f in dataclasses.fields(self)[:-1]])
        for name in ("alpha_rad", "beta_rad"):
            if abs(getattr(self, name)) > math.pi / 2:
                raise ValueError(f"{name} must be within +-{math.pi / 2:.6g} rad")
        if not self.airspeed_mps > 0.0:
            raise ValueError("airspeed_mps must be > 0")
        object.__setattr__(self, "rates_body", _three("rates_body [rad/s]", self.rates_body))


@dataclasses.dataclass(frozen=True)
class InitialState:
    """Kinematic start state (any velocity, zero included): geodetic position [rad, rad, m],
    velocity relative to the Earth in local NED [m/s], ZYX Euler angles in local NED [rad],
    body rates [rad/s] relative to the Earth, or to inertial space if rates_inertial."""
    latitude_rad: float
    longitude_rad: float
    height_m: float
    velocity_ned: tuple
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rates_body: tuple = (0.0, 0.0, 0.0)
    rates_inertial: bool = False

    def __post_init__(self):
        _check_angles(self, ("latitude_rad", "longitude_rad", "height_m", "roll_rad",
                             "pitch_rad", "yaw_rad"))
        object.__setattr__(self, "velocity_ned", _three("velocity_ned [m/s]", self.velocity_ned))
        object.__setattr__(self, "rates_body", _three("rates_body [rad/s]", self.rates_body))
        object.__setattr__(self, "rates_inertial", bool(self.rates_inertial))


# PlantOutputs.values: the vectors (start index: name) then the scalars (_SCALAR_NAMES)
(_POSITION, _QUATERNION, _VELOCITY_BODY, _RATES, _SPECIFIC_FORCE, _ANGULAR_ACCEL, _VELOCITY_NED,
 _EULER, _WIND, _FORCE, _MOMENT, _LOAD_FACTOR, _SURFACES, _RATES_INERTIAL, _SCALARS) = (
    0, 3, 7, 10, 13, 16, 19, 22, 25, 28, 31, 34, 37, 40, 43)
VECTOR_FIELDS = {       # name: (span in PlantOutputs.values, meaning)
    "position_ned": (slice(_POSITION, _POSITION + 3), "map_ned"),
    "quaternion_wxyz": (slice(_QUATERNION, _QUATERNION + 4), "body -> map_ned"),
    "velocity_body": (slice(_VELOCITY_BODY, _VELOCITY_BODY + 3),
                      "ground velocity (relative to the Earth), body axes"),
    "rates_body": (slice(_RATES, _RATES + 3), "relative to the Earth (map_ned)"),
    "specific_force_body": (slice(_SPECIFIC_FORCE, _SPECIFIC_FORCE + 3),
                            "aerodynamic force / mass (what an accelerometer measures)"),
    "angular_accel_body": (slice(_ANGULAR_ACCEL, _ANGULAR_ACCEL + 3), "d/dt rates_body"),
    "velocity_ned": (slice(_VELOCITY_NED, _VELOCITY_NED + 3), "local NED at the vehicle"),
    "euler": (slice(_EULER, _EULER + 3), "[roll, pitch, yaw] ZYX in local NED"),
    "wind_ned": (slice(_WIND, _WIND + 3), "wind NED at the vehicle"),
    "aero_force_body": (slice(_FORCE, _FORCE + 3), "aerodynamic force, body axes"),
    "aero_moment_body": (slice(_MOMENT, _MOMENT + 3), "aerodynamic moment, body axes"),
    "load_factor_body": (slice(_LOAD_FACTOR, _LOAD_FACTOR + 3),
                         "specific force / g: axial = [0], normal = -[2]"),
    "surfaces": (slice(_SURFACES, _SURFACES + 3),
                 "[elevon_left, elevon_right, rudder] applied at `time`"),
    "rates_inertial_body": (slice(_RATES_INERTIAL, _RATES_INERTIAL + 3),
                            "relative to inertial space (= rates_body on the flat Earth)"),
}
# the scalars after the vectors, in this order (atmosphere_clamped last: 1.0 or 0.0 there)
SCALAR_FIELDS = ("height_m", "airspeed", "alpha", "beta", "mach", "dynamic_pressure", "density",
                 "latitude_rad", "longitude_rad", "flight_path_angle", "course",
                 "atmosphere_clamped")
_OUTPUTS = _SCALARS + len(SCALAR_FIELDS)
OUTPUT_SIZE = _OUTPUTS              # floats in PlantOutputs.values
# the vectors a plant node sends at every step: tuple fields; the others are views made per read
_STEP_VECTORS = ("position_ned", "quaternion_wxyz", "velocity_body", "rates_body",
                 "specific_force_body", "angular_accel_body")
_Fields = namedtuple("PlantOutputs", ("time", "values", *_STEP_VECTORS, *SCALAR_FIELDS))


class PlantOutputs(_Fields):
    """Plant outputs at `time` (SI, rad) over `values`, one float array (VECTOR_FIELDS, then
    SCALAR_FIELDS): the vectors are views of it. A named tuple, immutable and made in one call
    (the 6-DOF plant makes one per step): the vectors of _STEP_VECTORS are fields, the others
    views made at each read. Air-data names follow wires_msgs.contract.AIR_DATA_NAMES; `altitude`
    is `height_m` (geometric, the atmosphere's; geodetic on a round Earth); flight-path angle
    and course of the ground velocity (climb positive). `values` belongs to these outputs:
    nothing else writes it."""
    __slots__ = ()
    altitude = _Fields.height_m

    @classmethod
    def of(cls, time, **fields):
        """The outputs of every vector and scalar field by name (rates_inertial_body may be left
        out: = rates_body); for plants that do not fill the array themselves."""
        fields.setdefault("rates_inertial_body", fields.get("rates_body"))
        expected = set(VECTOR_FIELDS) | set(SCALAR_FIELDS)
        if set(fields) != expected:
            raise TypeError(f"PlantOutputs.of: fields {sorted(set(fields) ^ expected)} missing "
                            "or unknown")
        o = np.empty(_OUTPUTS)
        for name, (span, _) in VECTOR_FIELDS.items():
            o[span] = fields[name]
        o[_SCALARS:] = [float(fields[name]) for name in SCALAR_FIELDS]
        return _outputs_over(float(time), o)

    @classmethod
    def over(cls, time, values):
        """The outputs at `time` over a filled values array (OUTPUT_SIZE floats)."""
        if np.shape(values) != (_OUTPUTS,):
            raise ValueError(f"PlantOutputs.over: values must be {_OUTPUTS} floats")
        return _outputs_over(float(time), np.asarray(values, dtype=float))


def _view(name):
    span, meaning = VECTOR_FIELDS[name]
    return property(lambda outputs: outputs.values[span], doc=f"{name}: {meaning} (a view)")


for _name in VECTOR_FIELDS.keys() - set(_STEP_VECTORS):
    setattr(PlantOutputs, _name, _view(_name))
_STEP_SPANS = tuple(VECTOR_FIELDS[name][0] for name in _STEP_VECTORS)


def _outputs_over(time, o, _new=tuple.__new__, _spans=_STEP_SPANS):
    """PlantOutputs at `time` over the array o (VECTOR_FIELDS, SCALAR_FIELDS layout); the
    plant makes one per step (slices made once, no star-unpacking of a slice)."""
    s0, s1, s2, s3, s4, s5 = _spans
    v = o[_SCALARS:].tolist()
    v[-1] = v[-1] != 0.0                                  # atmosphere_clamped
    return _new(PlantOutputs, (time, o, o[s0], o[s1], o[s2], o[s3], o[s4], o[s5], *v))


def _zero_wind(t, position_ned):
    return (0.0, 0.0, 0.0)


class SixDofPlant:
    """6-DOF rigid-body plant with `step(dt, surface_state)` and `outputs()`."""

    def __init__(self, vehicle, db, initial, substeps=4, wind_ned=None, wind_rate_ned=None,
                 gravity_mps2=G0, surface_limits_rad=None, atmosphere=us1976, earth=None,
                 environment=None, environment_rate=False):
        """wind_ned(t, position_ned) -> NED wind [m/s] (position_ned as an array; altitude is
        -position_ned[2]: on a round Earth position_ned = map_ned north, east and minus the
        geodetic height); wind_rate_ned(t, position_ned) -> its time derivative [m/s^2];
        atmosphere(height_m) -> atmosphere.Atmosphere (default US76; height clamped to its range).
        earth: None (flat, gravity_mps2 along local down) or an EarthModel.
        environment: an Environment instead of wind_ned (its wind_rate_ned if environment_rate):
        with US76 the step is one compiled call."""
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError("substeps must be an integer >= 1")
        if not (math.isfinite(gravity_mps2) and gravity_mps2 > 0.0):
            raise ValueError("gravity_mps2 must be finite and > 0")
        self.vehicle, self.db, self.substeps, self.gravity = vehicle, db, substeps, float(gravity_mps2)
        self.earth = earth
        self.environment = environment
        if environment is not None:
            wind_ned = environment.wind_ned
            wind_rate_ned = environment.wind_rate_ned if environment_rate else None
        self.wind_ned = wind_ned or _zero_wind
        self.wind_rate_ned = wind_rate_ned
        self.atmosphere = atmosphere
        self._compiled = environment is not None and atmosphere is us1976
        self._earth_parameters = (earth.kernel_parameters if earth is not None
                                  else np.zeros(5))
        if surface_limits_rad is None:
            self._limits = None
            self._limit_array = np.zeros(6)
        else:
            low, high = (np.asarray(v, dtype=float) for v in surface_limits_rad)
            if low.shape != (3,) or high.shape != (3,) or np.any(low >= high):
                raise ValueError("surface_limits_rad must be (lower[3], upper[3]) with lower < upper")
            self._limits = (low.tolist(), high.tolist())
            self._limit_array = np.concatenate([low, high])
        self.time = 0.0
        self._t_k = 0.0
        # compiled and per-stage paths: RK4 stages, extra (_OUTPUT_SIZE, then the coefficient
        # scratch of the rate kernels), the surface state (positions [3], rates [3]) valid at _t_k
        self._work = np.zeros((_WORK_ROWS, _WORK_SIZE))
        self._extra = self._work[_EXTRA_ROW]
        self._pack = None                      # the compiled entries' last arguments
        self.reset(initial)

    @property
    def round_earth(self):
        return self.earth is not None

    @property
    def state(self):
        """The state vector (STATE_NAMES, or ROUND_STATE_NAMES on a round Earth); a new array
        after each step (one held from before keeps its values)."""
        return self._state

    @state.setter
    def state(self, value):
        """Set the state (a float copy of value, its size checked: the compiled entries take
        it unchecked)."""
        value = np.array(value, dtype=float)
        if value.shape != (len(ROUND_STATE_NAMES if self.round_earth else STATE_NAMES),):
            raise ValueError(f"state must be {len(self._state)} values")
        self._state = value

    def reset(self, initial, time=0.0):
        """Set the state from an InitialCondition (the wind at the start is taken into account)
        or an InitialState."""
        if not isinstance(initial, InitialCondition | InitialState):
            raise ValueError("initial must be an InitialCondition or an InitialState")
        self.time = float(time)
        self._t_k = self.time
        self._pack = None                      # the origin (round Earth) is part of it
        q = quat_from_euler(initial.roll_rad, initial.pitch_rad, initial.yaw_rad)
        position = np.array([0.0, 0.0, -initial.height_m])
        rotation = quat_to_dcm_rows(q.tolist())
        if isinstance(initial, InitialCondition):
            air_body = velocity_from_air_angles(initial.airspeed_mps, initial.alpha_rad,
                                                initial.beta_rad)
            wind = [float(v) for v in self.wind_ned(time, position)]
            wind_body = [sum(rotation[i][j] * wind[i] for i in range(3)) for j in range(3)]
            velocity_body = air_body + np.array(wind_body)
            rates, rates_inertial = initial.rates_body, False
        else:
            velocity_body = quat_to_dcm(q).T @ np.array(initial.velocity_ned)
            rates, rates_inertial = initial.rates_body, initial.rates_inertial
        if self.earth is None:
            self._state = np.concatenate([position, [initial.latitude_rad, initial.longitude_rad],
                                         velocity_body, q, rates])
        else:
            self._origin = (initial.latitude_rad, initial.longitude_rad)
            self._origin_ecef = self.earth.ecef(*self._origin, 0.0)
            self._origin_rows = dcm_ecef_to_ned(*self._origin)
            ned_to_ecef = self._origin_rows.T          # start point: local NED = map_ned axes
            body_to_ecef = ned_to_ecef @ quat_to_dcm(q)
            earth_rate_body = body_to_ecef.T @ np.array([0.0, 0.0, self.earth.rotation_radps])
            rates_inertial_body = np.array(rates) + (0.0 if rates_inertial else earth_rate_body)
            self._state = np.concatenate([
                self.earth.ecef(initial.latitude_rad, initial.longitude_rad, initial.height_m),
                body_to_ecef @ velocity_body, quat_from_dcm(body_to_ecef), rates_inertial_body])
        self._check_state()

    # ------------------------------------------------------------------ integration
    def step(self, dt, surface_state):
        """Advance by dt [s]; surface_state = (positions[3], rates[3]) [rad, rad/s] in wire order
        elevon_left, elevon_right, rudder, valid at the current time. The state afterwards is a
        new array (one held from before keeps its values)."""
        positions, rates = _surface_arrays(dt, surface_state)
        if self._compiled:
            new, environment = np.empty(self._state.shape[0]), self.environment
            status = _direct()(
                True, False, self._state, new, positions, rates, self.time, dt, self.time,
                environment.airspeed_mps, environment.cos_heading, environment.sin_heading,
                environment.turbulence_state(dt), _UNUSED,
                *(self._pack or self._packed_arguments()))
            if status:
                self._check_status(status, new, dt)
            self._state, self._t_k = new, self.time
            self.time = self._t_k + dt
            return
        if not math.isfinite(positions.sum() + rates.sum()):          # a NaN or inf anywhere
            raise ValueError("surface_state must be (positions[3], rates[3]), finite")
        self._work[_SURFACES_ROW, :6] = (*positions, *rates)
        self._t_k = self.time
        h = dt / self.substeps
        s, t = self._state, self.time
        n, quaternion_at = s.shape[0], _QUATERNION_AT[self.round_earth]
        for _ in range(self.substeps):
            k1 = self._derivative(t, s)
            k2 = self._derivative(t + 0.5 * h, _shifted(np.empty(n), s, 0.5 * h, k1))
            k3 = self._derivative(t + 0.5 * h, _shifted(np.empty(n), s, 0.5 * h, k2))
            k4 = self._derivative(t + h, _shifted(np.empty(n), s, h, k3))
            s = _rk4_update(np.empty(n), s, h, k1, k2, k3, k4, quaternion_at)
            t += h
        self._state, self.time = s, self._t_k + dt
        self._check_state()

    def advance(self, dt, surface_state):
        """step(dt, surface_state), then outputs() (their results bit for bit): one compiled
        call on the compiled path."""
        if not self._compiled:
            self.step(dt, surface_state)
            return self.outputs()
        positions, rates = _surface_arrays(dt, surface_state)
        new, o, environment = np.empty(self._state.shape[0]), np.empty(_OUTPUTS), self.environment
        status = _direct()(
            True, True, self._state, new, positions, rates, self.time, dt, self.time,
            environment.airspeed_mps, environment.cos_heading, environment.sin_heading,
            environment.turbulence_state(dt), o, *(self._pack or self._packed_arguments()))
        if status:
            self._check_status(status, new, dt)
        self._state, self._t_k = new, self.time
        self.time = self._t_k + dt
        return _outputs_over(self.time, o)

    def _packed_arguments(self):
        """(pack, layout, turbulence grid, work): the compiled entries' last arguments, the same
        objects at every call. pack: the constants (surface limits, environment, gravity,
        Earth, vehicle, database, map_ned origin) in one float array; layout: its layout
        (_unpack), then the table clamp counts (CLAMP_KEYS order, moved to the database after
        each call)."""
        environment, vehicle, db = self.environment.kernel_parameters, self.vehicle, self.db
        origin_height, heights, speeds, directions, gusts, sample_time, turbulence = environment
        alpha_grid, mach_grid, by_cell = db.kernel_tables
        origin_rows, origin_ecef = ((self._origin_rows, self._origin_ecef) if self.round_earth
                                    else (np.eye(3), np.zeros(3)))
        pack = np.concatenate([
            [origin_height, self.gravity, self._limits is not None,
             self.wind_rate_ned is not None, db.wind_axes, sample_time], self._limit_array,
            self._earth_parameters, vehicle.kernel_geometry, vehicle.inertia_kgm2.ravel(),
            vehicle.inertia_inverse.ravel(), origin_rows.ravel(), origin_ecef, heights, speeds,
            directions, gusts.ravel(), turbulence, alpha_grid, mach_grid,
            by_cell.ravel()]).astype(float)
        layout = np.array([self.round_earth, self.substeps, heights.size, gusts.shape[0],
                           *by_cell.shape, turbulence.size, 0, 0, 0, 0], dtype=np.int64)
        self._pack = pack, layout, self.environment.turbulence_grid, self._work
        return self._pack

    def _check_status(self, status, new=None, dt=0.0):
        """Count a compiled call's table clamps; raise for its errors (STATUS bits; a step that
        left the state non-finite: that state and its time, then the error)."""
        if status & CLAMPED:
            self.db.add_clamps(self._pack[1][_CLAMPS:])
        if status & BAD_SURFACES:
            raise ValueError("surface_state must be (positions[3], rates[3]), finite")
        if status & BEFORE_BUFFER:
            raise ValueError(f"wind queried at t = {self.time} s before the turbulence buffer")
        if status & NOISE_EXHAUSTED:
            raise ValueError("turbulence noise not reserved for the step")
        if status & NOT_FINITE:
            self._state, self._t_k = new, self.time
            self.time = self._t_k + dt
            self._check_state()

    def _check_state(self):
        if not np.all(np.isfinite(self._state)):
            raise ValueError(f"plant state became non-finite at t = {self.time} s")

    def _surfaces(self, t):
        values = self._work[_SURFACES_ROW, :6].tolist()
        tau = t - self._t_k
        values = [p + r * tau for p, r in zip(values[:3], values[3:])]
        if self._limits is not None:
            values = [min(max(v, lo), hi) for v, lo, hi in zip(values, *self._limits)]
        return values

    def _map_ned(self, s):
        """map_ned position of a round-Earth state (local tangent NED at the origin)."""
        return self._origin_rows @ (s[0:3] - self._origin_ecef)

    def _derivative(self, t, s, details=False):
        """State derivative with the Python wind and atmosphere callables (and, with details,
        the intermediate quantities for outputs in self._extra, layout _OUTPUT_SIZE)."""
        if self.round_earth:
            latitude, longitude, height = geodetic_of_ecef(s[0], s[1], s[2], self._earth_parameters)
            north, east, _ = self._map_ned(s)
            position = np.array([north, east, -height])
            down = -height
        else:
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
        derivative, extra = np.empty(len(s)), self._extra
        db = self.db
        clamps = db._clamps
        if self.round_earth:
            status = round_earth_rates(s, latitude, longitude, *wind, has_rate, *wind_rate,
                                       atm.density_kgm3, atm.speed_of_sound_mps, *surfaces,
                                       self._earth_parameters, self.vehicle.kernel_geometry,
                                       self.vehicle.inertia_kgm2, self.vehicle.inertia_inverse,
                                       *db.kernel_tables, db.wind_axes, derivative, extra, clamps)
        else:
            status = rigid_body_rates(s, *wind, has_rate, *wind_rate, atm.density_kgm3,
                                      atm.speed_of_sound_mps, self.gravity, *surfaces,
                                      self.vehicle.kernel_geometry, self.vehicle.inertia_kgm2,
                                      self.vehicle.inertia_inverse, *db.kernel_tables,
                                      db.wind_axes, derivative, extra, clamps)
        if status:
            db.add_clamps(clamps)
        if details:
            geodetic = (latitude, longitude) if self.round_earth else (0.0, 0.0)
            extra[_EXTRA_SIZE:_OUTPUT_SIZE] = (*wind, atm.density_kgm3, -down, clamped,
                                               *surfaces, *geodetic)
        return derivative

    # ------------------------------------------------------------------ outputs
    def outputs(self):
        """PlantOutputs at the current time (surfaces extrapolated from the last surface state):
        a new object over a new array each call (outputs held from before keep their values)."""
        o = np.empty(_OUTPUTS)
        if self._compiled:
            self._compiled_outputs(o)
        else:
            origin_rows, origin_ecef = ((self._origin_rows, self._origin_ecef) if self.round_earth
                                        else (_NO_ORIGIN_ROWS, _NO_ORIGIN))
            derivative = self._derivative(self.time, self._state, details=True)
            _fill_outputs(self.round_earth, self._state, derivative, self._extra,
                          self._earth_parameters, origin_rows, origin_ecef, self.vehicle.mass_kg,
                          self.gravity, o)
        return _outputs_over(self.time, o)

    def state_derivative(self, surfaces=None):
        """d/dt of the state vector at the current state (for tests and linearisation);
        surfaces [eL, eR, rudder] held constant (default: the last surface state's positions)."""
        if surfaces is not None:
            self._work[_SURFACES_ROW, :6] = (*map(float, surfaces), 0.0, 0.0, 0.0)
            self._t_k = self.time
        if not self._compiled:
            return self._derivative(self.time, self._state)
        self._compiled_outputs(np.empty(_OUTPUTS))
        return self._work[0, :self._state.shape[0]].copy()      # the outputs' derivative (_entry)

    def _compiled_outputs(self, o):
        """The compiled outputs at the current state and time into o (_entry's outputs mode)."""
        environment = self.environment
        status = _direct()(
            False, True, self._state, _UNUSED, _UNUSED, _UNUSED, self.time, 0.0, self._t_k,
            environment.airspeed_mps, environment.cos_heading, environment.sin_heading,
            environment.turbulence_state(0.0), o, *(self._pack or self._packed_arguments()))
        if status:
            self._check_status(status)


def _surface_arrays(dt, surface_state):
    """(positions, rates) of a step's arguments as contiguous float arrays (the compiled step
    checks their size and values)."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError("dt must be finite and > 0 s")
    try:
        positions, rates = surface_state
        positions = np.ascontiguousarray(positions, _FLOAT)
        rates = np.ascontiguousarray(rates, _FLOAT)
    except (TypeError, ValueError):
        raise ValueError("surface_state must be (positions[3], rates[3]), finite") from None
    if positions.shape != (3,) or rates.shape != (3,):
        raise ValueError("surface_state must be (positions[3], rates[3]), finite")
    return positions, rates


_quat_to_dcm_rows = njit(cache=True)(quat_to_dcm_rows)     # compiled from the one Python source
_quat_rate = njit(cache=True)(quat_rate)
_geodetic_rates = njit(cache=True)(geodetic_rates)
_flight_path_and_course = njit(cache=True)(flight_path_and_course)
_EXTRA_SIZE = 14   # v_ned[3], airspeed, alpha, beta, mach, dynamic pressure, force[3], moment[3]
_OUTPUT_SIZE = _EXTRA_SIZE + 11  # + wind NED[3], density, height, clamped, surfaces[3], latitude
#                                  and longitude (round Earth; flat: 0)
_WORK_SIZE = _OUTPUT_SIZE + len(COEFFICIENT_NAMES)   # extra: then the rate kernels' coefficients
_WORK_ROWS, _EXTRA_ROW, _SURFACES_ROW = 7, 5, 6   # SixDofPlant._work: k1..k4, stage, extra, surfaces
_QUATERNION_AT_FLAT, _QUATERNION_AT_ROUND = 8, 6   # index of the quaternion in the state
_QUATERNION_AT = {False: _QUATERNION_AT_FLAT, True: _QUATERNION_AT_ROUND}
_HEIGHT = _EXTRA_SIZE + 4                # index of the height in extra (density before it)
# STATUS bits of the compiled entries (0: done); BEFORE_BUFFER, NOISE_EXHAUSTED: turbulence
CLAMPED, NOT_FINITE, BAD_SURFACES = 1, 2, 4      # table clamps counted; state; surface input
_TURBULENCE_ERRORS = BEFORE_BUFFER | NOISE_EXHAUSTED
# pack layout of SixDofPlant._packed_arguments: header [origin height, gravity, has limits,
# with wind rate, wind axes, turbulence sample time], limits [6], Earth [5], geometry [6],
# inertia and its inverse [9 + 9], map_ned origin rows [9] and ECEF [3], then the tables
_LIMITS = 6
_CLAMPS = 8                                       # layout: the clamp counts after the layout
_EARTH = _LIMITS + 6
_GEOMETRY = _EARTH + 5
_INERTIA = _GEOMETRY + 6
_ORIGIN = _INERTIA + 18
_HEADER = _ORIGIN + 12
_NO_ORIGIN_ROWS, _NO_ORIGIN = np.eye(3), np.zeros(3)
_FLOAT = np.dtype(float)
_quat_from_dcm_rows = njit(cache=True)(quat_from_dcm_rows)
_quat_to_euler = njit(cache=True)(quat_to_euler)
ZERO_AIRSPEED_MPS = 1e-9   # below: no air-relative motion, zero aerodynamic force and moment


@njit(cache=True, inline='always')
def _shifted(out, s, factor, k):
    """out = s + factor k (an RK4 stage's state); returns out."""
    for i in range(s.shape[0]):
        out[i] = s[i] + factor * k[i]
    return out


@njit(cache=True, inline='always')
def _rk4_update(out, s, h, k1, k2, k3, k4, quaternion_at):
    """out = the RK4 step s + h/6 (k1 + 2 (k2 + k3) + k4), the quaternion out[quaternion_at:+4]
    re-normalised (out may be s); returns out."""
    c = h / 6.0
    for j in range(s.shape[0]):
        out[j] = s[j] + c * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
    i = quaternion_at
    norm = math.sqrt(out[i] ** 2 + out[i + 1] ** 2 + out[i + 2] ** 2 + out[i + 3] ** 2)
    for j in range(i, i + 4):
        out[j] /= norm
    return out


@njit(cache=True)
def _store(values, derivative, details, extra):
    """derivative[:] = values, extra[:_EXTRA_SIZE] = details (the rate kernels' results)."""
    for i in range(len(values)):
        derivative[i] = values[i]
    for i in range(_EXTRA_SIZE):
        extra[i] = details[i]


@njit(cache=True, inline='always')
def _air_loads(ua, va, wa, density, speed_of_sound, left, right, rudder, p, q, r, geometry,
               alpha_grid, mach_grid, by_cell, wind_axes, c, clamps):
    """(airspeed, alpha, beta, mach, dynamic pressure, X, Y, Z, da, de, dr, clamps of this call)
    of the air-relative body velocity (ua, va, wa), surfaces [eL, eR, rudder] and body rates
    relative to the air mass; the coefficients into c. Below ZERO_AIRSPEED_MPS: alpha = beta = 0
    and no force (every aerodynamic term vanishes with V or V^2 as V -> 0)."""
    airspeed = math.sqrt(ua * ua + va * va + wa * wa)
    da, de, dr = 0.5 * (right - left), 0.5 * (left + right), rudder                   # (5.4-1)
    if not airspeed > ZERO_AIRSPEED_MPS:
        return airspeed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, da, de, dr, 0
    alpha, beta = math.atan2(wa, ua), math.asin(va / airspeed)
    mach = airspeed / speed_of_sound
    clamped = interpolate_coefficients(alpha_grid, mach_grid, by_cell, alpha, mach, c, clamps)
    cl, cd, cy = force_coefficients_kernel(c, beta, airspeed, p, q, r, da, de, dr, geometry,
                                           True, True, True)
    dynamic_pressure = 0.5 * density * airspeed * airspeed
    fx, fy, fz = body_force_axes_kernel(cl, cd, cy, alpha, beta, dynamic_pressure, geometry,
                                        wind_axes)
    return airspeed, alpha, beta, mach, dynamic_pressure, fx, fy, fz, da, de, dr, clamped


@njit(cache=True, inline='always')
def _air_moments(c, airspeed, alpha, beta, dynamic_pressure, fx, fy, fz, da, de, dr, p, q, r,
                 ua, wa, u_dot, w_dot, wind_body, has_wind_rate, rate_body, geometry):
    """(l, M, N) [N m] of _air_loads' state, with alpha_dot (A-68) of the air-relative
    acceleration: body-axis ground-velocity derivative (u_dot, w_dot) plus
    d/dt(R^T wind) = -omega x wind_body + R^T wind_rate (rates (p, q, r) of the frame that
    carries the wind; the wind's own rate only if has_wind_rate)."""
    if not airspeed > ZERO_AIRSPEED_MPS:
        return 0.0, 0.0, 0.0
    ua_dot = u_dot + (q * wind_body[2] - r * wind_body[1])
    wa_dot = w_dot + (p * wind_body[1] - q * wind_body[0])
    if has_wind_rate:
        ua_dot -= rate_body[0]
        wa_dot -= rate_body[2]
    alpha_dot = (ua * wa_dot - wa * ua_dot) / (ua * ua + wa * wa)
    return body_moment_kernel(c, beta, airspeed, p, q, r, da, de, dr, alpha_dot,
                              fx, fy, fz, dynamic_pressure, geometry)


@njit(cache=True, inline='always')
def rigid_body_rates(s, wind_n, wind_e, wind_d, has_wind_rate, rate_n, rate_e, rate_d, density,
                     speed_of_sound, gravity, left, right, rudder, geometry, inertia, inverse,
                     alpha_grid, mach_grid, by_cell, wind_axes, derivative, extra, clamps):
    """Flat Earth (appendix A): d/dt of the 15-state vector s into derivative, the intermediate
    quantities into extra (_EXTRA_SIZE; its entries from _OUTPUT_SIZE on hold the interpolated
    coefficients); returns the number of table clamps.
    NED wind [m/s] and its rate at the state's position, atmosphere at its height, surfaces
    [eL, eR, rudder] given; tables of AeroDatabase.kernel_tables (clamps[4] counts their
    clamps) and its force axes (wind_axes), vehicle arrays of VehicleParameters. The compiled single source of the plant's
    equations on the flat Earth."""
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
    c = extra[_OUTPUT_SIZE:_OUTPUT_SIZE + by_cell.shape[2]]      # coefficient scratch
    airspeed, alpha, beta, mach, dynamic_pressure, fx, fy, fz, da, de, dr, clamped = _air_loads(
        ua, va, wa, density, speed_of_sound, left, right, rudder, p, q, r, geometry,
        alpha_grid, mach_grid, by_cell, wind_axes, c, clamps)
    inv_m, g = 1.0 / geometry[MASS], gravity
    # (A-39-a), (A-42-a): ground-velocity derivative in body axes
    u_dot = fx * inv_m + g * r20 - (q * w - r * v)
    v_dot = fy * inv_m + g * r21 - (r * u - p * w)
    w_dot = fz * inv_m + g * r22 - (p * v - q * u)
    rate_body = (r00 * rate_n + r10 * rate_e + r20 * rate_d, 0.0,
                 r02 * rate_n + r12 * rate_e + r22 * rate_d)
    ml, mm, mn = _air_moments(c, airspeed, alpha, beta, dynamic_pressure, fx, fy, fz, da, de, dr,
                              p, q, r, ua, wa, u_dot, w_dot, wind_body, has_wind_rate, rate_body,
                              geometry)
    p_dot, q_dot, r_dot = angular_acceleration_kernel(inertia, inverse, p, q, r,
                                                      ml, mm, mn)                       # (A-39-b)
    lat_dot, lon_dot, _ = _geodetic_rates(latitude, -down, v_ned)
    q_rate = _quat_rate(quaternion, (p, q, r))
    _store((v_ned[0], v_ned[1], v_ned[2], lat_dot, lon_dot, u_dot, v_dot, w_dot,
            q_rate[0], q_rate[1], q_rate[2], q_rate[3], p_dot, q_dot, r_dot), derivative,
           (v_ned[0], v_ned[1], v_ned[2], airspeed, alpha, beta, mach, dynamic_pressure,
            fx, fy, fz, ml, mm, mn), extra)
    return clamped


@njit(cache=True, inline='always')
def round_earth_rates(s, latitude, longitude, wind_n, wind_e, wind_d, has_wind_rate, rate_n,
                      rate_e, rate_d, density, speed_of_sound, left, right, rudder, earth,
                      geometry, inertia, inverse, alpha_grid, mach_grid, by_cell, wind_axes,
                      derivative, extra, clamps):
    """Round rotating Earth: d/dt of the 13-state vector s = [ECEF position (3), velocity
    relative to the Earth in ECEF axes (3), quaternion body -> ECEF (4), body rates relative to
    inertial space (3)] into derivative, extra and the return value as rigid_body_rates; the
    geodetic latitude/longitude of the position, the local-NED wind and its rate at it, and the
    Earth's kernel_parameters (wires_plant.earth) given. Equations (Stevens, Lewis & Johnson,
    Aircraft Control and Simulation, 3rd ed., 1.7; the NESC check cases' formulation):
        r' = v,  v' = R F/m + g(r) - 2 Omega x v - Omega x (Omega x r)      (J2 gravitation g)
        q' = q * [0, omega_be] / 2,  omega_be = omega_bi - R^T Omega        (attitude vs Earth)
        omega_bi' = I^-1 (G - omega_bi x I omega_bi)                        (A-39-b, inertial)
    Aerodynamic damping and alpha_dot use omega_be (the air turns with the Earth); the wind is
    taken fixed in the local NED frame, whose transport rate (V / R, ~3e-5 rad/s) is neglected
    in the alpha_dot term."""
    x, y, z = s[0], s[1], s[2]
    vx, vy, vz = s[3], s[4], s[5]
    quaternion = (s[6], s[7], s[8], s[9])
    omega = earth[OMEGA]
    (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = _quat_to_dcm_rows(quaternion)  # body -> ECEF
    p, q, r = s[10] - c20 * omega, s[11] - c21 * omega, s[12] - c22 * omega    # relative to Earth
    u, v, w = (c00 * vx + c10 * vy + c20 * vz, c01 * vx + c11 * vy + c21 * vz,
               c02 * vx + c12 * vy + c22 * vz)
    (n00, n01, n02), (n10, n11, n12), (n20, n21, n22) = ned_rows(latitude, longitude)
    v_ned = (n00 * vx + n01 * vy + n02 * vz, n10 * vx + n11 * vy + n12 * vz,
             n20 * vx + n21 * vy + n22 * vz)
    ex = n00 * wind_n + n10 * wind_e + n20 * wind_d                    # wind in ECEF axes
    ey = n01 * wind_n + n11 * wind_e + n21 * wind_d
    ez = n02 * wind_n + n12 * wind_e + n22 * wind_d
    wind_body = (c00 * ex + c10 * ey + c20 * ez, c01 * ex + c11 * ey + c21 * ez,
                 c02 * ex + c12 * ey + c22 * ez)
    ua, va, wa = u - wind_body[0], v - wind_body[1], w - wind_body[2]
    c = extra[_OUTPUT_SIZE:_OUTPUT_SIZE + by_cell.shape[2]]      # coefficient scratch
    airspeed, alpha, beta, mach, dynamic_pressure, fx, fy, fz, da, de, dr, clamped = _air_loads(
        ua, va, wa, density, speed_of_sound, left, right, rudder, p, q, r, geometry,
        alpha_grid, mach_grid, by_cell, wind_axes, c, clamps)
    inv_m = 1.0 / geometry[MASS]
    gx, gy, gz = gravitation(x, y, z, earth)
    fex = (c00 * fx + c01 * fy + c02 * fz) * inv_m
    fey = (c10 * fx + c11 * fy + c12 * fz) * inv_m
    fez = (c20 * fx + c21 * fy + c22 * fz) * inv_m
    omega2 = omega * omega                        # Omega = (0, 0, omega) in ECEF
    ax = fex + gx + 2.0 * omega * vy + omega2 * x
    ay = fey + gy - 2.0 * omega * vx + omega2 * y
    az = fez + gz
    # body-axis derivative of the Earth-relative velocity: R^T v' - omega_be x v_body
    u_dot = c00 * ax + c10 * ay + c20 * az - (q * w - r * v)
    w_dot = c02 * ax + c12 * ay + c22 * az - (p * v - q * u)
    rate_body = ((n00 * rate_n + n10 * rate_e + n20 * rate_d) * c00
                 + (n01 * rate_n + n11 * rate_e + n21 * rate_d) * c10
                 + (n02 * rate_n + n12 * rate_e + n22 * rate_d) * c20, 0.0,
                 (n00 * rate_n + n10 * rate_e + n20 * rate_d) * c02
                 + (n01 * rate_n + n11 * rate_e + n21 * rate_d) * c12
                 + (n02 * rate_n + n12 * rate_e + n22 * rate_d) * c22)
    ml, mm, mn = _air_moments(c, airspeed, alpha, beta, dynamic_pressure, fx, fy, fz, da, de, dr,
                              p, q, r, ua, wa, u_dot, w_dot, wind_body, has_wind_rate, rate_body,
                              geometry)
    p_dot, q_dot, r_dot = angular_acceleration_kernel(inertia, inverse, s[10], s[11], s[12],
                                                      ml, mm, mn)
    q_rate = _quat_rate(quaternion, (p, q, r))
    _store((vx, vy, vz, ax, ay, az, q_rate[0], q_rate[1], q_rate[2], q_rate[3],
            p_dot, q_dot, r_dot), derivative,
           (v_ned[0], v_ned[1], v_ned[2], airspeed, alpha, beta, mach, dynamic_pressure,
            fx, fy, fz, ml, mm, mn), extra)
    return clamped


@njit(cache=True, inline='always')
def _evaluate(round_earth, s, t, t_k, left0, right0, rudder0, left_rate, right_rate, rudder_rate,
              airspeed, cos_heading, sin_heading, arguments, derivative, extra, clamps, grid,
              turbulence):
    """One derivative evaluation with the environment inside: surfaces [eL, eR, rudder]
    extrapolated by their rates from t_k (clipped to limits [low(3), high(3)] if has_limits),
    steady wind, gusts and turbulence (environment_kernel, which advances the turbulence grid
    and filter state in place), US76 at the clamped height, then rigid_body_rates or
    round_earth_rates; the constant arguments of _unpack; extra as SixDofPlant._extra
    (_OUTPUT_SIZE). Returns STATUS bits."""
    (limits, has_limits, origin_height, heights, speeds, directions, gusts, sample_time,
     turbulence_parameters, with_rate, gravity, earth, geometry, inertia, inverse, alpha_grid,
     mach_grid, by_cell, wind_axes, _, _) = arguments
    tau = t - t_k
    left, right, rudder = left0 + left_rate * tau, right0 + right_rate * tau, rudder0 + rudder_rate * tau
    if has_limits:
        left = min(max(left, limits[0]), limits[3])
        right = min(max(right, limits[1]), limits[4])
        rudder = min(max(rudder, limits[2]), limits[5])
    latitude, longitude = 0.0, 0.0
    if round_earth:
        latitude, longitude, height = geodetic_of_ecef(s[0], s[1], s[2], earth)
        down = -height
    else:
        down = s[2]
    wn, we, wd, rn, re, rd, environment_status = environment_kernel(
        t, down, origin_height, heights, speeds, directions, gusts, sample_time,
        turbulence_parameters, airspeed, with_rate, cos_heading, sin_heading, grid, turbulence)
    if environment_status:
        return environment_status
    height, clamped = clamp_altitude_kernel(-down)
    _, _, density, speed_of_sound = us1976_kernel(height)
    if round_earth:
        status = round_earth_rates(s, latitude, longitude, wn, we, wd, with_rate, rn, re, rd,
                                   density, speed_of_sound, left, right, rudder, earth, geometry,
                                   inertia, inverse, alpha_grid, mach_grid, by_cell, wind_axes,
                                   derivative, extra, clamps)
    else:
        status = rigid_body_rates(s, wn, we, wd, with_rate, rn, re, rd, density, speed_of_sound,
                                  gravity, left, right, rudder, geometry, inertia, inverse,
                                  alpha_grid, mach_grid, by_cell, wind_axes, derivative, extra,
                                  clamps)
    details = (wn, we, wd, density, -down, float(clamped), left, right, rudder, latitude, longitude)
    for i in range(11):
        extra[_EXTRA_SIZE + i] = details[i]
    return CLAMPED if status else 0


@njit(cache=True, inline='always')
def _fill_outputs(round_earth, s, derivative, extra, earth, origin_rows, origin_ecef, mass,
                  gravity, o):
    """PlantOutputs.values into o from a state, its derivative and extra: the vectors
    (_flat_outputs / _round_outputs), then the scalars (SCALAR_FIELDS)."""
    if round_earth:
        latitude, longitude = _round_outputs(s, derivative, extra, earth, origin_rows,
                                             origin_ecef, mass, gravity, o)
    else:
        _flat_outputs(s, derivative, extra, mass, gravity, o)
        latitude, longitude = s[3], s[4]
    flight_path, course = _flight_path_and_course((extra[0], extra[1], extra[2]))
    values = (extra[_HEIGHT], extra[3], extra[4], extra[5], extra[6], extra[7],
              extra[_HEIGHT - 1], latitude, longitude, flight_path, course, extra[_HEIGHT + 1])
    for i in range(12):
        o[_SCALARS + i] = values[i]


@njit(cache=True)
def _common_outputs(extra, mass, gravity, o):
    """The vectors both Earths take from extra: NED velocity, specific force, wind, force,
    moment, load factor, surfaces."""
    for i in range(3):
        o[_VELOCITY_NED + i] = extra[i]
        o[_SPECIFIC_FORCE + i] = extra[8 + i] / mass
        o[_WIND + i] = extra[_EXTRA_SIZE + i]
        o[_FORCE + i] = extra[8 + i]
        o[_MOMENT + i] = extra[11 + i]
        o[_LOAD_FACTOR + i] = o[_SPECIFIC_FORCE + i] / gravity
        o[_SURFACES + i] = extra[_EXTRA_SIZE + 6 + i]


@njit(cache=True)
def _flat_outputs(s, derivative, extra, mass, gravity, o):
    """The flat plant's vectors into o (inertial rates = rates)."""
    _common_outputs(extra, mass, gravity, o)
    for i in range(3):
        o[_POSITION + i] = s[i]
        o[_VELOCITY_BODY + i] = s[5 + i]
        o[_RATES + i] = s[12 + i]
        o[_ANGULAR_ACCEL + i] = derivative[12 + i]
        o[_RATES_INERTIAL + i] = s[12 + i]
    for i in range(4):
        o[_QUATERNION + i] = s[8 + i]
    o[_EULER], o[_EULER + 1], o[_EULER + 2] = _quat_to_euler((s[8], s[9], s[10], s[11]))


@njit(cache=True)
def _rows_product(a, b):
    """A B of two 3x3 matrices given as row tuples, as row tuples."""
    return ((a[0][0] * b[0][0] + a[0][1] * b[1][0] + a[0][2] * b[2][0],
             a[0][0] * b[0][1] + a[0][1] * b[1][1] + a[0][2] * b[2][1],
             a[0][0] * b[0][2] + a[0][1] * b[1][2] + a[0][2] * b[2][2]),
            (a[1][0] * b[0][0] + a[1][1] * b[1][0] + a[1][2] * b[2][0],
             a[1][0] * b[0][1] + a[1][1] * b[1][1] + a[1][2] * b[2][1],
             a[1][0] * b[0][2] + a[1][1] * b[1][2] + a[1][2] * b[2][2]),
            (a[2][0] * b[0][0] + a[2][1] * b[1][0] + a[2][2] * b[2][0],
             a[2][0] * b[0][1] + a[2][1] * b[1][1] + a[2][2] * b[2][1],
             a[2][0] * b[0][2] + a[2][1] * b[1][2] + a[2][2] * b[2][2]))


@njit(cache=True)
def _round_outputs(s, derivative, extra, earth, origin_rows, origin_ecef, mass, gravity, o):
    """The round plant's vectors into o; returns (latitude, longitude). map_ned: position
    origin_rows (r - r0), orientation origin_rows R; Euler angles of H_G R(vehicle) R; rates
    relative to the Earth = inertial - R^T Omega; d/dt of them = omega_bi' + omega_be x R^T
    Omega."""
    _common_outputs(extra, mass, gravity, o)
    latitude, longitude = extra[_EXTRA_SIZE + 9], extra[_EXTRA_SIZE + 10]   # _evaluate's
    c = _quat_to_dcm_rows((s[6], s[7], s[8], s[9]))                   # body -> ECEF
    local = ned_rows(latitude, longitude)
    omega = earth[OMEGA]
    earth_rate = (c[2][0] * omega, c[2][1] * omega, c[2][2] * omega)
    for i in range(3):
        o[_POSITION + i] = (origin_rows[i, 0] * (s[0] - origin_ecef[0])
                            + origin_rows[i, 1] * (s[1] - origin_ecef[1])
                            + origin_rows[i, 2] * (s[2] - origin_ecef[2]))
        o[_VELOCITY_BODY + i] = c[0][i] * s[3] + c[1][i] * s[4] + c[2][i] * s[5]
        o[_RATES + i] = s[10 + i] - earth_rate[i]
        o[_RATES_INERTIAL + i] = s[10 + i]
    p, q, r = o[_RATES], o[_RATES + 1], o[_RATES + 2]
    o[_ANGULAR_ACCEL] = derivative[10] + q * earth_rate[2] - r * earth_rate[1]
    o[_ANGULAR_ACCEL + 1] = derivative[11] + r * earth_rate[0] - p * earth_rate[2]
    o[_ANGULAR_ACCEL + 2] = derivative[12] + p * earth_rate[1] - q * earth_rate[0]
    origin = ((origin_rows[0, 0], origin_rows[0, 1], origin_rows[0, 2]),
              (origin_rows[1, 0], origin_rows[1, 1], origin_rows[1, 2]),
              (origin_rows[2, 0], origin_rows[2, 1], origin_rows[2, 2]))
    (o[_QUATERNION], o[_QUATERNION + 1], o[_QUATERNION + 2],
     o[_QUATERNION + 3]) = _quat_from_dcm_rows(_rows_product(origin, c))    # body -> map_ned
    o[_EULER], o[_EULER + 1], o[_EULER + 2] = _quat_to_euler(
        _quat_from_dcm_rows(_rows_product(local, c)))
    return latitude, longitude


@njit(cache=True, inline='always')
def _unpack(pack, layout):
    """The constant arguments of _evaluate after the heading, then the origin's rows and ECEF
    position, from SixDofPlant._packed_arguments' (pack, layout): views, no copies."""
    n, gust_rows, rows, columns, coefficients, n_turbulence = (layout[2], layout[3], layout[4],
                                                               layout[5], layout[6], layout[7])
    a = _HEADER + 3 * n
    b = a + 6 * gust_rows
    c = b + n_turbulence
    d = c + rows + columns
    return (pack[_LIMITS:_LIMITS + 6], pack[2] != 0.0, pack[0], pack[_HEADER:_HEADER + n],
            pack[_HEADER + n:_HEADER + 2 * n], pack[_HEADER + 2 * n:a],
            pack[a:b].reshape((gust_rows, 6)), pack[5], pack[b:c], pack[3] != 0.0, pack[1],
            pack[_EARTH:_EARTH + 5], pack[_GEOMETRY:_GEOMETRY + 6],
            pack[_INERTIA:_INERTIA + 9].reshape((3, 3)),
            pack[_INERTIA + 9:_INERTIA + 18].reshape((3, 3)), pack[c:c + rows],
            pack[c + rows:d], pack[d:d + rows * columns * coefficients].reshape(
                (rows, columns, coefficients)), pack[4] != 0.0,
            pack[_ORIGIN:_ORIGIN + 9].reshape((3, 3)), pack[_ORIGIN + 9:_ORIGIN + 12])


@njit(cache=True)
def _entry(stepping, with_outputs, s, new, positions, rates, t, dt, t_k, airspeed, cos_heading,
           sin_heading, turbulence, o, pack, layout, grid, work):
    """The compiled SixDofPlant.step (stepping), outputs (with_outputs) and advance (both);
    returns STATUS bits. The step: the surface state (positions, rates [3]) into work, new =
    the state dt [s] after s at t, layout[1] RK4 sub-steps of _evaluate (the same stages, times
    and quaternion normalisation as the per-stage path); new is not filled on bad surfaces or a
    turbulence error. The outputs: one more _evaluate (into k1's row), then _fill_outputs into
    o, at the step's end (new, t + dt) or else at (s, t) with work's surface state, valid at
    t_k; o is not filled if the step failed or on a turbulence error.
    One entry with one call site of the inlined _evaluate, for every mode: numba's IR inlining
    costs compile time for each inlined copy (an entry per mode and two sites in advance's, four
    copies, made the plant's cold compile about three times longer)."""
    arguments = _unpack(pack, layout)
    round_earth, n = layout[0] != 0, s.shape[0]
    surfaces = work[_SURFACES_ROW]
    substeps = 0
    if stepping:
        if not math.isfinite(positions[0] + positions[1] + positions[2]
                             + rates[0] + rates[1] + rates[2]):
            return BAD_SURFACES
        for i in range(3):
            surfaces[i], surfaces[3 + i] = positions[i], rates[i]
        substeps, t_k = layout[1], t
    left0, right0, rudder0, left_rate, right_rate, rudder_rate = (
        surfaces[0], surfaces[1], surfaces[2], surfaces[3], surfaces[4], surfaces[5])
    quaternion_at = _QUATERNION_AT_ROUND if round_earth else _QUATERNION_AT_FLAT
    k1, k2, k3, k4, stage = work[0, :n], work[1, :n], work[2, :n], work[3, :n], work[4, :n]
    extra = work[_EXTRA_ROW]
    clamps = layout[_CLAMPS:]
    h = dt / substeps if stepping else 0.0
    status = 0
    state, time = s, t
    for sub in range(substeps + 1 if with_outputs else substeps):
        last = sub == substeps          # the outputs' evaluation: one stage
        for i in range(1 if last else 4):
            if i == 0:
                at, at_time = state, (t + dt if stepping else t) if last else time
            else:
                factor = 1.0 if i == 3 else 0.5
                at = _shifted(stage, state, factor * h, work[i - 1, :n])
                at_time = time + factor * h
            status |= _evaluate(round_earth, at, at_time, t_k, left0, right0, rudder0,
                                left_rate, right_rate, rudder_rate, airspeed, cos_heading,
                                sin_heading, arguments, work[i, :n], extra, clamps, grid,
                                turbulence)
        if status & _TURBULENCE_ERRORS:
            return status
        if not last:
            _rk4_update(new, state, h, k1, k2, k3, k4, quaternion_at)
            state = new
            time += h
            if sub == substeps - 1:
                for m in range(n):
                    if not math.isfinite(new[m]):
                        return status | NOT_FINITE
    if with_outputs:
        _fill_outputs(round_earth, state, k1, extra, arguments[11], arguments[-2], arguments[-1],
                      arguments[12][MASS], arguments[10], o)
    return status


_VECTOR = types.float64[::1]
# the argument types of _entry as SixDofPlant passes them: the modes, its state and the arrays
# it makes (float64, C order; _UNUSED for those a mode does not use), the surface arrays of
# _surface_arrays, floats, then _packed_arguments' (pack, layout (int64), turbulence grid,
# work (2-D))
_ENTRY_TYPES = ((types.boolean,) * 2 + (_VECTOR,) * 4 + (types.float64,) * 6
                + (_VECTOR,) * 2 + (_VECTOR, types.int64[::1], _VECTOR, types.float64[:, ::1]))
_UNUSED = np.empty(0)


@functools.cache
def _direct():
    """The machine code of _entry for _ENTRY_TYPES (compiled or loaded from the cache at the
    first call), called without numba's type dispatch per call (about a third of a call's
    overhead with 15 arguments). It does not check the types: SixDofPlant passes only arrays
    it made or checked."""
    return _entry.compile(_ENTRY_TYPES)


STATE_NAMES = ("north", "east", "down", "latitude", "longitude", "u", "v", "w",
               "qw", "qx", "qy", "qz", "p", "q", "r")
ROUND_STATE_NAMES = ("x_ecef", "y_ecef", "z_ecef", "vx_ecef", "vy_ecef", "vz_ecef",
                     "qw", "qx", "qy", "qz", "p_inertial", "q_inertial", "r_inertial")

