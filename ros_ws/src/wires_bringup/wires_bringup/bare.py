"""The bare closed loop: the node graph's core objects stepped by direct calls, without ROS.

    result = run_bare(scenario, out_dir=None, bag=False)   # RunResult with .recording
    summary = fly(scenario, run_dir, engine="bare")          # wires_bringup.fly: summary.json

The plant, guidance, controller and actuators cores (wires_plant.plant_loop,
wires_guidance.guidance_loop, wires_control.controller_loop / actuators_loop) are the objects the
nodes step; here one loop calls them in the lockstep protocol's order (docs/DESIGN.md section 4):
the plant's outputs of step k, the guidance's command (re-planning first when a re-plan is due),
the controller's surface command, the actuators' surface state, the plant's step to k+1. Every
value crosses the wire as its wire floats (wires_msgs.contract.wire: what the encoder packs;
the plant's from PlantLoop.output_wire) and reaches the topic's subscribers through
wires_msgs.contract.from_wire (its wire_receiver: the decoders' own checks and conversions),
so the flight is the graph's bit for bit (tests/test_bare.py); a topic nobody subscribes to
(the clock; accel unless the controller's law reads it) is recorded only, as in the graph. A
value the graph's subscriber would reject, or a core that raises, ends the run with an error
naming it (the graph would stop at the input timeout).

What the recorder would have received is kept as the run goes: a Recording
(wires_msgs.recording, the series `summarize` reads, from the wire floats of each message) and
the messages themselves, unencoded, from which `bag=True` writes the run's bag after the flight
(`out_dir/bag`: the recorder's MCAP writer, the same CDR bytes on every data topic; the
diagnostics hold the cores' values, without the nodes' input counters). Nothing here imports
rclpy.
"""
from __future__ import annotations

import array
import functools
import time
from pathlib import Path

from wires_bringup.run_result import RunResult
from wires_control.actuators_loop import ActuatorsLoop
from wires_control.controller_loop import ControllerLoop
from wires_guidance.guidance_loop import GuidanceLoop
from wires_msgs.contract import (TOPICS, ContractError, NamedValues, PlanData, deliver,
                                 encode_diagnostics, encode_plan, encode_wire, format_value,
                                 named_wire, wire, wire_receiver)
from wires_msgs.recorder import scenario_bag
from wires_msgs.recording import RecordingBuilder
from wires_msgs.scenario import Scenario, load_scenario
from wires_msgs.timebase import seconds_to_ns
from wires_plant.plant_loop import OUTPUT_KEYS, PlantLoop

MODE = "bare"
# diagnostics topic key and node name of each core (as the graph's nodes publish them)
NODES = {"plant": ("diagnostics_plant", "plant"), "guidance": ("diagnostics_guidance", "guidance"),
         "controller": ("diagnostics_control", "controller"),
         "actuators": ("diagnostics_actuators", "actuators")}


class _Recorder:
    """What the graph's recorder gets: a RecordingBuilder, and the order of the messages sent,
    from which `write_bag` writes the bag after the flight (for a run whose bag is wanted): a
    byte per per-step message (its topic; the wire floats are the builder's samples, read back
    in order) and, for a plan or a diagnostics message, its encoder call."""

    OTHER = 255                                    # the code of a plan or diagnostics message

    def __init__(self, scenario):
        self.scenario = scenario
        self.builder = RecordingBuilder()
        self.order = array.array("B")              # per message: its topic's code, or OTHER
        self.codes, self.others = {}, []           # topic key -> code; OTHER's (name, stamp, call)

    def send(self, key: str, stamp_ns: int, floats):
        """A per-step message of topic `key` by its wire floats (wires_msgs.contract.wire)."""
        self.builder.sample(key, stamp_ns, floats)
        code = self.codes.get(key)
        if code is None:
            code = self.codes[key] = len(self.codes)
        self.order.append(code)

    def _other(self, name: str, stamp_ns: int, encode):
        self.order.append(self.OTHER)
        self.others.append((name, stamp_ns, encode))

    def plan(self, data: PlanData):
        name = TOPICS["plan"].name
        self.builder.count(name)
        self.builder.plan(data.stamp_ns, data.times_ns, data.positions_ned)
        self._other(name, data.stamp_ns, functools.partial(encode_plan, data))

    def diagnostics(self, node: str, stamp_ns: int, values: dict, message: str = "ok"):
        key, node_name = NODES[node]
        name = TOPICS[key].name
        self.builder.count(name)
        text = {k: format_value(v) for k, v in values.items()}
        self.builder.diagnostic(key.removeprefix("diagnostics_"), stamp_ns,
                                {**text, "message": message, "level": 0})
        self._other(name, stamp_ns, functools.partial(
            encode_diagnostics, stamp_ns, node_name, "ok", message, dict(values)))

    def write_bag(self, bag_dir):
        """Write the run's bag into `bag_dir` (the recorder's MCAP writer)."""
        self.write_to(scenario_bag(bag_dir, self.scenario))

    def write_to(self, writer):
        """Write every message sent, in the order sent, into a BagWriter and close it."""
        with writer:
            writer.write_many(self._encoded())

    def _encoded(self) -> list:
        """(topic, CDR bytes, stamp_ns) of every message sent, in the order sent; a per-step
        message encoded from the floats its sample kept (float64, exact)."""
        keys = sorted(self.codes, key=self.codes.get)
        topics = [(key, TOPICS[key].name, *self.builder.samples[key]) for key in keys]
        taken, others = [0] * len(keys), iter(self.others)
        messages = []
        for code in self.order:
            if code == self.OTHER:
                name, stamp_ns, encode = next(others)
                messages.append((name, encode(), stamp_ns))
                continue
            key, name, stamps, floats, count = topics[code]
            i = taken[code]
            taken[code] = i + 1
            stamp_ns = stamps[i]
            messages.append((name, encode_wire(key, stamp_ns, floats[i * count:(i + 1) * count]),
                             stamp_ns))
        return messages


