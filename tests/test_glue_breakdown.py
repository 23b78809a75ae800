"""`bench fly --breakdown` (wires_bringup.glue_breakdown): clocks that count each part once,
within the flight's window, leave no patch behind and change no flight."""
import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from wires_bringup import bench, glue_breakdown
from wires_bringup.glue_breakdown import (Clocks, bare_patches, breakdown, graph_patches,
                                          patched, timed_flights)
from wires_msgs.recording import load_recording
from wires_msgs.scenario import ScenarioError, load_scenario


def test_a_core_call_inside_another_counts_once():
    ticks = itertools.count()
    clocks = Clocks(clock=lambda: next(ticks))
    inner = clocks.timed_core(lambda: None)                   # reads tick 1, counts nothing
    outer = clocks.timed_core(lambda: inner())                # ticks 0 and 2
    outer()
    assert clocks.ns["cores"] == 2
    send = clocks.timed("sends", lambda data: len(data))
    assert send(b"abc") == 3 and clocks.ns["sends"] == 1


def test_calls_outside_the_window_go_untimed_or_to_their_own_part():
    clocks = Clocks(clock=itertools.count().__next__, active=False)
    assert clocks.timed_core(lambda: 7)() == 7 and clocks.timed("sends", len)(b"ab") == 2
    clocks.timed("recorder", lambda: None, otherwise="recorder_after")()
    assert clocks.ns == dict.fromkeys(glue_breakdown.PARTS, 0) | {"recorder_after": 1}


def test_a_failing_call_is_counted_and_raises_and_the_patches_come_off():
    clocks = Clocks(clock=iter(range(10)).__next__)

    def fail():
        raise ValueError("core")
    with pytest.raises(ValueError):
        clocks.timed_core(fail)()
    assert clocks.ns["cores"] == 1 and clocks.timed_core(lambda: 7)() == 7
    owner = SimpleNamespace(method="original")
    with pytest.raises(KeyError), patched([(owner, "method", "patched")]):
        assert owner.method == "patched"
        raise KeyError("inside")
    assert owner.method == "original"


def test_the_timed_flights_are_the_untimed_ones_and_their_parts_add_up(tmp_path):
    targets = [(owner, name) for owner, name, _ in bare_patches(Clocks())
               + graph_patches(Clocks())]
    originals = [vars(owner)[name] for owner, name in targets]
    scenario = load_scenario(None, ["simulation.duration_s=3"])
    bare, bare_clocks, graph, clocks = timed_flights(scenario, tmp_path)
    assert [vars(owner)[name] for owner, name in targets] == originals
    assert not clocks.active                                  # closed after the drain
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
    assert ns["recorder"] + ns["recorder_after"] > 0 and ns["recording"] == 0
    assert bare_clocks.ns["callbacks"] == bare_clocks.ns["sends"] == 0
    assert 0 < bare_clocks.ns["recording"] and 0 < bare_clocks.ns["cores"]
    assert bare_clocks.ns["recording"] + bare_clocks.ns["cores"] < bare.wall_time_s * 1e9


def test_the_breakdown_figures(monkeypatch):
    scenario = load_scenario(None, ["simulation.duration_s=3"])
    figures = breakdown(scenario, floor_us=100.0)
    assert all(figures[part] > 0 for part in (
        "rclpy_us", "cores_us", "shell_us", "recorder_us", "bare_cores_us",
        "bare_recording_us", "bare_shell_us"))
    assert 0.0 <= figures["recorder_window_us"] <= figures["recorder_us"]
    # the graph's shell does more than the bare loop's conversions (CDR bytes, publish calls,
    # lockstep checks): the shell-free ratio is the lower one; the callbacks, clocked within
    # the wall time's window, leave rclpy a part of it
    assert figures["shell_us"] > figures["bare_shell_us"]
    assert figures["glue_ratio_shell_free"] < figures["glue_ratio"]
    assert 0 < figures["rclpy_us"] < figures["graph_us"]

    # a graph flight that is not the bare loop's is an error, not a breakdown
    def flights(scenario, out_dir):
        bare = SimpleNamespace(steps=300, terminated_reason="duration", wall_time_s=1.0)
        graph = SimpleNamespace(steps=299, terminated_reason="duration", wall_time_s=1.0)
        return bare, Clocks(), graph, Clocks()
    monkeypatch.setattr(glue_breakdown, "timed_flights", flights)
    with pytest.raises(RuntimeError, match="is not the bare loop's"):
        breakdown(scenario, floor_us=100.0)
    with pytest.raises(ScenarioError, match="simulation.mode: 'realtime'"):
        breakdown(load_scenario(None, ["simulation.mode=realtime"]), floor_us=100.0)


def test_bench_refuses_a_bad_scenario_before_flying(capsys):
    """Exit 2 with the field named: a real-time breakdown, a value out of its range."""
    assert bench.main(["fly", "--breakdown", "--set", "simulation.mode=realtime"]) == 2
    assert "bench: bad scenario: simulation.mode: 'realtime'" in capsys.readouterr().err
    assert bench.main(["fly", "--set", "simulation.duration_s=-1"]) == 2
    assert "simulation.duration_s: -1 outside" in capsys.readouterr().err
