"""Where the one-process graph's time per step goes (`./scripts/bench fly --breakdown`).

One flight through the bare loop and one through the graph in one process, each with wall
clocks (time.perf_counter_ns) around the cores' entry points (CORE_CALLS, the calls both make);
in the bare loop also around its recording (the in-memory Recording it builds as it goes), in
the graph around every subscription callback (WiresNode.add_input) and the plant's poll timer,
every contract publisher's send (the per-step messages' DDS publishes; diagnostics and plans)
and the recorder's batch writes into the bag. The graph's clocks run from the plant's start to
the last step's answers (the drain), the window of its wall_time_s. Per step [us]:

- rclpy_us: the executor outside every callback (and outside the recorder's writes), plus the
  publishes;
- cores_us: the cores inside the graph (bare_cores_us: in the bare loop, the same calls);
- shell_us: our per-message code, what the callbacks take besides the cores and publishes;
- recorder_us: the recorder's writes of the flight's messages into the bag, during the flight
  and at its close (recorder_window_us: those during the flight, in the wall time);
- bare_recording_us, bare_shell_us: the bare loop's recording, and its own code besides that
  and the cores (its wire floats, the decoders' value checks and conversions).

glue_ratio_shell_free = (rclpy_us + recorder_window_us + cores_us - bare_cores_us -
bare_recording_us) / floor_us is the glue_ratio of a graph whose shell cost what the bare
loop's own conversions cost (shell_us = bare_shell_us): an estimate of the best a shell could
do, with rclpy's and the cores' figures as they are beside today's shell. The cores run slower
beside DDS than alone (cores_us > bare_cores_us: the caches, branch predictors and the two
cores shared with rclpy's and Fast DDS's threads); the GA's re-plans are a large and variable
part of them. The clocks
add about 0.1-1 us per call; the instrumented flights are the same bit for bit.
"""
from __future__ import annotations

import contextlib
import tempfile
import time

from wires_bringup import bare as bare_module, graph as graph_module
from wires_bringup.bench import glue_ratio
from wires_control.actuators_loop import ActuatorsLoop
from wires_control.controller_loop import ControllerLoop
from wires_guidance.guidance_loop import GuidanceLoop
from wires_msgs.node_base import WiresNode
from wires_msgs.recorder_node import RecorderNode
from wires_msgs.scenario import ScenarioError
from wires_plant.plant_loop import PlantLoop
from wires_plant.plant_node import PlantNode

# the core calls of both loops (wires_bringup.bare and the nodes): (class, method)
CORE_CALLS = ((PlantLoop, "step"), (PlantLoop, "output_wire"), (GuidanceLoop, "replan"),
              (GuidanceLoop, "command"), (ControllerLoop, "prepare"),
              (ControllerLoop, "compute"), (ActuatorsLoop, "answer"))
# what the bare loop records as it goes (its _Recorder's entries)
BARE_RECORDING = ("send", "plan", "diagnostics")
PARTS = ("callbacks", "sends", "cores", "recording", "recorder", "recorder_after")


class Clocks:
    """Nanoseconds spent in each part while `active` (a call that starts while it is not runs
    untimed); a core call inside another (compute's prepare) counts once, in the outer one."""

    def __init__(self, clock=time.perf_counter_ns, active=True):
        self.ns = dict.fromkeys(PARTS, 0)
        self.clock = clock
        self.active = active
        self._core_depth = 0

    def timed(self, part: str, function, otherwise=None):
        """`function` with its time added to `part` (while inactive: to `otherwise`, if any)."""
        clock, spent = self.clock, self.ns

        def call(*args, **kwargs):
            into = part if self.active else otherwise
            if into is None:
                return function(*args, **kwargs)
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                spent[into] += clock() - start
        return call

    def timed_core(self, function):
        """`function` with its time added to the cores' unless a core call is running."""
        clock, spent = self.clock, self.ns

        def call(*args, **kwargs):
            if not self.active:
                return function(*args, **kwargs)
            self._core_depth += 1
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                self._core_depth -= 1
                if not self._core_depth:
                    spent["cores"] += clock() - start
        return call


@contextlib.contextmanager
def patched(patches):
    """Set (owner, name, value) attributes (of classes or modules) for the block, then restore
    them."""
    saved = [(owner, name, vars(owner)[name]) for owner, name, _ in patches]
    try:
        for owner, name, value in patches:
            setattr(owner, name, value)
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)


def _core_patches(clocks: Clocks) -> list:
    return [(owner, name, clocks.timed_core(vars(owner)[name])) for owner, name in CORE_CALLS]


def bare_patches(clocks: Clocks) -> list:
    """The clocks of a bare flight: its cores and its recording."""
    recorder = bare_module._Recorder
    return _core_patches(clocks) + [
        (recorder, name, clocks.timed("recording", vars(recorder)[name]))
        for name in BARE_RECORDING]