class _Stop(Exception):
    """The run ends with an error (a rejected value or a failing core)."""


def _wire(key: str, value) -> tuple:
    """(stamp_ns, wire floats) of a value sent on `key`; a value that does not fit its
    topic's layout (the cores never send one) ends the run, with the decoder's reason when it
    would be rejected."""
    values = wire(key, value)
    if values is None:
        try:
            deliver(key, value)
        except ContractError as error:
            raise _Stop(f"error: {key} rejected: {error}") from None
        raise _Stop(f"error: {key}: {value!r} does not fit the message layout")
    return values


# the decoding of every per-step topic of the loop (the plant's outputs, the three answers)
_RECEIVERS = {key: wire_receiver(key) for key in (*OUTPUT_KEYS, "attitude_command",
                                                  "surface_command", "surface_state")}


def _deliver(key: str, values: tuple):
    """What the topic's subscribers decode of a message's (stamp_ns, wire floats)."""
    try:
        return _RECEIVERS[key](*values)
    except ContractError as error:
        raise _Stop(f"error: {key} rejected: {error}") from None


def _send(recorder: _Recorder, key: str, stamp_ns: int, position, velocity=()):
    """Send a core's named values (NamedValues' fields) on `key`: recorded, and delivered to
    the topic's subscribers."""
    floats = named_wire(key, position, velocity)
    values = ((stamp_ns, floats) if floats is not None
              else _wire(key, NamedValues(stamp_ns, position, velocity)))
    recorder.send(key, *values)
    return _deliver(key, values)


def run_bare(scenario=None, out_dir=None, progress=None, until=None, bag=False) -> RunResult:
    """Fly the full graph's loop on a scenario (a Scenario, a path, or None for the default).

    progress(time_s, altitude_m, values) is called once per simulation.diagnostics_period_s
    (values: the plant's diagnostics); `until` is a stop time [s] or a predicate
    until(time_s, values), as run_graph's. bag=True writes out_dir/bag after the flight;
    without it the RunResult's `write_bag(bag_dir)` writes the same bag when called.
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
    recorder = _Recorder(scenario)
    writer = scenario_bag(bag_dir, scenario) if bag else None   # checked before the flight
    period_ns = seconds_to_ns(scenario.simulation.diagnostics_period_s)
    next_diagnostics_ns = 0
    # the plant's outputs that a node subscribes to (accel: the controller with laws sas and
    # indi, the guidance with its polar estimate; nobody reads the clock): the others are
    # recorded, not decoded
    subscribed = {"odometry", "air_data", "navsat", "wind"} | (
        {"accel"} if controller.reads_accel or guidance.reads_accel else set())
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
                values = plant.output_wire(key)
                recorder.send(key, *values)
                if key in subscribed:
                    held[key] = _deliver(key, values)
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
                command = guidance.command(stamp, odometry, air, held.get("accel"))
            except Exception as error:
                raise _Stop(f"error: guidance: {error!r}") from None
            command = _send(recorder, "attitude_command", stamp, command)
            try:
                surfaces = controller.compute(stamp, odometry, air, held.get("accel"),
                                              command.position, False)
            except Exception as error:
                raise _Stop(f"error: controller: {error!r}") from None
            surfaces = _send(recorder, "surface_command", stamp, surfaces)
            try:
                servo = actuators.answer(stamp, surfaces.position)
            except Exception as error:
                raise _Stop(f"error: actuators: {error!r}") from None
            state = _send(recorder, "surface_state", stamp, servo.position, servo.rate)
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
    except Exception as failure:    # a failure of the loop itself: the bag of what it sent
        if writer is not None:
            try:
                recorder.write_to(writer)
            except Exception as error:
                failure.add_note(f"the bag of what was sent could not be written: {error!r}")
        raise
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    final = plant.diagnostic_values()
    final.update({"finished": True, "terminated_reason": reason})
    recorder.diagnostics("plant", plant.stamp_ns, final, f"finished: {reason}")
    if writer is not None:
        recorder.write_to(writer)
    diagnostics = {name: core.diagnostic_values() for name, core in cores.items()}
    diagnostics["plant"] = final
    recording = recorder.builder.build()
    return RunResult(final_time_s=plant.stamp_ns * 1e-9, terminated_reason=reason,
                     message_counts=dict(recording.counts), wall_time_s=wall, steps=plant.k,
                     domain_id=None, mode=MODE, diagnostics=diagnostics,
                     bag_dir=str(bag_dir) if bag_dir else "", recording=recording,
                     cpu_time_s=cpu, write_bag=None if bag_dir else recorder.write_bag)
