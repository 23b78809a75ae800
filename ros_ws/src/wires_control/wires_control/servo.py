"""Control-surface servo models: second order (A-83-a) or first order (TM-600 (2.4)), with command,
rate and travel limits and scheduled failures.

    second order: delta_ddot = omega^2 (u - delta) - 2 zeta omega delta_dot        (A-83-a)
    first order:  delta_dot  = (u - delta) / T_a                                    TM-600 (2.4)

The linear part is discretised exactly for a zero-order-held command (matrix exponential,
computed once per dt). The limits act after the exact linear step, so a step is exact whenever
no limit is active: the command is clipped to +-command_limit; the position change to
+-rate_limit dt (and the rate to +-rate_limit); the position to +-travel_limit (rate zeroed at
the stop). Defaults: command and travel limit 20 deg (thesis 5.4, fig. 5.4-1), 4 Hz, zeta 1/sqrt(2),
rate limit 1000 deg/s, i.e. effectively none, as the thesis models none; AERO.md section 7
suggests 60 deg/s for a physical electromechanical actuator (set rate_limit_deg_s in the scenario).

Failures (as JSBSim actuators offer), active from the first step that starts at or after their
start time: "stuck" (position frozen, rate 0), "hard_over" (command replaced by the travel stop
on the given side; the servo runs there at its own dynamics and rate limit), "zero" (command
replaced by 0).

One step of all surfaces (linear step, limits, failures) is one compiled kernel, `_bank_step`.
"""
from dataclasses import dataclass
import math

import numpy as np
from numba import njit
from scipy import linalg

DEG = math.pi / 180.0
FAILURE_MODES = ("stuck", "hard_over", "zero")