def graph_patches(clocks: Clocks) -> list:
    """The clocks of an in-process graph flight (`clocks` made inactive): they open at the
    plant's start and close at the end of the harness's drain (the run's wall_time_s)."""
    add_input, publisher = WiresNode.add_input, WiresNode.publisher
    start, drain = PlantNode.start, graph_module._drain

    def timed_input(node, topic, receive):
        return add_input(node, topic, clocks.timed("callbacks", receive))

    def timed_publisher(node, key):
        created = key not in node._contract_publishers
        result = publisher(node, key)
        if created:
            entry = node._contract_publishers[key]
            node._contract_publishers[key] = (*entry[:2], clocks.timed("sends", entry[2]))
        return result

    def opening_start(node):
        clocks.active = True
        return start(node)

    def closing_drain(*args):
        try:
            return drain(*args)
        finally:
            clocks.active = False

    return _core_patches(clocks) + [
        (WiresNode, "add_input", timed_input), (WiresNode, "publisher", timed_publisher),
        (PlantNode, "start", opening_start), (graph_module, "_drain", closing_drain),
        # the plant's poll timer: a callback too (its retransmits publish)
        (PlantNode, "_poll", clocks.timed("callbacks", vars(PlantNode)["_poll"])),
        (RecorderNode, "write_tapped",
         clocks.timed("recorder", RecorderNode.write_tapped, otherwise="recorder_after"))]


def check_scenario(scenario):
    """Raise ScenarioError unless the scenario flies in lockstep (breakdown's docstring)."""
    if scenario.simulation.mode != "lockstep":
        raise ScenarioError(f"simulation.mode: {scenario.simulation.mode!r}: the breakdown "
                            "needs lockstep (in real time the re-plans run in a thread of "
                            "their own)")


def timed_flights(scenario, out_dir) -> tuple:
    """(bare RunResult, its Clocks, graph RunResult, its Clocks): the bare loop and the graph in
    one process (its recorder writing out_dir/bag, as bench fly's graph), with the clocks."""
    bare_clocks = Clocks()
    with patched(bare_patches(bare_clocks)):
        bare = bare_module.run_bare(scenario)
    clocks = Clocks(active=False)
    with patched(graph_patches(clocks)):
        graph = graph_module.run_graph(scenario, nodes=graph_module.NODE_NAMES,
                                       processes=False, out_dir=out_dir)
    return bare, bare_clocks, graph, clocks


def breakdown(scenario, floor_us: float) -> dict:
    """The per-step parts [us] of one bare and one one-process graph flight of `scenario`
    (module docstring), and glue ratios against `floor_us` (rclpy's floor, one process).
    Lockstep only: in real time the guidance re-plans in a thread of its own, which the clocks
    (one count of nested core calls) cannot tell apart."""
    check_scenario(scenario)
    with tempfile.TemporaryDirectory(prefix="wires_bench_") as out:
        bare, bare_clocks, graph, clocks = timed_flights(scenario, out)
    if (graph.steps, graph.terminated_reason) != (bare.steps, bare.terminated_reason):
        raise RuntimeError(f"breakdown: the graph's flight ({graph.steps} steps, "
                           f"{graph.terminated_reason}) is not the bare loop's ({bare.steps}, "
                           f"{bare.terminated_reason})")
    per_step = 1e-3 / graph.steps                  # ns in all -> us per step (as many steps)
    part = {name: ns * per_step for name, ns in clocks.ns.items()}
    bare_part = {name: ns * per_step for name, ns in bare_clocks.ns.items()}
    graph_us, bare_us = graph.wall_time_s * 1e6 / graph.steps, bare.wall_time_s * 1e6 / bare.steps
    result = {
        "graph_us": graph_us,
        "rclpy_us": graph_us - part["callbacks"] - part["recorder"] + part["sends"],
        "cores_us": part["cores"],
        "shell_us": part["callbacks"] - part["sends"] - part["cores"],
        "recorder_us": part["recorder"] + part["recorder_after"],
        "recorder_window_us": part["recorder"],
        "bare_us": bare_us,
        "bare_cores_us": bare_part["cores"],
        "bare_recording_us": bare_part["recording"],
        "bare_shell_us": bare_us - bare_part["cores"] - bare_part["recording"],
        "floor_us": floor_us,
    }
    result["glue_ratio"] = glue_ratio(graph_us, bare_us, floor_us)
    # the graph with shell_us = bare_shell_us
    result["glue_ratio_shell_free"] = glue_ratio(
        graph_us - result["shell_us"] + result["bare_shell_us"], bare_us, floor_us)
    return result
