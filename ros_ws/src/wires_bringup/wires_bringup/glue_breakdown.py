"""Where the one-process graph's time per step goes (`./scripts/bench fly --breakdown`).

One flight through the bare loop and one through the graph in one process, each with clocks
around the cores' entry points (CORE_CALLS, the calls both make), and in the graph also around
every subscription callback (WiresNode.add_input), every DDS publish of a per-step message (the
contract publishers' send) and the recorder's timer (its batch writes, once per second). Per step [us]:

- rclpy_us: the executor outside every callback, plus the DDS publishes;
- cores_us: the cores inside the graph (bare_cores_us: in the bare loop, the same calls);
- shell_us: our per-message code, what the callbacks take besides the cores and publishes
  (bare_shell_us: the bare loop's own, its wire floats, deliveries and recording);
- recorder_us: the recorder's timer (the batches it writes into the bag during the flight).

The graph's glue above the bare loop is then rclpy_us + recorder_us + (cores_us -
bare_cores_us) + (shell_us - bare_shell_us). `glue_ratio_shell_free` is the glue_ratio the
graph would have if its shell cost no more than the bare loop's own code: a lower bound for
any shell, which needs at least the bare loop's conversions. The cores run slower beside DDS
than alone (cores_us > bare_cores_us: caches and branch predictors shared with rclpy's code).
Each clock costs about 0.1 us per call; the instrumented flights are the same bit for bit.
"""
from __future__ import annotations

import contextlib
import tempfile
import time

from wires_control.actuators_loop import ActuatorsLoop
from wires_control.controller_loop import ControllerLoop
from wires_guidance.guidance_loop import GuidanceLoop
from wires_msgs.node_base import WiresNode
from wires_msgs.recorder_node import RecorderNode
from wires_plant.plant_loop import PlantLoop

# the core calls of both loops (wires_bringup.bare and the nodes): (class, method)
CORE_CALLS = ((PlantLoop, "step"), (PlantLoop, "output_wire"), (GuidanceLoop, "replan"),
              (GuidanceLoop, "command"), (ControllerLoop, "prepare"),
              (ControllerLoop, "compute"), (ActuatorsLoop, "answer"))


class Clocks:
    """Nanoseconds spent in each part; a core call inside another (compute's prepare) counts
    once, in the outer one."""

    def __init__(self, clock=time.perf_counter_ns):
        self.ns = {"callbacks": 0, "sends": 0, "cores": 0, "recorder": 0}
        self.clock = clock
        self._core_depth = 0

    def timed(self, part: str, function):
        """`function` with its time added to `part`."""
        clock, spent = self.clock, self.ns

        def call(*args, **kwargs):
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                spent[part] += clock() - start
        return call

    def timed_core(self, function):
        """`function` with its time added to the cores' unless a core call is running."""
        clock, spent = self.clock, self.ns

        def call(*args, **kwargs):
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
def _patched(patches):
    """Set (owner, name, value) attributes for the block, then restore them."""
    saved = [(owner, name, owner.__dict__[name]) for owner, name, _ in patches]
    try:
        for owner, name, value in patches:
            setattr(owner, name, value)
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)


def _core_patches(clocks: Clocks) -> list:
    return [(owner, name, clocks.timed_core(owner.__dict__[name])) for owner, name in CORE_CALLS]


def _graph_patches(clocks: Clocks) -> list:
    add_input, publisher = WiresNode.add_input, WiresNode.publisher

    def timed_input(node, topic, receive):
        return add_input(node, topic, clocks.timed("callbacks", receive))

    def timed_publisher(node, key):
        created = key not in node._contract_publishers
        result = publisher(node, key)
        if created:
            entry = node._contract_publishers[key]
            node._contract_publishers[key] = (*entry[:2], clocks.timed("sends", entry[2]))
        return result

    return [(WiresNode, "add_input", timed_input), (WiresNode, "publisher", timed_publisher),
            (RecorderNode, "publish_diagnostics",
             clocks.timed("recorder", RecorderNode.__dict__["publish_diagnostics"]))]


def timed_flights(scenario, out_dir) -> tuple:
    """(bare RunResult, its Clocks, graph RunResult, its Clocks): the bare loop and the graph in
    one process (its recorder writing out_dir/bag, as bench fly's graph), with the clocks."""
    from wires_bringup.bare import run_bare
    from wires_bringup.graph import NODE_NAMES, run_graph
    bare_clocks = Clocks()
    with _patched(_core_patches(bare_clocks)):
        bare = run_bare(scenario)
    clocks = Clocks()
    with _patched(_core_patches(clocks) + _graph_patches(clocks)):
        graph = run_graph(scenario, nodes=NODE_NAMES, processes=False, out_dir=out_dir)
    return bare, bare_clocks, graph, clocks


def breakdown(scenario, floor_us: float) -> dict:
    """The per-step parts [us] of one bare and one one-process graph flight of `scenario`
    (module docstring), and glue ratios against `floor_us` (rclpy's floor, one process)."""
    with tempfile.TemporaryDirectory(prefix="wires_bench_") as out:
        bare, bare_clocks, graph, clocks = timed_flights(scenario, out)
    if (graph.steps, graph.terminated_reason) != (bare.steps, bare.terminated_reason):
        raise RuntimeError(f"breakdown: the graph's flight ({graph.steps} steps, "
                           f"{graph.terminated_reason}) is not the bare loop's ({bare.steps}, "
                           f"{bare.terminated_reason})")
    per_step = 1e-3 / graph.steps                  # ns in all -> us per step
    part = {name: ns * per_step for name, ns in clocks.ns.items()}
    graph_us, bare_us = graph.wall_time_s * 1e6 / graph.steps, bare.wall_time_s * 1e6 / bare.steps
    bare_cores_us = bare_clocks.ns["cores"] * per_step
    result = {
        "graph_us": graph_us,
        "rclpy_us": graph_us - part["callbacks"] - part["recorder"] + part["sends"],
        "cores_us": part["cores"],
        "shell_us": part["callbacks"] - part["sends"] - part["cores"],
        "recorder_us": part["recorder"],
        "bare_us": bare_us,
        "bare_cores_us": bare_cores_us,
        "bare_shell_us": bare_us - bare_cores_us,
        "floor_us": floor_us,
    }
    result["glue_ratio"] = (graph_us - bare_us) / floor_us
    result["glue_ratio_shell_free"] = (result["rclpy_us"] + result["recorder_us"]
                                       + result["cores_us"] - bare_cores_us) / floor_us
    return result
