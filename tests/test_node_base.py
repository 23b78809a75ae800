"""WiresNode: safe decoding (contract errors, old and future stamps, duplicates, callback faults),
staleness, sim-time diagnostics and the scenario parameter."""
import fcntl
import functools
import math
import os
import signal
import subprocess
import sys
import time

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from wires_msgs.contract import (TOPICS, decode_diagnostics, decode_named_values,
                                 encode_named_values, qos_profile, to_message)
from wires_msgs import node_base, node_process
from wires_msgs.node_base import INPUT_DEPTH, WiresNode
from wires_msgs.scenario import SCENARIO_DIR, load_scenario

AIR = [80.0, 0.1, 0.0, 0.27, 283.0, 0.088, 20000.0, -0.1, -1.57]
S = 1_000_000_000


class Probe(WiresNode):
    NODE_NAME = "probe"
    DIAGNOSTICS_KEY = "diagnostics_control"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.calls, self.repeats = [], []
        self.air = self.subscribe("air_data", functools.partial(decode_named_values, "air_data"),
                                  self._on_air, on_duplicate=lambda v: self.repeats.append(v))

    def _on_air(self, value):
        if value.position[0] > 2000.0:
            raise RuntimeError("core failure")
        self.calls.append(value.stamp_ns)

    def diagnostic_values(self):
        return {"custom": 7}


