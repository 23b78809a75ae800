"""`bench fly --breakdown` (wires_bringup.glue_breakdown): clocks that count each part once,
leave no patch behind and change no flight."""
import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from wires_bringup import glue_breakdown
from wires_bringup.glue_breakdown import CORE_CALLS, Clocks, breakdown, timed_flights
from wires_msgs.node_base import WiresNode
from wires_msgs.recording import load_recording
from wires_msgs.scenario import load_scenario


def test_a_core_call_inside_another_counts_once():
    ticks = itertools.count()
    clocks = Clocks(clock=lambda: next(ticks))
    inner = clocks.timed_core(lambda: None)                   # reads tick 1, counts nothing
    outer = clocks.timed_core(lambda: inner())                # ticks 0 and 2
    outer()
    assert clocks.ns["cores"] == 2
    send = clocks.timed("sends", lambda data: len(data))
    assert send(b"abc") == 3 and clocks.ns["sends"] == 1


def test_a_failing_call_is_counted_and_raises():
    clocks = Clocks(clock=iter(range(10)).__next__)

    def fail():
        raise ValueError("core")
    with pytest.raises(ValueError):
        clocks.timed_core(fail)()
    assert clocks.ns["cores"] == 1 and clocks.timed_core(lambda: 7)() == 7


def test_the_timed_flights_are_the_untimed_ones_and_their_parts_add_up(tmp_path):
    originals = [owner.__dict__[name] for owner, name in CORE_CALLS]
    add_input, publisher = WiresNode.__dict__["add_input"], WiresNode.__dict__["publisher"]
    scenario = load_scenario(None, ["simulation.duration_s=3"])
    bare, bare_clocks, graph, clocks = timed_flights(scenario, tmp_path)
    assert [owner.__dict__[name] for owner, name in CORE_CALLS] == originals
    assert (WiresNode.__dict__["add_input"], WiresNode.__dict__["publisher"]) == (add_input,
                                                                                  publisher)
    # the same flight through both, bit for bit (the graph's bag against the bare recording)
    assert graph.steps == bare.steps == 300
    recorded = load_recording(tmp_path / "bag")
    for key, series in bare.recording.series.items():
        assert np.array_equal(recorded.series[key].t, series.t), key
        for column in series.columns:
            assert np.array_equal(recorded.series[key][column], series[column]), (key, column)
    # every part was timed; the callbacks hold the publishes and the cores they ran
    ns = clocks.ns
    assert 0 < ns["sends"] and 0 < ns["cores"] and ns["sends"] + ns["cores"] < ns["callbacks"]
    assert bare_clocks.ns["callbacks"] == bare_clocks.ns["sends"] == 0
    assert 0 < bare_clocks.ns["cores"] < bare.wall_time_s * 1e9


def test_the_breakdown_figures(monkeypatch):
    scenario = load_scenario(None, ["simulation.duration_s=3"])
    figures = breakdown(scenario, floor_us=100.0)
    parts = ("rclpy_us", "cores_us", "shell_us", "recorder_us")
    assert all(figures[part] > 0 for part in ("rclpy_us", "cores_us", "shell_us",
                                              "bare_cores_us", "bare_shell_us"))
    assert figures["recorder_us"] >= 0.0                  # its timer: once per second of wall
    assert sum(figures[part] for part in parts) == pytest.approx(figures["graph_us"])
    assert figures["bare_cores_us"] + figures["bare_shell_us"] == pytest.approx(
        figures["bare_us"])
    assert figures["glue_ratio"] == pytest.approx(
        (figures["graph_us"] - figures["bare_us"]) / 100.0)
    assert figures["glue_ratio_shell_free"] == pytest.approx(
        (figures["rclpy_us"] + figures["recorder_us"] + figures["cores_us"]
         - figures["bare_cores_us"]) / 100.0)
    # a graph flight that is not the bare loop's is an error, not a breakdown
    def flights(scenario, out_dir):
        bare = SimpleNamespace(steps=300, terminated_reason="duration", wall_time_s=1.0)
        graph = SimpleNamespace(steps=299, terminated_reason="duration", wall_time_s=1.0)
        return bare, Clocks(), graph, Clocks()
    monkeypatch.setattr(glue_breakdown, "timed_flights", flights)
    with pytest.raises(RuntimeError, match="is not the bare loop's"):
        breakdown(scenario, floor_us=100.0)
