"""The guidance's side of the lockstep loop (no ROS): odometry, navsat, air data and wind ->
attitude command (alpha, beta = 0, bank) through the GA planner (wires_guidance.planner) and the
command filter.

    loop = GuidanceLoop(scenario)
    if loop.replan_due(stamp_ns):
        plan = loop.replan(stamp_ns, loop.glide_state(odometry, navsat, wind_ned))
    alpha, beta, bank = loop.command(stamp_ns, odometry, air, accel)

`odometry` is a wires_msgs.contract.OdometryData, `navsat` a NavSatData, `wind_ned` the wind
[m/s] NED, `air` the air-data values in contract order (AIR_DATA_NAMES). Law `ga` re-plans every
guidance.replan_period_s (`replan` returns None and keeps the previous plan when the planner
refuses the state, `replan_error` says why); law `hold`, and the time before the first plan,
fly the alpha schedule with guidance.hold_bank_deg. The command goes through the first-order
filter (guidance.filter_time_constant_s; engaged at the measured alpha and roll; its bank
rate-limited at guidance.bank_rate_limit_dps when given: a re-plan's new bank is rolled into,
not stepped to), and its bank -- the velocity bank mu of (C-1) that the plan flies -- is
converted to the Euler roll the controller tracks (5.2-1; frames.roll_for_velocity_bank).
`replan` may run in another thread than `command` (real time): the plan is swapped under a
lock. The guidance node (wires_guidance.guidance_node) and the bare loop (wires_bringup.bare)
both drive this class.

guidance.wind_estimate.enabled (issue 15): `command` feeds each step's odometry and air data to
the wind estimator (wires_guidance.wind_estimate: ground velocity minus the air-relative
velocity, at the loop rate, as an INS and an air-data system measure it), and the re-plans fly
the forecast profile plus its filtered bias (vertical included) and come early when the bias
moves (Planner.due); the bias a re-plan takes is that of the step before (10 ms old). The
re-plan's initial state keeps the wind topic's sample for the air-relative velocity (a sensed
value at its own rate: on the 20 s re-plan grid it is the sample of that step).
guidance.polar_estimate.enabled: `command` also feeds the accel topic's specific force to the
polar estimator (wires_guidance.polar_estimate; `reads_accel`), and the re-plans fly the
model's trimmed CL and CD times its (lift, drag) scale. The diagnostics count the plans flagged out of reach (predicted miss above
guidance.reach_tolerance_m) and list their start times, and count the best-reach plans.
"""
import math
import threading

import numpy as np

from wires_guidance.command_filter import CommandFilter
from wires_guidance.configure import guidance_config, point_mass_model
from wires_guidance.planner import Planner
from wires_guidance.polar_estimate import PolarEstimator
from wires_guidance.point_mass import GlideState
from wires_guidance.wind_estimate import WindEstimator
from wires_msgs.timebase import seconds_to_ns, step_ns
from wires_plant.frames import quat_to_euler, roll_for_velocity_bank

# air-data value indices (contract AIR_DATA_NAMES)
AIRSPEED, ALPHA, BETA, DYNAMIC_PRESSURE, ALTITUDE, FLIGHT_PATH = 0, 1, 2, 4, 6, 7


def reads_accel(scenario) -> bool:
    """The guidance of `scenario` reads the accel topic: law ga with the polar estimate."""
    g = scenario.guidance
    return g.law == "ga" and g.polar_estimate.enabled


