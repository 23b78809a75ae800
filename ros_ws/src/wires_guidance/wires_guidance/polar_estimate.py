"""The lift and drag the vehicle really has, learned in flight from its accelerometers (issue 15).

The accelerometers measure the specific force f = F_aero / m of the truth (no thrust). In wind
axes (W_B R of (A-13)) its components are the truth's lift and drag per mass:
  D/m = -f_xw,  L/m = -f_zw.
The prediction's own L/m, D/m at the same airspeed, alpha and altitude (the model's trimmed
polar, atmosphere and mass: point_mass.PointMassModel.lift_drag_per_mass) are filtered
alongside (first order: sums forgotten at exp(-dt / tau), starting from zero, so the first
sample weighs as much as any later one, not as tau's worth), and the polar scale is the ratio
of the filtered values:
  k_L = <L/m>_measured / <L/m>_model,  k_D = <D/m>_measured / <D/m>_model,
which the prediction multiplies its CL and CD by (with_polar_scale). The ratio of the means (not
the mean of the ratios) weighs each sample by its force, so the low-q samples of the release
count little. The model is taken at the commanded alpha when the guidance gives it: the
prediction flies the command, so the scale then also takes up what the vehicle does not track
(an elevator at its stop holding 19.5 deg for a 20 deg command loses 2.5 % of the lift the
prediction counts on). Such samples wait until the command has been steady for
settle_time_s (the release's pull-up and the alpha switch are transients, not the polar). It takes up what a model error moves in the glide: CL and CD errors, the trim
drag of a displaced CG or a weaker elevon, a mass error (per mass), a density error.

reference "measured" takes the model at the measured alpha instead (the command still gates the
samples): the scale is then the polar's error at the alpha flown, not what the vehicle fails to
track. A vehicle whose elevons cannot trim the high alpha flies a lower one, whose glide ratio
on the back side of the polar is better than the command's: against the command that reads as
a better polar, which the prediction then carries into the low-alpha band, where it is not
(the campaign's runs 36, 50, 59 land 0.6-1.8 km short so); against the alpha flown it reads as
the trim's lift loss and drag, a conservative scale for the band to come. restart: each steady
command (the release's alpha, then the low alpha after the switch) starts the filter afresh,
so the estimate of one alpha band is not carried by tau into the next. warm_up_s: after each
(re)start the scale given stays the one before (None at the first: the caller's prior) until the
samples span warm_up_s: the ratio of the first few samples of a band reads the transient that
the command change started (campaign run 81: 0.5 to 1.6 in 2 s at the alpha switch), and each
reading would otherwise re-plan.
"""
import math

import numpy as np

from wires_guidance.command_filter import CommandFilter
from wires_plant.frames import dcm_body_to_wind

SCALE_LIMITS = (0.5, 2.0)      # the estimate is held within these (a failed sensor cannot
                               # make the prediction fly a polar twice off)
STEADY_COMMAND_RAD = 1e-5      # a commanded alpha moving less per sample is steady
REFERENCES = ("commanded", "measured")   # the alpha the model is taken at (module docstring)


def lift_drag_per_mass(specific_force_body, alpha_rad, beta_rad) -> tuple:
    """(L/m, D/m) [m/s^2] from a body specific force [m/s^2] (wind axes of (A-13))."""
    wind = dcm_body_to_wind(alpha_rad, beta_rad) @ np.asarray(specific_force_body, dtype=float)
    return -float(wind[2]), -float(wind[0])


