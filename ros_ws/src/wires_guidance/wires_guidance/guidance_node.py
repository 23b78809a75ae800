"""Guidance node: the ROS shell of wires_guidance.guidance_loop.GuidanceLoop (odometry, navsat,
air data, wind and, for the polar estimate, accel -> attitude command through the GA planner and the command filter); publishes
the plan as nav_msgs/Path and diagnostics (fitness terms, predicted miss, replan wall time).

Lockstep (docs/DESIGN.md section 4): answers the inputs stamped t_k (navsat and wind: their
latest sample at or before t_k, they come at a lower rate) with the command stamped t_k; at a
replan time it first re-plans, synchronously, so the loop waits for the plan (a replan time
off the sample grid starts from samples at most one sample period old). Real
time: answers every odometry at once with the current plan while re-plans run in a worker
thread, so the command stream never blocks. Before the first plan (real time) and with law
`hold` the command is the alpha schedule with guidance.hold_bank_deg.
"""
import threading

from wires_guidance.guidance_loop import GuidanceLoop
from wires_msgs.contract import DECODERS, PlanData, encode_named_values, encode_plan
from wires_msgs.node_base import WiresNode, run_standalone
from wires_msgs.scenario import sample_steps

INPUTS = ("odometry", "navsat", "air_data", "wind")


def _holds(held_ns, stamp_ns, period_ns) -> bool:
    """An input stamped held_ns serves the step stamped stamp_ns: the same stamp, or (a topic
    sampled every period_ns) the latest sample at or before it, or a newer one."""
    if period_ns is None:
        return held_ns == stamp_ns
    return held_ns is not None and held_ns >= stamp_ns // period_ns * period_ns


class GuidanceNode(WiresNode):
    NODE_NAME = "guidance"
    DIAGNOSTICS_KEY = "diagnostics_guidance"

    def __init__(self, scenario=None, context=None, **kwargs):
        super().__init__(scenario, context, **kwargs)
        self.loop = GuidanceLoop(self.scenario)
        self._worker = None
        self._sample_every = sample_steps(self.scenario)
        self.publisher("attitude_command")
        self.publisher("plan")
        stale_after_s = self.scenario.simulation.stale_after_s
        # accel only for the polar estimate (GuidanceLoop.reads_accel)
        self.input_keys = INPUTS + (("accel",) if self.loop.reads_accel else ())
        for key in self.input_keys:         # a sampled input is stale after two missed samples
            stale_s = max(stale_after_s, 2.0 * self._sample_every.get(key, 0) * self.dt)
            self.subscribe(key, DECODERS[key], self._on_input, stale_after_s=stale_s,
                           on_duplicate=self.resend_answer)
        # (input, its sample period [ns], or None: every step)
        self._sample_periods = tuple(
            (self.inputs[key], self._sample_every[key] * self.step_ns
             if key in self._sample_every else None) for key in self.input_keys)

    def waiting_for(self, stamp_ns) -> list:
        """Inputs not yet held for the step stamped stamp_ns: the sample of that stamp (sampled
        topics: the latest sample at or before it, or a newer one)."""
        return [state.key for state, period in self._sample_periods
                if not _holds(state.stamp_ns, stamp_ns, period)]

    def _holds_step(self, stamp_ns) -> bool:
        """waiting_for(stamp_ns) is empty (without a call per input: the loop's path)."""
        for state, period in self._sample_periods:
            held = state.stamp_ns
            if period is None:
                if held != stamp_ns:
                    return False
            elif held is None or held < stamp_ns // period * period:
                return False
        return True

    # ------------------------------------------------------------ inputs

    def _on_input(self, value):
        odometry = self.inputs["odometry"]
        now = odometry.stamp_ns
        if now is None or (self.answered_ns is not None and now <= self.answered_ns):
            return
        if self.lockstep:
            if not self._holds_step(now):
                return
        elif value is not odometry.value or any(self.inputs[k].value is None for k in self.input_keys):
            return
        self._answer(now)

    def glide_state(self):
        """The planner's initial condition from the held odometry, navsat and wind."""
        return self.loop.glide_state(self.inputs["odometry"].value, self.inputs["navsat"].value,
                                     self.inputs["wind"].value[1])

    # ------------------------------------------------------------ planning

    def _replan(self, stamp_ns, state):
        plan = self.loop.replan(stamp_ns, state)
        if plan is not None:
            self.publish("plan", encode_plan(PlanData(stamp_ns, *self.loop.plan_path(plan))))

    def _plan_if_due(self, stamp_ns):
        if not self.loop.replan_due(stamp_ns):
            return
        state = self.glide_state()
        if self.lockstep:
            self._replan(stamp_ns, state)
        elif self._worker is None or not self._worker.is_alive():
            self._worker = threading.Thread(target=self._replan, args=(stamp_ns, state),
                                            daemon=True)
            self._worker.start()

    # ------------------------------------------------------------ command

    def _answer(self, stamp_ns):
        self._plan_if_due(stamp_ns)
        accel = self.inputs.get("accel")
        command = self.loop.command(stamp_ns, self.inputs["odometry"].value,
                                    self.inputs["air_data"].value.position,
                                    None if accel is None else accel.value)
        msg = encode_named_values("attitude_command", stamp_ns, command)
        self.answer("attitude_command", stamp_ns, msg)
        self.advance(stamp_ns)

    def diagnostic_values(self) -> dict:
        return self.loop.diagnostic_values()


def main(args=None):
    return run_standalone(GuidanceNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