def test_inputs_are_validated_and_never_raise(ros):
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(), context=context))
    source = add(Node("source", context=context))
    topic = TOPICS["air_data"]
    publisher = source.create_publisher(topic.msg_type, topic.name, qos_profile(topic))
    ros.spin_until(lambda: publisher.get_subscription_count() >= 1)
    state = probe.air

    def send(stamp_ns, values=AIR, names=None):
        msg = encode_named_values("air_data", stamp_ns, values)
        if names is not None:
            msg = to_message("air_data", msg)
            msg.name = names
        before = state.received + state.rejected + state.duplicates
        publisher.publish(msg)
        ros.spin_until(lambda: state.received + state.rejected + state.duplicates > before)

    send(1 * S)
    assert state.received == 1 and probe.calls == [S]
    send(2 * S, names=["airspeed"] * 9)
    assert state.rejected == 1 and "names" in state.last_reason
    send(2 * S, values=[math.nan] + AIR[1:])
    assert state.rejected == 2 and "non-finite" in state.last_reason
    send(2 * S, values=[80.0, 3.0] + AIR[2:])                       # alpha beyond +-pi/2
    assert state.rejected == 3 and "air_data.alpha" in state.last_reason
    send(S // 2)
    assert state.rejected == 4 and "older than the last accepted" in state.last_reason
    send(100 * S)
    assert state.rejected == 5 and "beyond the sim time" in state.last_reason
    assert state.value.stamp_ns == S and state.value.position[0] == 80.0   # last good kept
    send(1 * S)                                                     # retransmission
    assert state.duplicates == 1 and probe.calls == [S]
    assert [v.stamp_ns for v in probe.repeats] == [S]
    send(2 * S, values=[2500.0] + AIR[1:])                          # the callback raises
    assert "core failure" in probe.fault
    send(3 * S)                                                     # and the node goes on
    assert probe.calls[-1] == 3 * S and state.received == 3


def test_a_repeated_step_gets_its_answer_again_once(ros):
    """The plant re-sends a step with all its outputs: however many of them repeat, the node
    re-sends its answer to that step once, and never an answer to another step."""
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(), context=context))
    first = encode_named_values("surface_command", S, [0.1, 0.2, 0.0])
    probe.answer("surface_command", S, first)
    assert probe.answered_ns == S and probe.published["surface_command"] == 1
    for _ in range(3):                       # odometry, air data and accel of step 1 s again
        probe.resend_answer(S)
    assert probe.published["surface_command"] == 2
    probe.resend_answer(S // 2)              # a repeat of an older step: no answer to give
    probe.answer("surface_command", 2 * S, encode_named_values("surface_command", 2 * S,
                                                                 [0.0, 0.0, 0.0]))
    probe.resend_answer((2 * S, None))
    probe.resend_answer((2 * S, None))
    assert probe.published["surface_command"] == 4


def test_staleness_and_sim_time_diagnostics(ros):
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(None, ["simulation.stale_after_s=0.5"]),
                      context=context))
    listener = add(Node("listener", context=context))
    received = []
    topic = TOPICS["diagnostics_control"]
    listener.create_subscription(topic.msg_type, topic.name,
                                 lambda m: received.append(decode_diagnostics(m)),
                                 qos_profile(topic))
    diagnostics = probe.publisher("diagnostics_control")
    ros.spin_until(lambda: diagnostics.get_subscription_count() >= 1)
    for now in (0, S // 2, S, 2 * S + S // 2):          # diagnostics due at 0, 1 and 2.5 s
        probe.advance(now)
    ros.spin_until(lambda: len(received) == 3)
    status = received[-1]["wires/probe"]
    assert status["air_data.stale_steps"] == "4"                     # nothing ever received
    assert status["custom"] == "7" and status["published.diagnostics_control"] == "2"
    assert status["level"] == 1 and "air_data" in status["message"]  # WARN: stale input
    probe.air.stamp_ns = 2 * S + S // 4
    assert not probe.air.is_stale(2 * S + S // 2)
    assert probe.air.is_stale(2 * S + S // 2 + S // 2)


def test_scenario_comes_from_the_parameters(ros):
    context, add = ros.context, ros.add
    path = SCENARIO_DIR / "return_flight_0p8hz.yaml"
    probe = add(Probe(context=context, parameter_overrides=[
        Parameter("scenario_file", value=str(path)),
        Parameter("overrides", value=["guidance.population=9"])]))
    assert probe.scenario.control.omega_hz == 0.8
    assert probe.scenario.guidance.population == 9
    assert probe.step_ns == 10_000_000 and probe.dt == pytest.approx(0.01)
    default = add(Probe(context=context, node_name="probe_default"))
    assert default.scenario == load_scenario()


def _air_publisher(ros):
    source = ros.add(Node("source", context=ros.context))
    topic = TOPICS["air_data"]
    publisher = source.create_publisher(topic.msg_type, topic.name, qos_profile(topic))
    ros.spin_until(lambda: publisher.get_subscription_count() >= 1)
    return publisher


def test_negative_stamps_and_a_fresh_node(ros):
    """A fresh node (a restart mid-flight) takes the stamp of its first message, whatever it is;
    then its sim time bounds the future; negative stamps are never valid."""
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(), context=context))
    publisher = _air_publisher(ros)
    state = probe.air
    for stamp in (-S, 400 * S, 402 * S, 400 * S + S // 2):
        publisher.publish(encode_named_values("air_data", stamp, AIR))
    ros.spin_until(lambda: state.received + state.rejected == 4)
    assert probe.calls == [400 * S, 400 * S + S // 2]
    assert state.rejected == 2 and "beyond the sim time" in state.last_reason
    publisher.publish(encode_named_values("air_data", -S, AIR))
    ros.spin_until(lambda: state.rejected == 3)
    assert "before the simulation start" in state.last_reason


def test_a_burst_of_bad_messages_does_not_push_out_a_good_one(ros):
    """Fifty bad messages published in one burst (the node not spinning) and one good one: the
    input's deep reader queue (INPUT_DEPTH) keeps them all, every one is counted."""
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(), context=context))
    publisher = _air_publisher(ros)
    bad = [80.0, 3.0] + AIR[2:]                                    # alpha beyond +-pi/2
    for i in range(50):
        publisher.publish(encode_named_values("air_data", (i + 1) * S // 100, bad))
    publisher.publish(encode_named_values("air_data", S, AIR))
    assert INPUT_DEPTH >= 51
    ros.spin_until(lambda: probe.air.received + probe.air.rejected == 51)
    assert probe.air.rejected == 50 and probe.calls == [S]


def test_rejections_are_reported_with_the_reason_and_halt_freezes_the_node(ros):
    context, add = ros.context, ros.add
    probe = add(Probe(scenario=load_scenario(), context=context))
    listener = add(Node("listener", context=context))
    received = []
    topic = TOPICS["diagnostics_control"]
    listener.create_subscription(topic.msg_type, topic.name,
                                 lambda m: received.append(decode_diagnostics(m)),
                                 qos_profile(topic))
    publisher = _air_publisher(ros)
    ros.spin_until(lambda: probe.publisher("diagnostics_control")
                           .get_subscription_count() >= 1)
    publisher.publish(encode_named_values("air_data", S, AIR))
    publisher.publish(encode_named_values("air_data", 2 * S, [math.inf] + AIR[1:]))
    ros.spin_until(lambda: probe.air.rejected == 1)
    probe.advance(S)
    ros.spin_until(lambda: len(received) == 1)
    status = received[0]["wires/probe"]
    assert status["air_data.rejected"] == "1" and status["air_data.received"] == "1"
    assert "non-finite" in status["air_data.last_reject_reason"]
    assert status["level"] == 1 and "air_data" in status["message"]          # WARN
    probe.create_timer(0.01, lambda: None)
    probe.halt()
    assert probe.halted and not list(probe.timers)
    publisher.publish(encode_named_values("air_data", 3 * S, AIR))
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        ros.executor.spin_once(timeout_sec=0.02)
    assert probe.air.received == 1 and probe.calls == [S]                      # ignored


@pytest.mark.serial                # wall-clock sim time
def test_real_time_sim_time_runs_on_with_the_wall_clock(ros):
    """A real-time node starved for a while (a stalled process) must accept the stamps that
    went on meanwhile: its sim time is the last advance plus the wall time since then at the
    real-time factor. In lockstep it stays at the last advance (the plant waits for it)."""
    context, add = ros.context, ros.add
    realtime = add(Probe(scenario=load_scenario(None, [
        "simulation.mode=realtime", "simulation.realtime_factor=4"]), context=context))
    lockstep = add(Probe(scenario=load_scenario(), context=context, node_name="probe_lockstep"))
    for node in (realtime, lockstep):
        node.advance(12 * S)
    time.sleep(0.5)                                  # 2 s of sim time at factor 4
    assert realtime.sim_time_ns() >= 14 * S > 12 * S == lockstep.sim_time_ns()
    assert realtime.sim_time_ns() < 12 * S + 4 * S   # not beyond 1 s of wall at factor 4


def _inputs(node) -> list:
    return [subscription.topic_name for subscription in node.subscriptions]


def _spin_for(ros, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ros.executor.spin_once(timeout_sec=0.01)


def test_a_node_process_takes_its_inputs_once_its_outputs_reach_their_readers(ros):
    """With expected_endpoints (a node process of a multi-process run), a node subscribes to its
    inputs only once each of its publishers has matched the subscribers expected on its topic:
    the plant, which waits for every expected subscriber, starts only when every answer can
    reach every reader. A node started by hand subscribes at once."""
    diagnostics, air = TOPICS["diagnostics_control"], TOPICS["air_data"].name
    waiting = ros.add(Probe(scenario=load_scenario(), context=ros.context,
                            expected_endpoints={diagnostics.name: (0, 1)}))
    by_hand = ros.add(Probe(scenario=load_scenario(), context=ros.context, node_name="by_hand"))
    _spin_for(ros, 0.5)
    assert _inputs(by_hand) == [air] and _inputs(waiting) == []
    reader = ros.add(Node("reader", context=ros.context))
    reader.create_subscription(diagnostics.msg_type, diagnostics.name, lambda _: None,
                               qos_profile(diagnostics))
    ros.spin_until(lambda: _inputs(waiting) == [air])
    assert waiting.unmatched_publishers(waiting.expected) == []
    assert waiting.air is waiting.inputs["air_data"] and waiting.air.received == 0


def test_a_node_whose_readers_never_come_takes_its_inputs_after_the_wiring_timeout(
        ros, monkeypatch):
    monkeypatch.setattr(node_base, "WIRING_TIMEOUT_S", 0.3)
    diagnostics = TOPICS["diagnostics_control"]
    probe = ros.add(Probe(scenario=load_scenario(), context=ros.context,
                          expected_endpoints={diagnostics.name: (0, 2)}))
    assert probe.unmatched_publishers(probe.expected) == [diagnostics.name]
    ros.spin_until(lambda: _inputs(probe) == [TOPICS["air_data"].name])
    assert probe.unmatched_publishers(probe.expected) == [diagnostics.name]


def test_the_node_processes_of_a_run_create_their_participants_one_at_a_time(
        ros, tmp_path, monkeypatch):
    """Fast DDS participants created at the same moment in several processes could match and
    still never deliver (a run as processes lost a node's messages to the recorder and the
    harness): a node process holds the run's start lock while it creates its participant."""
    lock = tmp_path / "start.lock"
    monkeypatch.setenv("WIRES_START_LOCK", str(lock))
    with node_process.participant_start():
        with open(lock) as other, pytest.raises(BlockingIOError):
            fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
    with open(lock) as other:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)          # released
    # a WIRES node takes it around its participant's creation
    calls = []
    real_flock = fcntl.flock
    monkeypatch.setattr(node_process.fcntl, "flock",
                        lambda fd, op: calls.append(op) or real_flock(fd, op))
    node_base.WiresNode(scenario=load_scenario(), context=ros.context, node_name="locked")
    assert calls == [fcntl.LOCK_EX | fcntl.LOCK_NB, fcntl.LOCK_UN]
    # a holder stuck for the lock's timeout does not stall the others
    monkeypatch.setattr(node_process, "START_LOCK_TIMEOUT_S", 0.2)
    with open(lock) as holder:
        real_flock(holder, fcntl.LOCK_EX)
        with node_process.participant_start():
            pass
    monkeypatch.delenv("WIRES_START_LOCK")
    calls.clear()
    with node_process.participant_start():                          # started by hand: no lock
        pass
    assert calls == []


# A harness stand-in: starts a "node" process (exit_with_harness, then sleeps) with its pid in
# WIRES_HARNESS_PID when told to, prints the node's pid and sleeps.
_HARNESS = """
import os, subprocess, sys, time
env = dict(os.environ, WIRES_HARNESS_PID=str(os.getpid())) if sys.argv[1] == "linked" else None
node = subprocess.Popen([sys.executable, "-c", "import time; from wires_msgs.node_process import "
                         "exit_with_harness; exit_with_harness(); print(flush=True); time.sleep(60)"],
                        env=env, stdout=subprocess.PIPE, text=True)
if node.stdout.readline() != "\\n" or node.poll() is not None:
    sys.exit("the node did not start")
print(node.pid, flush=True)
time.sleep(60)
"""


@pytest.mark.parametrize("linked", [True, False])
def test_a_node_process_ends_with_its_harness_however_the_harness_ends(linked, process_running):
    """A harness killed (SIGKILL: no clean-up of its own) takes its node processes with it, a
    node stuck in Fast DDS included (it gets SIGKILL); a process not started as a run's node
    (no WIRES_HARNESS_PID) outlives its parent, as any process does."""
    harness = subprocess.Popen([sys.executable, "-c", _HARNESS, "linked" if linked else "alone"],
                               stdout=subprocess.PIPE, text=True)
    node = int(harness.stdout.readline())
    harness.kill()
    harness.wait()
    deadline = time.monotonic() + 3.0          # the kernel kills it as the harness dies
    while process_running(node) and time.monotonic() < deadline:
        time.sleep(0.05)
    outlived = process_running(node)
    if outlived:
        os.kill(node, signal.SIGKILL)
    assert outlived is not linked


def test_a_node_process_whose_harness_has_ended_exits_at_once():
    """Its harness (the WIRES_HARNESS_PID) is not its parent any more: it ended before the node
    could ask to end with it."""
    ended = subprocess.run([sys.executable, "-c", "from wires_msgs.node_process import "
                            "exit_with_harness; exit_with_harness()"],
                           env=dict(os.environ, WIRES_HARNESS_PID=str(os.getpid() + 1_000_000)),
                           capture_output=True, text=True, timeout=60)
    assert ended.returncode == 1
    assert "its harness (pid" in ended.stderr and "has ended" in ended.stderr
