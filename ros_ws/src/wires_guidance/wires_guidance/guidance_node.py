"""Guidance node: odometry, navsat, air data and wind -> attitude command (alpha, beta = 0, bank)
through the GA planner (wires_guidance.planner) and the 0.4 s command filter; publishes the plan
as nav_msgs/Path and diagnostics (fitness terms, predicted miss, replan wall time).

Lockstep (docs/DESIGN.md section 4): answers the inputs stamped t_k (navsat and wind: their
latest sample at or before t_k, they come at a lower rate) with the command stamped t_k; at a
replan time it first re-plans, synchronously, so the loop waits for the plan (a replan time
off the sample grid starts from samples at most one sample period old). Real
time: answers every odometry at once with the current plan while re-plans run in a worker
thread, so the command stream never blocks. Before the first plan (real time) and with law
`hold` the command is the alpha schedule with guidance.hold_bank_deg.

guidance.wind_estimate.enabled: every step feeds the odometry and air data to the wind
estimator (wires_guidance.wind_estimate); the re-plans take its bias, start from the measured
air-relative velocity, and come early when the bias moves (Planner.due). The diagnostics count
the plans flagged out of reach (and list their start times) and the best-reach plans.
"""
import functools
import math
import threading

import numpy as np

from wires_guidance.command_filter import CommandFilter
from wires_guidance.configure import guidance_config, point_mass_model
from wires_guidance.planner import Planner
from wires_guidance.point_mass import GlideState
from wires_guidance.wind_estimate import WindEstimator
from wires_msgs.contract import (PlanData, decode_named_values, decode_navsat, decode_odometry,
                                 decode_wind, encode_named_values, encode_plan)
from wires_msgs.node_base import WiresNode, run_standalone
from wires_msgs.scenario import sample_steps
from wires_msgs.timebase import sample_stamp_ns, seconds_to_ns
from wires_plant.frames import quat_to_euler, roll_for_velocity_bank

INPUTS = ("odometry", "navsat", "air_data", "wind")
AIRSPEED, ALPHA, BETA, ALTITUDE, FLIGHT_PATH = 0, 1, 2, 6, 7   # air_data indices (AIR_DATA_NAMES)