class GuidanceLoop:
    """Planner, current plan and command filter of a scenario's `guidance` section."""

    def __init__(self, scenario):
        g = scenario.guidance
        self.law = g.law
        self.dt = step_ns(scenario.simulation.loop_rate_hz) * 1e-9
        self.config = guidance_config(scenario)
        self.schedule = self.config.alpha_schedule
        self.hold_bank = math.radians(g.hold_bank_deg)
        self.planner = None
        self.estimator = self.polar_estimator = None
        if g.law == "ga":
            self.planner = Planner(self.config, model=point_mass_model(scenario))
            if self.config.wind_estimation:
                self.estimator = WindEstimator(self.planner.model.steady_wind_ned,
                                               self.config.wind_time_constant_s)
            if self.config.polar_estimation:
                self.polar_estimator = PolarEstimator(
                    self.planner.model, self.config.polar_time_constant_s,
                    self.config.polar_min_dynamic_pressure_pa,
                    reference=self.config.polar_reference, restart=self.config.polar_restart,
                    warm_up_s=self.config.polar_warm_up_s)
        rate = g.bank_rate_limit_dps
        self.filter = CommandFilter(self.config.filter_time_constant_s, rate_limit=None if rate is None
                                    else (math.inf, math.radians(rate)))
        self.plan = None
        self.replans = 0
        self.out_of_reach_s = []            # start times of the plans flagged out of reach
        self.best_reach_plans = self.node_fallback_plans = 0
        self.range_alpha_from_s = None      # the first plan flown at the range alpha
        self.replan_error = ""
        self._lock = threading.Lock()

    @property
    def wind_bias_ned(self):
        """The estimated wind bias NED [m/s] (None without the estimator)."""
        return None if self.estimator is None else self.estimator.bias_ned

    @property
    def reads_accel(self) -> bool:
        """The loop reads the accel topic (the polar estimate's specific force: reads_accel)."""
        return self.polar_estimator is not None

    @property
    def polar_scale(self):
        """The (lift, drag) scale of the polar the plans fly: the estimate, before its first
        sample and during its first warm-up guidance.polar_estimate.prior (None without the
        estimator)."""
        if self.polar_estimator is None:
            return None
        scale = self.polar_estimator.scale
        return self.config.polar_prior if scale is None else scale

    def replan_due(self, stamp_ns: int) -> bool:
        return self.planner is not None and self.planner.due(stamp_ns * 1e-9, self.wind_bias_ned,
                                                             self.polar_scale)

    @staticmethod
    def glide_state(odometry, navsat, wind_ned) -> GlideState:
        """The planner's initial condition: map_ned position, navsat height, air-relative
        velocity (odometry ground velocity minus the wind), roll as the bank."""
        return GlideState.from_odometry(odometry.position_ned, navsat.height_m,
                                        odometry.quaternion_wxyz, odometry.velocity_body, wind_ned)

    def replan(self, stamp_ns: int, state: GlideState):
        """A new plan from `state` at `stamp_ns` (the current one from then on), or None when
        the planner refuses (the previous plan is kept, `replan_error` says why)."""
        t = stamp_ns * 1e-9
        try:
            plan = self.planner.replan(state, t, self.wind_bias_ned, self.polar_scale)
        except ValueError as error:                        # keep flying the previous plan
            self.replan_error = str(error)
            return None
        with self._lock:
            self.plan = plan
            self.replans += 1
            if not plan.reachable:
                self.out_of_reach_s.append(t)
            self.best_reach_plans += plan.best_reach
            self.node_fallback_plans += plan.node_fallback
            if self.range_alpha_from_s is None and plan.alpha_schedule == self.config.range_schedule:
                self.range_alpha_from_s = t
        return plan

    def _estimate_wind(self, stamp_ns, odometry, air):
        """Feed the wind estimator this step's odometry and air data (a rejected sample keeps
        the estimate)."""
        try:
            self.estimator.update(stamp_ns * 1e-9, odometry.quaternion_wxyz, odometry.velocity_body,
                                  air[AIRSPEED], air[ALPHA], air[BETA], air[ALTITUDE])
        except ValueError:
            pass

    def _estimate_polar(self, stamp_ns, accel, air):
        """Feed the polar estimator this step's specific force and air data, against the alpha
        commanded (the filter's output; none before the first command) (a rejected sample keeps
        the estimate)."""
        if self.filter.state is None:
            return
        try:
            self.polar_estimator.update(stamp_ns * 1e-9, accel.specific_force_body, air[AIRSPEED],
                                        air[ALPHA], air[BETA], air[ALTITUDE],
                                        air[DYNAMIC_PRESSURE], self.filter.state[0])
        except ValueError:
            pass

    @staticmethod
    def plan_path(plan) -> tuple:
        """(pose stamps [ns], map_ned positions (N, 3)) of a plan's predicted glide."""
        times_s, positions = plan.predicted_path
        return np.array([seconds_to_ns(x) for x in times_s]), positions

    def command(self, stamp_ns: int, odometry, air, accel=None) -> tuple:
        """The filtered attitude command (alpha, beta, roll) [rad] of step `stamp_ns`: the
        filter's output y_k, which then holds this step's command u_k (ZOH). `accel` (an
        AccelData) is read when `reads_accel`."""
        if self.estimator is not None:
            self._estimate_wind(stamp_ns, odometry, air)
        if self.polar_estimator is not None and accel is not None:
            self._estimate_polar(stamp_ns, accel, air)
        altitude, flight_path = air[ALTITUDE], air[FLIGHT_PATH]
        with self._lock:
            plan = self.plan
        if plan is not None:
            alpha, bank = plan.command(stamp_ns * 1e-9, altitude)
        else:
            alpha, bank = float(self.schedule.alpha(altitude)), self.hold_bank
        if self.filter.state is None:                      # engage at the measured attitude
            roll = quat_to_euler(odometry.quaternion_wxyz)[0]
            self.filter.reset([air[ALPHA], roll])
        alpha_f, bank_f = self.filter.state.tolist()       # y_k; the filter then holds u_k
        self.filter.update([alpha, bank], self.dt)
        # the plan banks the velocity (mu of C-1); the controller tracks the Euler roll (5.2-1)
        return alpha_f, 0.0, roll_for_velocity_bank(alpha_f, 0.0, flight_path, bank_f)

    def diagnostic_values(self) -> dict:
        with self._lock:
            plan, replans = self.plan, self.replans
            out_of_reach, best_reach = list(self.out_of_reach_s), self.best_reach_plans
            node_fallback, range_alpha_from = self.node_fallback_plans, self.range_alpha_from_s
        values = {"law": self.law, "replans": replans,
                  "target_north_m": self.config.target_north_m,
                  "target_east_m": self.config.target_east_m,
                  "out_of_reach_plans": len(out_of_reach),
                  "out_of_reach_times_s": ",".join(f"{t:.2f}" for t in out_of_reach),
                  "best_reach_plans": best_reach, "node_fallback_plans": node_fallback}
        if range_alpha_from is not None:
            values["range_alpha_from_s"] = range_alpha_from
        if self.estimator is not None:
            values["wind_bias_ned_mps"] = ",".join(f"{v:.3f}" for v in self.estimator.bias_ned)
        if self.polar_scale is not None:
            values["polar_scale_lift"], values["polar_scale_drag"] = self.polar_scale
        if self.planner is not None:
            values["kernel_warm_up_s"] = self.planner.warm_up_s
        if self.replan_error:
            values["replan_error"] = self.replan_error
        if plan is not None:
            values.update({
                "plan_start_s": plan.start_time_s, "fitness": plan.fitness,
                "fitness.range_m": plan.terms["range"], "fitness.distance": plan.terms["distance"],
                "fitness.azimuth": plan.terms["azimuth"],
                "predicted_miss_m": plan.predicted_miss_m,
                "predicted_heading_error_deg": math.degrees(plan.heading_error_rad),
                "predicted_landing_time_s": plan.landing_time_s, "plan_status": plan.status,
                "plan_message": plan.message, "replan_wall_time_s": plan.compute_time_s,
                "plan_reserve_m": plan.reserve_m})
        return values
