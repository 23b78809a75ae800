"""The bare closed loop: the node graph's core objects stepped by direct calls, without ROS.

    result = run_bare(scenario, out_dir=None, bag=False)   # RunResult with .recording
    summary = fly(scenario, run_dir, engine="bare")          # wires_bringup.fly: summary.json

The plant, guidance, controller and actuators cores (wires_plant.plant_loop,
wires_guidance.guidance_loop, wires_control.controller_loop / actuators_loop) are the objects the
nodes step; here one loop calls them in the lockstep protocol's order (docs/DESIGN.md section 4):
the plant's outputs of step k, the guidance's command (re-planning first when a re-plan is due),
the controller's surface command, the actuators' surface state, the plant's step to k+1. Every
value crosses the wire through wires_msgs.contract.deliver (the decoders' checks and conversions
without the bytes), so the flight is the graph's bit for bit (tests/test_bare.py). A value the
graph's subscriber would reject, or a core that raises, ends the run with an error naming it
(the graph would stop at the input timeout).

What the recorder would have received is kept as the run goes: a Recording
(wires_msgs.recording, the series `summarize` reads) and, with `bag=True`, the run's bag
(`out_dir/bag`: the recorder's MCAP writer, the same CDR bytes on every data topic; the
diagnostics hold the cores' values, without the nodes' input counters). Nothing here imports
rclpy.
"""
from __future__ import annotations

import time
from pathlib import Path

from wires_bringup.run_result import RunResult
from wires_control.actuators_loop import ActuatorsLoop
from wires_control.controller_loop import ControllerLoop
from wires_guidance.guidance_loop import GuidanceLoop
from wires_msgs.contract import (TOPICS, ContractError, NamedValues, PlanData, deliver, encode,
                                 encode_diagnostics, encode_plan, format_value)
from wires_msgs.recording import RecordingBuilder, value_columns
from wires_msgs.scenario import Scenario, load_scenario
from wires_msgs.timebase import seconds_to_ns
from wires_plant.plant_loop import PlantLoop

MODE = "bare"
# diagnostics topic key and node name of each core (as the graph's nodes publish them)
NODES = {"plant": ("diagnostics_plant", "plant"), "guidance": ("diagnostics_guidance", "guidance"),
         "controller": ("diagnostics_control", "controller"),
         "actuators": ("diagnostics_actuators", "actuators")}


class _Recorder:
    """What the graph's recorder gets: a RecordingBuilder and, given a bag folder, the bag."""

    def __init__(self, scenario, bag_dir):
        self.builder = RecordingBuilder()
        self.bag = None
        if bag_dir is not None:
            from wires_msgs.recorder import scenario_bag
            self.bag = scenario_bag(bag_dir, scenario)

    def send(self, key: str, value):
        """A per-step message of topic `key` (its contract value), stamped by the value."""
        name = TOPICS[key].name
        stamp = value if key == "clock" else (value[0] if key == "wind" else value.stamp_ns)
        self.builder.count(name)
        self.builder.message(key, stamp, value_columns(key, value))
        if self.bag is not None:
            self.bag.write(name, encode(key, value), stamp)

    def plan(self, data: PlanData):
        name = TOPICS["plan"].name
        self.builder.count(name)
        self.builder.plan(data.stamp_ns, data.times_ns, data.positions_ned)
        if self.bag is not None:
            self.bag.write(name, encode_plan(data), data.stamp_ns)

    def diagnostics(self, node: str, stamp_ns: int, values: dict, message: str = "ok"):
        key, node_name = NODES[node]
        name = TOPICS[key].name
        self.builder.count(name)
        text = {k: format_value(v) for k, v in values.items()}
        self.builder.diagnostic(key.removeprefix("diagnostics_"), stamp_ns,
                                {**text, "message": message, "level": 0})
        if self.bag is not None:
            self.bag.write(name, encode_diagnostics(stamp_ns, node_name, "ok", message, values),
                           stamp_ns)

    def close(self):
        if self.bag is not None:
            self.bag.close()


class _Stop(Exception):
    """The run ends with an error (a rejected value or a failing core)."""


def _deliver(key: str, value):
    try:
        return deliver(key, value)
    except ContractError as error:
        raise _Stop(f"error: {key} rejected: {error}") from None