@dataclass(frozen=True)
class SurfaceConfig:
    """One surface's servo, SI units inside (rad, rad/s, s)."""
    name: str = "surface"
    order: int = 2
    frequency_hz: float = 4.0
    damping: float = 1.0 / math.sqrt(2.0)
    time_constant_s: float = 0.1
    command_limit_rad: float = 20.0 * DEG
    travel_limit_rad: float = 20.0 * DEG
    rate_limit_rps: float = 1000.0 * DEG

    # keys of a scenario mapping -> (field, factor to SI)
    _MAPPING_KEYS = {
        "order": ("order", None), "frequency_hz": ("frequency_hz", 1.0), "damping": ("damping", 1.0),
        "time_constant_s": ("time_constant_s", 1.0), "command_limit_deg": ("command_limit_rad", DEG),
        "travel_limit_deg": ("travel_limit_rad", DEG), "rate_limit_deg_s": ("rate_limit_rps", DEG),
    }

    def __post_init__(self):
        self.validate()

    @classmethod
    def from_mapping(cls, name, mapping):
        """From a scenario dict with keys order, frequency_hz, damping, time_constant_s,
        command_limit_deg, travel_limit_deg, rate_limit_deg_s (all optional)."""
        values = {}
        for key, value in dict(mapping).items():
            if key not in cls._MAPPING_KEYS:
                raise ValueError(f"servo '{name}': unknown field '{key}' "
                                 f"(allowed: {', '.join(cls._MAPPING_KEYS)})")
            target, factor = cls._MAPPING_KEYS[key]
            try:
                values[target] = value if factor is None else float(value) * factor
            except (TypeError, ValueError):
                raise ValueError(f"servo '{name}': {key} must be a number, got {value!r}") from None
        try:
            return cls(name=name, **values)
        except ValueError as error:       # name the scenario's field, not the SI one
            message = str(error)
            for key, (target, _) in cls._MAPPING_KEYS.items():
                message = message.replace(f": {target} ", f": {key} ")
            raise ValueError(message) from None

    def validate(self):
        where = f"servo '{self.name}'"
        if self.order not in (1, 2):
            raise ValueError(f"{where}: order must be 1 or 2, got {self.order!r}")
        for name in ("frequency_hz", "damping", "time_constant_s", "command_limit_rad",
                     "travel_limit_rad", "rate_limit_rps"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not value > 0.0 or math.isnan(value):
                raise ValueError(f"{where}: {name} must be > 0, got {value!r}")
        for name in ("frequency_hz", "damping", "time_constant_s"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{where}: {name} must be finite, got {getattr(self, name)!r}")

    @property
    def omega(self):
        return 2.0 * math.pi * self.frequency_hz

    def continuous_matrices(self):
        """(A, B) of x_dot = A x + B u, x = [delta, delta_dot] (order 2) or [delta] (order 1)."""
        if self.order == 2:
            w, z = self.omega, self.damping
            return np.array([[0.0, 1.0], [-w * w, -2.0 * z * w]]), np.array([0.0, w * w])  # (A-83-a)
        return np.array([[-1.0 / self.time_constant_s]]), np.array([1.0 / self.time_constant_s])

    def transfer(self):
        """(num, den) of delta/delta_com, descending powers of s."""
        if self.order == 2:
            w, z = self.omega, self.damping
            return np.array([w * w]), np.array([1.0, 2.0 * z * w, w * w])
        return np.array([1.0]), np.array([self.time_constant_s, 1.0])


def exact_discretization(a, b, dt):
    """(Phi, Gamma) of x_{k+1} = Phi x_k + Gamma u_k for a zero-order-held u (matrix exponential)."""
    n = a.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n] = a, b
    expm = linalg.expm(block * dt)
    return expm[:n, :n], expm[:n, n]


STUCK, HARD_OVER = 1.0, 2.0     # failure mode codes in the kernel's rows (FAILURE_MODES index + 1)


@njit(cache=True)
def _bank_step(params, state, command, dt, time):
    """One step of every servo under the held command, in place on state (rows position,
    rate, stuck-at); params rows: Phi00, Phi01, Phi10, Phi11, Gamma0, Gamma1, command limit,
    travel, rate limit, first order, time constant, failure mode, start, direction. Returns
    False (state untouched) when a command is not finite."""
    n = command.shape[0]
    for i in range(n):
        if not math.isfinite(command[i]):
            return False
    for i in range(n):
        phi00, phi01, phi10, phi11, gamma0, gamma1 = params[i, 0], params[i, 1], params[i, 2], \
            params[i, 3], params[i, 4], params[i, 5]
        command_limit, travel, rate_limit = params[i, 6], params[i, 7], params[i, 8]
        u = command[i]
        u = -command_limit if -command_limit > u else u                  # clipped command
        u = command_limit if command_limit < u else u
        old, old_rate = state[0, i], state[1, i]
        stuck = False
        mode = params[i, 11]
        if mode != 0.0 and not time < params[i, 12] - 1e-12:                # failure active
            if mode == STUCK:
                if math.isnan(state[2, i]):
                    state[2, i] = old
                stuck = True
            elif mode == HARD_OVER:
                u = params[i, 13] * travel
            else:                                                           # zero
                u = 0.0
        position = phi00 * old + phi01 * old_rate + gamma0 * u              # exact linear step
        if params[i, 9] != 0.0:                                             # TM-600 (2.4)
            rate = (u - position) / params[i, 10]
        else:                                                               # (A-83-a)
            rate = phi10 * old + phi11 * old_rate + gamma1 * u
        # limits after the exact linear step
        step_limit = rate_limit * dt
        change = position - old
        change = -step_limit if -step_limit > change else change
        change = step_limit if step_limit < change else change
        position = old + change
        rate = -rate_limit if -rate_limit > rate else rate
        rate = rate_limit if rate_limit < rate else rate
        at_stop = abs(position) >= travel
        position = -travel if -travel > position else position
        position = travel if travel < position else position
        if at_stop and rate * position > 0.0:
            rate = 0.0
        if stuck:
            position, rate = state[2, i], 0.0
        state[0, i], state[1, i] = position, rate
    return True


@dataclass(frozen=True)
class ServoState:
    time: float
    position: np.ndarray
    rate: np.ndarray


class ServoBank:
    """The servos of all surfaces, stepped together under a zero-order-held command."""

    def __init__(self, configs, initial_position=None):
        self.configs = tuple(configs)
        if not self.configs or not all(isinstance(c, SurfaceConfig) for c in self.configs):
            raise ValueError("configs must be a non-empty sequence of SurfaceConfig")
        self.names = tuple(c.name for c in self.configs)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"configs: surface names must be unique, got {self.names}")
        self._travel = np.array([c.travel_limit_rad for c in self.configs])
        # per surface: command limit, travel, rate limit, first order (1/0), time constant,
        # failure mode (0 none, else FAILURE_MODES index + 1), failure start, direction
        self._limits = np.array([(c.command_limit_rad, c.travel_limit_rad, c.rate_limit_rps,
                                  float(c.order == 1), c.time_constant_s, 0.0, 0.0, 1.0)
                                 for c in self.configs])
        self._discrete = {}
        self._params_dt, self._params = None, None    # the kernel's (n, 14) rows of one dt
        self.rest_position = np.clip(self._vector(
            "initial_position", 0.0 if initial_position is None else initial_position),
            -self._travel, self._travel)
        self.reset()

    @classmethod
    def default(cls, names=("elevon_left", "elevon_right", "rudder")):
        return cls([SurfaceConfig(name=name) for name in names])

    @classmethod
    def from_mapping(cls, surfaces, failures=()):
        """From scenario data: surfaces = {name: SurfaceConfig.from_mapping fields} (wire order),
        failures = [{"surface", "mode", "start_time_s" (default 0), "direction" (default +1)}]."""
        bank = cls([SurfaceConfig.from_mapping(name, fields or {}) for name, fields in surfaces.items()])
        for entry in failures:
            unknown = set(entry) - {"surface", "mode", "start_time_s", "direction"}
            if unknown or "surface" not in entry or "mode" not in entry:
                raise ValueError(f"failure entry {entry!r}: needs surface and mode, optional "
                                 f"start_time_s and direction (unknown: {sorted(unknown)})")
            bank.set_failure(entry["surface"], entry["mode"], float(entry.get("start_time_s", 0.0)),
                             entry.get("direction", 1.0))
        return bank

    @property
    def state(self):
        return ServoState(self._time, self._state[0].copy(), self._state[1].copy())

    def reset(self, position=None, time=0.0):
        """Rest at the given positions [rad] (default: the bank's initial_position, 0 unless
        given), failures kept."""
        position = (self.rest_position if position is None
                    else self._vector("position", position))
        # rows: position, rate, stuck-at position (NaN until a stuck failure freezes it)
        self._state = np.array([np.clip(position, -self._travel, self._travel),
                                np.zeros(len(self.configs)), np.full(len(self.configs), np.nan)])
        self._time = float(time)

    def set_failure(self, surface, mode, start_time_s=0.0, direction=1.0):
        """Schedule a failure of a surface (index or name); mode None clears it.
        direction (+1 / -1) picks the travel stop of "hard_over"."""
        index = self._index(surface)
        self._params_dt = None
        if mode is None:
            self._limits[index, 5:] = 0.0, 0.0, 1.0
            self._state[2, index] = np.nan
            return
        if mode not in FAILURE_MODES:
            raise ValueError(f"failure mode must be one of {FAILURE_MODES} or None, got {mode!r}")
        if not math.isfinite(start_time_s):
            raise ValueError(f"start_time_s must be finite, got {start_time_s}")
        if direction not in (1, -1, 1.0, -1.0):
            raise ValueError(f"direction must be +1 or -1, got {direction!r}")
        self._limits[index, 5:] = FAILURE_MODES.index(mode) + 1, start_time_s, direction
        self._state[2, index] = np.nan

    def step(self, dt, command):
        """Advance by dt under the held command [rad]; returns (position, rate) at t + dt."""
        self.advance(dt, command)
        return self._state[0].copy(), self._state[1].copy()

    def advance(self, dt, command):
        """step without its return value (the bank's state is `state`)."""
        if dt != self._params_dt:
            if not (math.isfinite(dt) and dt > 0.0):
                raise ValueError(f"dt must be finite and > 0 s, got {dt}")
            self._params = np.hstack([self._matrices(dt), self._limits])
            self._params_dt = dt
        try:
            u = np.ascontiguousarray(command, dtype=float)
        except (TypeError, ValueError):
            u = None
        if u is None or u.shape != self._travel.shape or not _bank_step(
                self._params, self._state, u, dt, self._time):
            _bank_step(self._params, self._state, self._vector("command", command), dt, self._time)
        self._time += dt

    # --- internals ----------------------------------------------------------------------
    def _matrices(self, dt):
        """Per surface (Phi00, Phi01, Phi10, Phi11, Gamma0, Gamma1) (n, 6) (first order padded
        with zeros), cached per dt."""
        key = round(dt * 1e12)
        if key not in self._discrete:
            rows = []
            for config in self.configs:
                p, g = exact_discretization(*config.continuous_matrices(), dt)
                phi, gamma = np.zeros((2, 2)), np.zeros(2)
                size = p.shape[0]
                phi[:size, :size], gamma[:size] = p, g
                rows.append(np.concatenate([phi.ravel(), gamma]))
            self._discrete[key] = np.array(rows)
        return self._discrete[key]

    def _vector(self, name, value):
        array = np.broadcast_to(np.asarray(value, dtype=float), (len(self.configs),)).copy() \
            if np.ndim(value) == 0 else np.asarray(value, dtype=float)
        if array.shape != (len(self.configs),) or not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be {len(self.configs)} finite values [rad] "
                             f"({', '.join(self.names)}), got {value!r}")
        return array.copy()

    def _index(self, surface):
        if isinstance(surface, str):
            if surface not in self.names:
                raise ValueError(f"surface must be one of {self.names}, got {surface!r}")
            return self.names.index(surface)
        if not (isinstance(surface, (int, np.integer)) and 0 <= surface < len(self.names)):
            raise ValueError(f"surface index must be 0..{len(self.names) - 1}, got {surface!r}")
        return int(surface)
