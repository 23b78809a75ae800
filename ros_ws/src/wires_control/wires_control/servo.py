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
"""
from dataclasses import dataclass
import math

import numpy as np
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


@dataclass(frozen=True)
class ServoState:
    time: float
    position: np.ndarray
    rate: np.ndarray


@dataclass(frozen=True)
class _Failure:
    mode: str
    start_time_s: float
    direction: float


class ServoBank:
    """The servos of all surfaces, stepped together under a zero-order-held command."""

    def __init__(self, configs, initial_position=None):
        self.configs = tuple(configs)
        if not self.configs or not all(isinstance(c, SurfaceConfig) for c in self.configs):
            raise ValueError("configs must be a non-empty sequence of SurfaceConfig")
        self.names = tuple(c.name for c in self.configs)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"configs: surface names must be unique, got {self.names}")
        n = len(self.configs)
        self._travel = np.array([c.travel_limit_rad for c in self.configs])
        self._surface_limits = tuple((c.command_limit_rad, c.travel_limit_rad, c.rate_limit_rps,
                                      c.order == 1, c.time_constant_s) for c in self.configs)
        self._command_limits = tuple(c.command_limit_rad for c in self.configs)
        self._discrete = {}
        self._failures = [None] * n
        self._stuck_at = np.full(n, np.nan)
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
        return ServoState(self._time, self._position.copy(), self._rate.copy())

    def reset(self, position=None, time=0.0):
        """Rest at the given positions [rad] (default: the bank's initial_position, 0 unless
        given), failures kept."""
        n = len(self.configs)
        self._position = (self.rest_position.copy() if position is None
                          else self._vector("position", position))
        self._position = np.clip(self._position, -self._travel, self._travel)
        self._rate = np.zeros(n)
        self._time = float(time)
        self._stuck_at[:] = np.nan

    def set_failure(self, surface, mode, start_time_s=0.0, direction=1.0):
        """Schedule a failure of a surface (index or name); mode None clears it.
        direction (+1 / -1) picks the travel stop of "hard_over"."""
        index = self._index(surface)
        if mode is None:
            self._failures[index] = None
            self._stuck_at[index] = np.nan
            return
        if mode not in FAILURE_MODES:
            raise ValueError(f"failure mode must be one of {FAILURE_MODES} or None, got {mode!r}")
        if not math.isfinite(start_time_s):
            raise ValueError(f"start_time_s must be finite, got {start_time_s}")
        if direction not in (1, -1, 1.0, -1.0):
            raise ValueError(f"direction must be +1 or -1, got {direction!r}")
        self._failures[index] = _Failure(mode, float(start_time_s), float(direction))
        self._stuck_at[index] = np.nan

    def step(self, dt, command):
        """Advance by dt under the held command [rad]; returns (position, rate) at t + dt."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0 s, got {dt}")
        u = self._command_values(command)
        stuck = self._apply_failures(u)
        positions, rates = [], []
        for i, (phi00, phi01, phi10, phi11, gamma0, gamma1) in enumerate(self._matrices(dt)):
            command_limit, travel, rate_limit, first_order, time_constant = self._surface_limits[i]
            ui = u[i]
            old, old_rate = float(self._position[i]), float(self._rate[i])
            position = phi00 * old + phi01 * old_rate + gamma0 * ui          # exact linear step
            rate = (ui - position) / time_constant if first_order else \
                phi10 * old + phi11 * old_rate + gamma1 * ui
            # limits after the exact linear step
            step_limit = rate_limit * dt
            position = old + min(max(position - old, -step_limit), step_limit)
            rate = min(max(rate, -rate_limit), rate_limit)
            at_stop = abs(position) >= travel
            position = min(max(position, -travel), travel)
            if at_stop and rate * position > 0.0:
                rate = 0.0
            if stuck[i]:
                position, rate = float(self._stuck_at[i]), 0.0
            positions.append(position)
            rates.append(rate)
        self._position, self._rate = np.array(positions), np.array(rates)
        self._time += dt
        return self._position.copy(), self._rate.copy()

    # --- internals ----------------------------------------------------------------------
    def _apply_failures(self, u):
        """Modify u (list) in place for active failures; returns the stuck flags (list)."""
        stuck = [False] * len(self.configs)
        for i, failure in enumerate(self._failures):
            if failure is None or self._time < failure.start_time_s - 1e-12:
                continue
            if failure.mode == "stuck":
                if math.isnan(self._stuck_at[i]):
                    self._stuck_at[i] = self._position[i]
                stuck[i] = True
            elif failure.mode == "hard_over":
                u[i] = failure.direction * float(self._travel[i])
            else:
                u[i] = 0.0
        return stuck

    def _matrices(self, dt):
        """Per surface (Phi00, Phi01, Phi10, Phi11, Gamma0, Gamma1) floats (first order padded
        with zeros), cached per dt."""
        key = round(dt * 1e12)
        if key not in self._discrete:
            rows = []
            for config in self.configs:
                p, g = exact_discretization(*config.continuous_matrices(), dt)
                phi, gamma = np.zeros((2, 2)), np.zeros(2)
                size = p.shape[0]
                phi[:size, :size], gamma[:size] = p, g
                rows.append(tuple(phi.ravel().tolist()) + tuple(gamma.tolist()))
            self._discrete[key] = tuple(rows)
        return self._discrete[key]

    def _command_values(self, command):
        """The command as floats clipped to +-command_limit (validated as _vector)."""
        try:
            values = list(map(float, command))
        except (TypeError, ValueError):
            values = None
        if values is None or len(values) != len(self.configs) or not all(map(math.isfinite, values)):
            values = self._vector("command", command).tolist()
        return [min(max(v, -limit), limit) for v, limit in zip(values, self._command_limits)]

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