def run_bare(scenario=None, out_dir=None, progress=None, until=None, bag=False) -> RunResult:
    """Fly the full graph's loop on a scenario (a Scenario, a path, or None for the default).

    progress(time_s, altitude_m, values) is called once per simulation.diagnostics_period_s
    (values: the plant's diagnostics); `until` is a stop time [s] or a predicate
    until(time_s, values), as run_graph's. bag=True writes out_dir/bag.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    bag_dir = Path(out_dir) / "bag" if bag else None
    if bag and out_dir is None:
        raise ValueError("bag: a bag needs out_dir")
    plant, guidance = PlantLoop(scenario), GuidanceLoop(scenario)
    controller, actuators = ControllerLoop(scenario), ActuatorsLoop(scenario)
    cores = {"plant": plant, "guidance": guidance, "controller": controller,
             "actuators": actuators}
    if isinstance(until, (int, float)):
        plant.end_ns = min(plant.end_ns, seconds_to_ns(float(until)))
    recorder = _Recorder(scenario, bag_dir)
    period_ns = seconds_to_ns(scenario.simulation.diagnostics_period_s)
    next_diagnostics_ns = 0
    held = {}
    started, cpu = time.perf_counter(), time.process_time()
    try:
        try:
            plant.start()
        except Exception as error:
            raise _Stop(f"error: plant: {error!r}") from None
        while plant.sent:
            stamp = plant.stamp_ns
            for key in plant.due_outputs():
                value = plant.output(key)
                recorder.send(key, value)
                held[key] = _deliver(key, value)
            odometry, air = held["odometry"], held["air_data"].position
            due = stamp >= next_diagnostics_ns and not plant.end_reason
            if due:                     # the plant reports first, before the others answer
                values = plant.diagnostic_values()
                recorder.diagnostics("plant", stamp, values)
                if progress is not None:
                    progress(values["time_s"], values.get("altitude_m", float("nan")), values)
                if callable(until) and until(values["time_s"], values):
                    plant.stop("until")
            try:
                if guidance.replan_due(stamp):
                    state = guidance.glide_state(odometry, held["navsat"], held["wind"][1])
                    plan = guidance.replan(stamp, state)
                    if plan is not None:
                        recorder.plan(PlanData(stamp, *guidance.plan_path(plan)))
                command = NamedValues(stamp, guidance.command(stamp, odometry, air, held["accel"]))
            except Exception as error:
                raise _Stop(f"error: guidance: {error!r}") from None
            recorder.send("attitude_command", command)
            command = _deliver("attitude_command", command)
            try:
                surfaces = NamedValues(stamp, controller.compute(
                    stamp, odometry, air, held["accel"], command.position, False))
            except Exception as error:
                raise _Stop(f"error: controller: {error!r}") from None
            recorder.send("surface_command", surfaces)
            surfaces = _deliver("surface_command", surfaces)
            try:
                servo = actuators.answer(stamp, surfaces.position)
            except Exception as error:
                raise _Stop(f"error: actuators: {error!r}") from None
            state = NamedValues(stamp, servo.position, servo.rate)
            recorder.send("surface_state", state)
            state = _deliver("surface_state", state)
            if due or stamp >= next_diagnostics_ns:
                next_diagnostics_ns = (stamp // period_ns + 1) * period_ns
                for node in ("guidance", "controller", "actuators"):
                    recorder.diagnostics(node, stamp, cores[node].diagnostic_values())
            if plant.end_reason:
                break
            try:
                plant.step((state.position, state.velocity))
            except Exception as error:
                raise _Stop(f"error: plant: {error!r}") from None
        reason = plant.end_reason
    except _Stop as stop:
        reason = str(stop)
        plant.stop(reason)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    final = plant.diagnostic_values()
    final.update({"finished": True, "terminated_reason": reason})
    recorder.diagnostics("plant", plant.stamp_ns, final, f"finished: {reason}")
    recorder.close()
    diagnostics = {name: core.diagnostic_values() for name, core in cores.items()}
    diagnostics["plant"] = final
    recording = recorder.builder.build()
    return RunResult(final_time_s=plant.stamp_ns * 1e-9, terminated_reason=reason,
                     message_counts=dict(recording.counts), wall_time_s=wall, steps=plant.k,
                     domain_id=None, mode=MODE, diagnostics=diagnostics,
                     bag_dir=str(bag_dir) if bag_dir else "", recording=recording,
                     cpu_time_s=cpu)