class GuidanceNode(WiresNode):
    NODE_NAME = "guidance"
    DIAGNOSTICS_KEY = "diagnostics_guidance"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        g = self.scenario.guidance
        self.config = guidance_config(self.scenario)
        self.schedule = self.config.alpha_schedule
        self.hold_bank = math.radians(g.hold_bank_deg)
        self.planner = None
        self.estimator = None
        if g.law == "ga":
            self.planner = Planner(self.config, model=point_mass_model(self.scenario))
            if self.config.wind_estimation:        # issue 15: the guidance learns the wind
                self.estimator = WindEstimator(self.planner.model.steady_wind_ned,
                                               self.config.wind_time_constant_s)
        self.filter = CommandFilter(self.config.filter_time_constant_s)
        self.plan = None
        self._worker = None
        self._lock = threading.Lock()
        self._replans = 0
        self._out_of_reach_s = []                   # start times of the plans flagged out of reach
        self._best_reach_plans = 0
        self._replan_error = ""
        self._sample_every = sample_steps(self.scenario)
        self.publisher("attitude_command")
        self.publisher("plan")
        decoders = {"odometry": decode_odometry, "navsat": decode_navsat,
                    "air_data": functools.partial(decode_named_values, "air_data"),
                    "wind": decode_wind}
        stale_after_s = self.scenario.simulation.stale_after_s
        for key in INPUTS:                  # a sampled input is stale after two missed samples
            stale_s = max(stale_after_s, 2.0 * self._sample_every.get(key, 0) * self.dt)
            self.subscribe(key, decoders[key], self._on_input, stale_after_s=stale_s,
                           on_duplicate=self.resend_answer)

    def waiting_for(self, stamp_ns) -> list:
        """Inputs not yet held for the step stamped stamp_ns: the sample of that stamp (sampled
        topics: the latest sample at or before it, or a newer one)."""
        missing = []
        for key in INPUTS:
            held = self.inputs[key].stamp_ns
            every = self._sample_every.get(key)
            if every is None:
                ready = held == stamp_ns
            else:
                ready = held is not None and held >= sample_stamp_ns(stamp_ns, self.step_ns, every)
            if not ready:
                missing.append(key)
        return missing

    # ------------------------------------------------------------ inputs

    def _on_input(self, value):
        odometry = self.inputs["odometry"]
        now = odometry.stamp_ns
        if now is None or (self.answered_ns is not None and now <= self.answered_ns):
            return
        if self.lockstep:
            if self.waiting_for(now):
                return
        elif value is not odometry.value or any(self.inputs[k].value is None for k in INPUTS):
            return
        self._answer(now)

    def glide_state(self) -> GlideState:
        """The planner's initial condition from the held odometry, navsat and wind (with the
        wind estimate: the wind measured from odometry and air data)."""
        odometry = self.inputs["odometry"].value
        wind = self.inputs["wind"].value[1] if self.estimator is None else self.estimator.wind_ned
        return GlideState.from_odometry(odometry.position_ned, self.inputs["navsat"].value.height_m,
                                        odometry.quaternion_wxyz, odometry.velocity_body, wind)

    def _estimate_wind(self, stamp_ns):
        """Feed the wind estimator the odometry and air data of this step; the bias (None
        without the estimator)."""
        if self.estimator is None:
            return None
        odometry, air = self.inputs["odometry"].value, self.inputs["air_data"].value.position
        try:
            return self.estimator.update(stamp_ns * 1e-9, odometry.quaternion_wxyz,
                                         odometry.velocity_body, air[AIRSPEED], air[ALPHA],
                                         air[BETA], air[ALTITUDE])
        except ValueError:                                  # keep the last estimate
            return self.estimator.bias_ned

    # ------------------------------------------------------------ planning

    def _replan(self, stamp_ns, state, bias=None):
        t = stamp_ns * 1e-9
        try:
            plan = self.planner.replan(state, t, bias)
        except ValueError as error:                        # keep flying the previous plan
            self._replan_error = str(error)
            return
        with self._lock:
            self.plan = plan
            self._replans += 1
            if not plan.reachable:
                self._out_of_reach_s.append(t)
            self._best_reach_plans += plan.best_reach
        self.publish("plan", encode_plan(PlanData(
            stamp_ns, np.array([seconds_to_ns(x) for x in plan.predicted_path[0]]),
            plan.predicted_path[1])))

    def _plan_if_due(self, stamp_ns):
        t = stamp_ns * 1e-9
        bias = self._estimate_wind(stamp_ns)
        if self.planner is None or not self.planner.due(t, bias):
            return
        state = self.glide_state()
        if self.lockstep:
            self._replan(stamp_ns, state, bias)
        elif self._worker is None or not self._worker.is_alive():
            self._worker = threading.Thread(target=self._replan, args=(stamp_ns, state, bias),
                                            daemon=True)
            self._worker.start()

    # ------------------------------------------------------------ command

    def _answer(self, stamp_ns):
        self._plan_if_due(stamp_ns)
        air = self.inputs["air_data"].value.position
        altitude, flight_path = air[ALTITUDE], air[FLIGHT_PATH]
        with self._lock:
            plan = self.plan
        if plan is not None:
            alpha, bank = plan.command(stamp_ns * 1e-9, altitude)
        else:
            alpha, bank = float(self.schedule.alpha(altitude)), self.hold_bank
        if self.filter.state is None:                      # engage at the measured attitude
            roll = quat_to_euler(self.inputs["odometry"].value.quaternion_wxyz)[0]
            self.filter.reset([self.inputs["air_data"].value.position[1], roll])
        alpha_f, bank_f = self.filter.state                # y_k; the filter then holds u_k
        self.filter.update([alpha, bank], self.dt)
        # the plan banks the velocity (mu of C-1); the controller tracks the Euler roll (5.2-1)
        roll_f = roll_for_velocity_bank(alpha_f, 0.0, flight_path, bank_f)
        msg = encode_named_values("attitude_command", stamp_ns, (alpha_f, 0.0, roll_f))
        self.answer("attitude_command", stamp_ns, msg)
        self.advance(stamp_ns)

    def diagnostic_values(self) -> dict:
        with self._lock:
            plan, replans = self.plan, self._replans
            out_of_reach, best_reach = list(self._out_of_reach_s), self._best_reach_plans
        values = {"law": self.scenario.guidance.law, "replans": replans,
                  "target_north_m": self.config.target_north_m,
                  "target_east_m": self.config.target_east_m,
                  "out_of_reach_plans": len(out_of_reach),
                  "out_of_reach_times_s": ",".join(f"{t:.2f}" for t in out_of_reach),
                  "best_reach_plans": best_reach}
        if self.estimator is not None:
            values["wind_bias_ned_mps"] = ",".join(f"{v:.3f}" for v in self.estimator.bias_ned)
        if self.planner is not None:
            values["kernel_warm_up_s"] = self.planner.warm_up_s
        if self._replan_error:
            values["replan_error"] = self._replan_error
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


def main(args=None):
    return run_standalone(GuidanceNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
