"""Stale inputs: the controller holds the last good attitude command, then flies the safe one;
the actuators hold position when the commands stop (and say so in their diagnostics); a lockstep graph missing an input stops with an error naming it after the input
timeout, having re-sent the unanswered step once."""
import math

import numpy as np
import pytest
from rclpy.node import Node

from wires_bringup.graph import run_graph
from wires_control.actuators_node import ActuatorsNode
from wires_control.configure import servo_bank
from wires_control.controller_node import ControllerNode
from wires_msgs.contract import (TOPICS, OdometryData, decode_diagnostics, decode_named_values,
                                 encode_named_values, encode_odometry, qos_profile)
from wires_msgs.scenario import load_scenario
from wires_plant.frames import quat_from_euler
from wires_plant.trim import sixdof_trim

pytestmark = pytest.mark.serial     # real time: wall-clock staleness and input timeouts

STEP_NS = 10_000_000                       # 100 Hz
COMMAND = [0.1, -0.1, 0.05]                # [rad]


def test_actuators_hold_position_when_the_commands_stop(ros):
    """Real time, commands every step from 0 to 0.2 s, then none until 0.9 s: the servos follow
    the last command until it is stale (0.5 s later, at 0.7 s), then hold the position they had
    there; the answer at 0.9 s is the core servo bank driven the same way, bit for bit. While no
    command comes the wall watchdog reports the stale input."""
    context, add = ros.context, ros.add
    scenario = load_scenario(None, ["simulation.mode=realtime", "simulation.stale_after_s=0.5",
                                    "simulation.diagnostics_period_s=0.2"])
    actuators = add(ActuatorsNode(scenario=scenario, context=context))
    harness = add(Node("harness", context=context))
    command_topic, state_topic = TOPICS["surface_command"], TOPICS["surface_state"]
    diagnostics_topic = TOPICS["diagnostics_actuators"]
    commands = harness.create_publisher(command_topic.msg_type, command_topic.name,
                                        qos_profile(command_topic))
    states, diagnostics = [], []
    harness.create_subscription(state_topic.msg_type, state_topic.name,
                                lambda m: states.append(decode_named_values("surface_state", m)),
                                qos_profile(state_topic))
    harness.create_subscription(diagnostics_topic.msg_type, diagnostics_topic.name,
                                lambda m: diagnostics.append(decode_diagnostics(m)),
                                qos_profile(diagnostics_topic))
    ros.spin_until(lambda: commands.get_subscription_count() >= 1
                   and actuators.publisher("surface_state").get_subscription_count() >= 1)
    stamps = [k * STEP_NS for k in range(21)] + [90 * STEP_NS]
    for stamp in stamps:
        commands.publish(encode_named_values("surface_command", stamp, COMMAND))
        ros.spin_until(lambda: len(states) and states[-1].stamp_ns == stamp)
    reference = servo_bank(scenario)
    for _ in range(70):                                  # 0 .. 0.69 s: the last command
        reference.step(0.01, np.array(COMMAND))
    held = reference.state.position.copy()               # stale at 0.70 s: hold here
    for _ in range(20):
        reference.step(0.01, held)
    final = states[-1]
    assert np.array_equal(final.position, reference.state.position)
    assert np.array_equal(final.velocity, reference.state.rate)
    assert actuators.diagnostic_values()["hold_steps"] == 20
    # the servos stay near the held position instead of going on toward the command
    assert np.all(np.abs(final.position - held) < 0.5 * np.abs(np.array(COMMAND) - held))
    ros.spin_until(lambda: diagnostics and diagnostics[-1]["wires/actuators"]
                   ["holding"] == "True")
    status = diagnostics[-1]["wires/actuators"]
    assert status["level"] == 1 and "surface_command" in status["message"]       # WARN
    assert int(status["surface_command.stale_steps"]) >= 1


def test_lockstep_without_an_answer_stops_with_an_error_naming_the_input():
    """Plant and actuators only: nobody commands the actuators, so step 0 is never answered;
    the plant re-sends it once, at half the timeout, then stops with an error."""
    scenario = load_scenario(None, ["simulation.input_timeout_s=1", "simulation.duration_s=5"])
    result = run_graph(scenario, nodes=("plant", "actuators"))
    assert not result.ok
    assert result.terminated_reason == "error: no surface_state stamped 0.000000 s within 1.0 s"
    assert result.steps == 0 and result.diagnostics["plant"]["retransmits"] == 1
    assert result.diagnostics["actuators"]["surface_command.received"] == 0


def test_controller_holds_the_last_good_command_then_flies_the_safe_one(ros):
    """Real time, inputs every 10 ms from a trimmed glide, one attitude command at 0 s and a
    bad (NaN) one at 0.2 s: the bad one is rejected and the good one held until it is stale
    (simulation.stale_after_s = 0.5 s), then the safe command: exactly the steps after 0.5 s;
    a fresh command ends it."""
    context, add = ros.context, ros.add
    scenario = load_scenario(None, ["simulation.mode=realtime", "simulation.stale_after_s=0.5"])
    controller = add(ControllerNode(scenario=scenario, context=context, wait_for_guidance=False))
    harness = add(Node("harness", context=context))
    publishers = {key: harness.create_publisher(TOPICS[key].msg_type, TOPICS[key].name,
                                                qos_profile(TOPICS[key]))
                  for key in ("odometry", "air_data", "attitude_command")}   # hdi: no accel
    ros.spin_until(lambda: all(p.get_subscription_count() >= 1
                               for p in publishers.values()))
    trim = sixdof_trim(math.radians(12.0), 8000.0)
    quaternion = quat_from_euler(0.0, trim.pitch_rad, 0.0)
    velocity = trim.airspeed_mps * np.array([math.cos(trim.alpha_rad), 0.0,
                                             math.sin(trim.alpha_rad)])
    speed_of_sound = trim.airspeed_mps / trim.mach
    air = [trim.airspeed_mps, trim.alpha_rad, 0.0, trim.mach,
           0.5 * trim.density_kgm3 * trim.airspeed_mps ** 2, trim.density_kgm3, 8000.0,
           trim.flight_path_rad, 0.0]
    assert speed_of_sound > 0.0

    def command(stamp, values):
        publishers["attitude_command"].publish(
            encode_named_values("attitude_command", stamp, values))

    def step(k):
        stamp = k * STEP_NS
        publishers["air_data"].publish(encode_named_values("air_data", stamp, air))
        ros.spin_until(lambda: controller.air_data.has(stamp))
        publishers["odometry"].publish(encode_odometry(OdometryData(
            stamp, np.array([0.0, 0.0, -8000.0]), np.array(quaternion), velocity, np.zeros(3))))
        ros.spin_until(lambda: controller.diagnostic_values()["steps"] == k + 1)
        assert not controller.fault

    command(0, [trim.alpha_rad, 0.0, 0.3])
    ros.spin_until(lambda: controller.command.received == 1)
    for k in range(151):                                   # 0 .. 1.5 s
        if k == 20:
            command(k * STEP_NS, [math.nan, 0.0, 0.3])
            ros.spin_until(lambda: controller.command.rejected == 1)
        step(k)
    assert controller.command.value.stamp_ns == 0                 # the last good one held
    assert controller.diagnostic_values()["safe_command_steps"] == 100   # 0.51 .. 1.50 s
    command(151 * STEP_NS, [trim.alpha_rad, 0.0, 0.3])
    ros.spin_until(lambda: controller.command.received == 2)
    for k in range(151, 161):
        step(k)
    assert controller.diagnostic_values()["safe_command_steps"] == 100