class PolarEstimator:
    """Filtered measured and modelled lift and drag per mass, and their ratio (module docstring).

    model: the guidance's PointMassModel; time_constant_s: the first-order filter's; samples
    below min_dynamic_pressure_pa are skipped (the release's low q: forces near the noise of
    the transient).
    """

    def __init__(self, model, time_constant_s=10.0, min_dynamic_pressure_pa=1000.0,
                 settle_time_s=5.0, reference="commanded", restart=False, warm_up_s=0.0):
        tau = float(time_constant_s)
        if not (math.isfinite(tau) and tau > 0.0):
            raise ValueError(f"time_constant_s must be finite and > 0, got {time_constant_s}")
        self.model = model
        self.min_dynamic_pressure_pa = float(min_dynamic_pressure_pa)
        self.filter = CommandFilter(tau)        # (L meas, D meas, L model, D model)
        self.settle_time_s = float(settle_time_s)
        if reference not in REFERENCES:
            raise ValueError(f"reference must be one of {REFERENCES}, got {reference!r}")
        self.reference, self.restart = reference, bool(restart)
        self.warm_up_s = float(warm_up_s)
        if not (math.isfinite(self.warm_up_s) and self.warm_up_s >= 0.0):
            raise ValueError(f"warm_up_s must be finite and >= 0, got {warm_up_s}")
        self._restart_due = False
        self._held, self._started_s = None, None   # the scale given during a warm-up, its start
        self.time_s = self.call_s = None   # the last sample taken, the last update call
        self.command_rad = self.steady_since_s = None   # the commanded alpha and since when

    @property
    def scale(self):
        """(k_L, k_D), held within SCALE_LIMITS; None before the first sample; during a
        warm-up (warm_up_s) the scale before the restart."""
        if self.filter.state is None:
            return None
        if self.time_s - self._started_s < self.warm_up_s:
            return self._held
        lift, drag, lift_model, drag_model = self.filter.state
        return tuple(float(np.clip(value / model, *SCALE_LIMITS))
                     for value, model in ((lift, lift_model), (drag, drag_model)))

    def _steady(self, t, commanded_alpha_rad):
        """Whether the commanded alpha has been steady for settle_time_s at time t."""
        if self.command_rad is None or abs(commanded_alpha_rad - self.command_rad) > STEADY_COMMAND_RAD:
            self.steady_since_s = t
            self._restart_due = self.restart
        self.command_rad = commanded_alpha_rad
        return t - self.steady_since_s >= self.settle_time_s

    def update(self, time_s, specific_force_body, airspeed_mps, alpha_rad, beta_rad, altitude_m,
               dynamic_pressure_pa, commanded_alpha_rad=None):
        """Take one accel + air-data sample (same stamp); returns the scale. The model is taken
        at `commanded_alpha_rad` (once steady; None or reference "measured": at the measured
        alpha). A sample not after the previous one, or a non-finite one, is rejected
        (ValueError) and the estimate kept."""
        t = float(time_s)
        if not math.isfinite(t) or (self.call_s is not None and t <= self.call_s):
            raise ValueError(f"polar sample time {time_s} s must be finite and after {self.call_s} s")
        previous_call_s, self.call_s = self.call_s, t
        reference = alpha_rad
        if commanded_alpha_rad is not None:
            command = float(commanded_alpha_rad)
            if not (math.isfinite(command) and self._steady(t, command)):
                return self.scale
            if self.reference == "commanded":
                reference = command
        if not dynamic_pressure_pa >= self.min_dynamic_pressure_pa:
            return self.scale
        sample = np.array(lift_drag_per_mass(specific_force_body, alpha_rad, beta_rad)
                          + self.model.lift_drag_per_mass(airspeed_mps, reference, altitude_m))
        if not (np.isfinite(sample).all() and sample[2] > 0.0 and sample[3] > 0.0):
            raise ValueError("polar sample is not finite (or the model's lift or drag is not > 0)")
        if self.filter.state is None or self._restart_due:
            self._held, self._started_s = self.scale, t
            self.filter.reset(np.zeros(sample.size))
            self._restart_due = False
            since = t - previous_call_s if previous_call_s is not None else 1.0
        else:
            since = t - self.time_s
        self.filter.update(sample, since)
        self.time_s = t
        return self.scale
