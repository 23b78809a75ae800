"""First-order command filter of the guidance output (thesis section 5.4: time constant 0.4 s).

tau y_dot + y = u, discretised exactly for an input held over the step (zero-order hold):
  y_{k+1} = u_k + (y_k - u_k) exp(-dt / tau).
tau = 0 passes the command through. Filters any number of channels at once (alpha, bank).
rate_limit [unit/s] per channel (inf: none, to rounding) then bounds each output's change per
step to rate_limit dt: the shaped command a rate-limited roll can follow (None: no limit at all).
"""
import math

import numpy as np


class CommandFilter:
    """Exact-discretisation first-order lag; `update(command, dt)` returns the filtered command."""

    def __init__(self, time_constant_s=0.4, initial=None, rate_limit=None):
        tau = float(time_constant_s)
        if not (math.isfinite(tau) and tau >= 0.0):
            raise ValueError(f"time_constant_s must be finite and >= 0, got {time_constant_s}")
        self.time_constant_s = tau
        self.rate_limit = None
        if rate_limit is not None:
            self.rate_limit = np.array(rate_limit, dtype=float, ndmin=1)
            if not np.all(self.rate_limit > 0.0):
                raise ValueError(f"rate_limit must be > 0 per channel, got {rate_limit}")
        self.state = None if initial is None else self._values("initial", initial)[0]
        self._dt = None
        self._decay = 0.0
        self._bound = None          # rate_limit dt of the step length _dt

    @staticmethod
    def _values(name, value):
        """(array, its items as floats) of a finite value."""
        value = np.array(value, dtype=float, ndmin=1)
        items = value.ravel().tolist()
        if not all(map(math.isfinite, items)):
            raise ValueError(f"{name} must be finite")
        return value, items

    def reset(self, value):
        """Set the output (e.g. to the measured attitude at engagement)."""
        self.state = self._values("value", value)[0]

    def update(self, command, dt):
        """Advance by dt [s] > 0 under `command` held over the step; returns the new output.

        The first call without an initial state starts at the command."""
        command, items = self._values("command", command)
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        if self.state is None:
            self.state = command.copy()
            return self.state.copy()
        if self.state.shape != command.shape:
            raise ValueError(f"command must have shape {self.state.shape}, got {command.shape}")
        if self.rate_limit is not None and self.rate_limit.shape != command.shape:
            raise ValueError(f"rate_limit must have one value per channel {command.shape}, "
                             f"got {self.rate_limit.shape}")
        if dt != self._dt:
            self._dt = dt
            self._decay = math.exp(-dt / self.time_constant_s) if self.time_constant_s > 0.0 else 0.0
            if self.rate_limit is not None:
                self._bound = (self.rate_limit * dt).ravel().tolist()
        # per channel in floats (the same IEEE operations as on the arrays)
        decay, state = self._decay, self.state.ravel().tolist()
        output = [u + (y - u) * decay for u, y in zip(items, state)]
        if self._bound is not None:
            output = [y + min(max(x - y, -bound), bound)
                      for x, y, bound in zip(output, state, self._bound)]
        self.state = np.array(output).reshape(command.shape)
        return self.state.copy()
