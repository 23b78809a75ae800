"""WiresNode: safe decoding (contract errors, old and future stamps, duplicates, callback faults),
staleness, sim-time diagnostics and the scenario parameter."""
import functools
import math
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from wires_bringup.graph import DomainLease
from wires_msgs.contract import (TOPICS, decode_diagnostics, decode_named_values,
                                 encode_named_values, qos_profile)
from wires_msgs.node_base import WiresNode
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


@pytest.fixture
def graph():
    lease = DomainLease()
    context = Context()
    rclpy.init(context=context, domain_id=lease.id)
    executor = SingleThreadedExecutor(context=context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    yield context, executor, add
    for node in nodes:
        node.destroy_node()
    rclpy.shutdown(context=context)
    lease.release()


def _spin_until(executor, condition, timeout=10.0):
    end = time.monotonic() + timeout
    while not condition() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
    assert condition()


def test_inputs_are_validated_and_never_raise(graph):
    context, executor, add = graph
    probe = add(Probe(scenario=load_scenario(), context=context))
    source = add(Node("source", context=context))
    topic = TOPICS["air_data"]
    publisher = source.create_publisher(topic.msg_type, topic.name, qos_profile(topic))
    _spin_until(executor, lambda: publisher.get_subscription_count() >= 1)
    state = probe.air

    def send(stamp_ns, values=AIR, names=None):
        msg = encode_named_values("air_data", stamp_ns, values)
        if names is not None:
            msg.name = names
        before = state.received + state.rejected + state.duplicates
        publisher.publish(msg)
        _spin_until(executor, lambda: state.received + state.rejected + state.duplicates > before)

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


def test_staleness_and_sim_time_diagnostics(graph):
    context, executor, add = graph
    probe = add(Probe(scenario=load_scenario(None, ["simulation.stale_after_s=0.5"]),
                      context=context))
    listener = add(Node("listener", context=context))
    received = []
    topic = TOPICS["diagnostics_control"]
    listener.create_subscription(topic.msg_type, topic.name,
                                 lambda m: received.append(decode_diagnostics(m)),
                                 qos_profile(topic))
    diagnostics = probe.publisher("diagnostics_control")
    _spin_until(executor, lambda: diagnostics.get_subscription_count() >= 1)
    for now in (0, S // 2, S, 2 * S + S // 2):          # diagnostics due at 0, 1 and 2.5 s
        probe.advance(now)
    _spin_until(executor, lambda: len(received) == 3)
    status = received[-1]["wires/probe"]
    assert status["air_data.stale_steps"] == "4"                     # nothing ever received
    assert status["custom"] == "7" and status["published.diagnostics_control"] == "2"
    assert status["level"] == 1 and "air_data" in status["message"]  # WARN: stale input
    probe.air.stamp_ns = 2 * S + S // 4
    assert not probe.air.is_stale(2 * S + S // 2)
    assert probe.air.is_stale(2 * S + S // 2 + S // 2)


def test_scenario_comes_from_the_parameters(graph):
    context, _, add = graph
    path = SCENARIO_DIR / "return_flight_0p8hz.yaml"
    probe = add(Probe(context=context, parameter_overrides=[
        Parameter("scenario_file", value=str(path)),
        Parameter("overrides", value=["guidance.population=9"])]))
    assert probe.scenario.control.omega_hz == 0.8
    assert probe.scenario.guidance.population == 9
    assert probe.step_ns == 10_000_000 and probe.dt == pytest.approx(0.01)
    default = add(Probe(context=context, node_name="probe_default"))
    assert default.scenario == load_scenario()
