"""The harness: wiring table, command lines, termination reasons, executors, real-time mode and
rclpy's floor (the reference of `bench fly`)."""
import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import domain_coordinator
import pytest
import rclpy
from rclpy.context import Context
from rosbags.rosbag2 import Reader

from wires_bringup.floor import FloorActuators, message_templates
from wires_bringup.graph import (FASTDDS_LOOPBACK_UDP_PROFILE, FASTDDS_PROFILE, NODE_NAMES,
                                 WIRING, DomainLease, expected_endpoints, message_pattern, node_command,
                                 process_endpoints, process_env, run_graph, wiring)
from wires_msgs.contract import TOPICS
from wires_msgs.scenario import load_scenario
from wires_msgs.timebase import NS_PER_S

LOOP = ("plant", "actuators", "controller")


def _scenario(*overrides):
    return load_scenario(None, list(overrides))


def test_expected_endpoints_count_every_publisher_and_subscriber():
    endpoints = expected_endpoints(LOOP + ("guidance", "recorder"))
    assert endpoints[TOPICS["odometry"].name] == (1, 3)        # controller, guidance, recorder
    assert endpoints[TOPICS["surface_state"].name] == (1, 2)   # plant, recorder
    assert endpoints[TOPICS["attitude_command"].name] == (1, 2)
    assert expected_endpoints(("plant",)) == {
        TOPICS[k].name: (1, 0) for k in WIRING["plant"][0]} | {
        TOPICS["surface_state"].name: (0, 1)}
    # every topic a node subscribes to is published by some node of the full graph
    full = expected_endpoints(tuple(WIRING))
    assert all(pubs >= 1 for pubs, _ in full.values())


def test_a_run_wires_accel_for_the_sas_only_and_taps_the_recorder_in_one_process():
    hdi, sas = _scenario(), _scenario("control.law=sas")
    assert "accel" not in wiring(hdi, in_process=False)["controller"][1]
    assert "accel" in wiring(sas, in_process=False)["controller"][1]
    assert wiring(hdi, in_process=True)["recorder"] == ((), ())
    assert wiring(hdi, in_process=False)["recorder"] == WIRING["recorder"]
    # default flight, per 100 Hz step: 7 messages (navsat and wind at 10 Hz, a plan per 20 s);
    # deliveries: 15.4 with every node on every topic, 14.4 without the controller's accel, 7.4
    # in one process where the recorder takes its copy from the publisher
    processes = message_pattern(hdi, NODE_NAMES, in_process=False)
    assert processes["publishes_per_step"] == pytest.approx(7.2005)
    assert processes["deliveries_per_step"] == pytest.approx(14.4005)
    assert message_pattern(hdi, NODE_NAMES, in_process=True)["deliveries_per_step"] == \
        pytest.approx(7.2)


@pytest.mark.serial                    # node processes
def test_the_floor_flies_the_graphs_message_pattern(tmp_path):
    """rclpy's floor (wires_bringup.floor, the reference of glue_ratio), in one process and as
    processes, publishes what the graph publishes in one process: per topic as many messages
    for as many steps, each data topic at the size of the graph's messages (read back from its
    bag by rosbags)."""
    scenario = _scenario("simulation.duration_s=2.95")   # the last step off navsat's 10 Hz
    graph = run_graph(scenario, nodes=NODE_NAMES, out_dir=tmp_path)
    floors = [run_graph(scenario, nodes=NODE_NAMES, floor=True, processes=processes,
                        out_dir=tmp_path / f"floor_{processes}") for processes in (False, True)]
    for floor in floors:
        assert (floor.terminated_reason, floor.steps) == ("duration", graph.steps)
        # a step the floor's plant re-sent (a message lost while the processes' readers were
        # still matching its writers, as the graph's plant does) goes out again, once per node
        retransmits = int(floor.diagnostics["plant"]["retransmits"])
        assert floor.message_counts.keys() == graph.message_counts.keys()
        for topic, count in graph.message_counts.items():
            assert count <= floor.message_counts[topic] <= count + retransmits, topic
    assert graph.steps == 295 and graph.message_counts[TOPICS["odometry"].name] == 296
    sizes = {}
    with Reader(tmp_path / "bag") as reader:
        for connection, _time, raw in reader.messages():
            sizes.setdefault(connection.topic, set()).add(len(raw))
    templates = message_templates()
    assert set(templates) == {key for key, topic in TOPICS.items()
                              if topic.name in sizes and not key.startswith("diagnostics")}
    for key, data in templates.items():
        assert sizes[TOPICS[key].name] == {len(data)}, key


def test_an_unanswered_floor_step_is_sent_again_once_then_ends_the_run(tmp_path):
    """The floor's plant keeps the plant's lockstep retry (wires_plant.plant_node): a step left
    unanswered for half of input_timeout_s goes out once more, and at input_timeout_s the run
    ends with the plant's error instead of waiting for ever (here nobody answers). 2 s: a
    loaded machine's poll timer cannot skip the half-way re-send."""
    run = run_graph(_scenario("simulation.input_timeout_s=2"), nodes=("plant",), floor=True,
                    out_dir=tmp_path)
    assert run.terminated_reason == "error: no surface_state stamped 0.000000 s within 2.0 s"
    assert run.steps == 0 and run.diagnostics["plant"]["retransmits"] == 1
    assert run.message_counts[TOPICS["odometry"].name] == 2


def test_a_floor_node_answers_a_repeated_step_again_once():
    """As a WIRES node (WiresNode.resend_answer): the repeats of the step answered last get
    that answer once more, a new step its own answer."""
    context = Context()
    rclpy.init(context=context)
    try:
        actuators = FloorActuators(_scenario(), context=context)
        sent = []
        actuators.send = lambda key, stamp_ns: sent.append((key, stamp_ns))
        receive, = (sub.callback for sub in actuators.subscriptions
                    if sub.topic_name == TOPICS["surface_command"].name)
        command = message_templates()["surface_command"]
        for stamp_s in (0, 0, 0, 1):
            struct.pack_into("<iI", command, 4, stamp_s, 0)
            receive(bytes(command))
        assert sent == [("surface_state", 0)] * 2 + [("surface_state", NS_PER_S)]
        actuators.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_node_command_lines_carry_the_scenario():
    scenario = _scenario("control.omega_hz=0.8")
    plant = node_command("plant", scenario, LOOP, None)
    assert plant[1:4] == ["--ros-args", "-p", f"scenario_file:={scenario.source}"]
    assert "overrides:=['control.omega_hz=0.8']" in plant
    assert any(arg.startswith("expected_endpoints:=['/clock:1:") for arg in plant)
    # the plant starts only once the harness reads its diagnostics (its last one ends the run):
    # the harness's reader, and its second subscription made once that reader has matched
    assert f"'{TOPICS['diagnostics_plant'].name}:0:2'" in plant[plant.index("-p", 5) + 1]
    controller = node_command("controller", scenario, LOOP, None)
    assert "wait_for_guidance:=false" in controller
    assert plant[0].endswith("lib/wires_plant/plant_node")
    # every node but the recorder knows the graph: its inputs wait for its outputs' readers
    assert any(f"'{TOPICS['diagnostics_control'].name}:0:1'" in arg for arg in controller)
    recorder = node_command("recorder", scenario, LOOP + ("recorder",), "bag")
    assert not any(arg.startswith("expected_endpoints") for arg in recorder)


def test_a_run_as_processes_expects_the_harness_and_the_recorder_to_read_each_diagnostics():
    scenario = _scenario()
    endpoints = process_endpoints(scenario, LOOP + ("recorder",))
    assert endpoints[TOPICS["diagnostics_plant"].name] == (0, 3)   # the observer twice
    assert endpoints[TOPICS["diagnostics_actuators"].name] == (0, 2)
    assert endpoints[TOPICS["surface_state"].name] == (1, 2)       # the plant, the recorder
    assert process_endpoints(scenario, LOOP)[TOPICS["diagnostics_plant"].name] == (0, 2)
    # a node restarted after the recorder was killed expects the readers still running only
    guidance = node_command("guidance", scenario, LOOP + ("guidance", "recorder"), "bag",
                            running=LOOP + ("guidance",))
    assert any(f"'{TOPICS['diagnostics_guidance'].name}:0:1'" in arg for arg in guidance)


def test_node_processes_get_the_run_domain_the_start_lock_and_the_fast_dds_profile(tmp_path):
    env = process_env(41, tmp_path / "start.lock")
    assert env["ROS_DOMAIN_ID"] == "41" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["WIRES_START_LOCK"] == str(tmp_path / "start.lock")
    assert env["WIRES_HARNESS_PID"] == str(os.getpid())      # they end with this process
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"]


def test_the_harness_has_fast_dds_announce_its_participants_through_start_up():
    """The harness's Fast DDS profile (this process's and the node processes'): initial
    announcements every 100 ms for 5 s, so that the node processes of a run, created over a few
    seconds, find each other without waiting for the periodic announcement, which comes every
    1 s instead of Fast DDS's 3 s (what a node restarted mid-flight waits for); Fast DDS reads
    it without a parser error (it reports one for a malformed file and goes on with defaults)."""
    xmlns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    discovery = ElementTree.parse(FASTDDS_PROFILE).find(".//p:discovery_config", xmlns)
    announcements = discovery.find("p:initialAnnouncements", xmlns)
    period_ns = int(announcements.find("p:period/p:nanosec", xmlns).text)
    assert period_ns == 100_000_000
    assert int(announcements.find("p:count", xmlns).text) * period_ns == 5 * NS_PER_S
    periodic = discovery.find("p:leaseAnnouncement", xmlns)
    assert int(periodic.find("p:sec", xmlns).text) * NS_PER_S + int(
        periodic.find("p:nanosec", xmlns).text) == NS_PER_S
    lease = DomainLease()
    try:
        env = {k: v for k, v in os.environ.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
        created = subprocess.run(
            [sys.executable, "-c", "import os, rclpy, wires_bringup.graph; "
             "print(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']); rclpy.init(); "
             "rclpy.create_node('profile_probe').destroy_node(); rclpy.shutdown()"],
            env=dict(env, ROS_DOMAIN_ID=str(lease.id)), capture_output=True, text=True,
            timeout=60)
    finally:
        lease.release()
    assert created.returncode == 0, created.stderr
    assert created.stdout.splitlines()[0] == str(FASTDDS_PROFILE)       # set by the harness
    assert "XMLPARSER" not in created.stdout + created.stderr


# a fresh process's node with a publisher and a subscriber of one topic: its mapped Fast DDS
# shared-memory segments (ports, segment) and the Fast DDS XML parser errors it printed
_SHARED_MEMORY_PROBE = """
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("transport_probe")
node.create_subscription(String, "/transport_probe", lambda msg: None, 10)
node.create_publisher(String, "/transport_probe", 10).publish(String(data="probe"))
rclpy.spin_once(node, timeout_sec=0.2)
maps = {line.split()[-1] for line in open("/proc/self/maps") if "/dev/shm/fastrtps" in line}
print(len(maps))
node.destroy_node()
rclpy.shutdown()
"""


def _shared_memory_segments(env) -> tuple:
    """(segments mapped, XML parser error printed) of the probe in a process with `env`."""
    lease = DomainLease()
    try:
        probe = subprocess.run([sys.executable, "-c", _SHARED_MEMORY_PROBE],
                               env=dict(env, ROS_DOMAIN_ID=str(lease.id)), capture_output=True,
                               text=True, timeout=60)
    finally:
        lease.release()
    assert probe.returncode == 0, probe.stderr
    return int(probe.stdout.split()[-1]), "XMLPARSER" in probe.stdout + probe.stderr


def test_the_node_processes_of_a_run_that_kills_one_use_no_shared_memory(tmp_path):
    """A process killed while it holds one of its Fast DDS shared-memory ports' locks can hang
    another's writer for ever (fastdds_loopback_udp.xml): the node processes of a run that kills
    get loopback UDP only. The probe maps shared-memory segments with the processes' usual
    environment and none with that one; the profile announces as the usual one."""
    usual = process_env(41, tmp_path / "start.lock")
    killing = process_env(41, tmp_path / "start.lock", shared_memory=False)
    assert killing["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert killing["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_LOOPBACK_UDP_PROFILE)
    assert _shared_memory_segments(usual)[0] > 0
    assert _shared_memory_segments(killing) == (0, False)
    xmlns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    first, second = (ElementTree.parse(path).find(".//p:discovery_config", xmlns)
                     for path in (FASTDDS_PROFILE, FASTDDS_LOOPBACK_UDP_PROFILE))
    first.tail = second.tail = None
    assert ElementTree.canonicalize(ElementTree.tostring(first), strip_text=True) == \
        ElementTree.canonicalize(ElementTree.tostring(second), strip_text=True)


def test_bad_node_sets_are_rejected():
    with pytest.raises(ValueError, match="include 'plant'"):
        run_graph(_scenario(), nodes=("actuators",))
    with pytest.raises(ValueError, match="distinct names"):
        run_graph(_scenario(), nodes=("plant", "autopilot"))
    with pytest.raises(ValueError, match="executor"):
        run_graph(_scenario("simulation.duration_s=0.1"), nodes=("plant",), executor="fast")


def test_domain_leases_are_exclusive():
    leases = [DomainLease() for _ in range(20)]     # held at once: all different
    ids = [lease.id for lease in leases]
    assert len(set(ids)) == 20 and all(1 <= i <= 100 for i in ids)
    for lease in leases:
        lease.release()


def test_a_domain_held_by_another_process_is_not_handed_out():
    holder = subprocess.Popen(
        [sys.executable, "-c", "from wires_bringup.graph import DomainLease; "
         "lease = DomainLease(); print(lease.id, flush=True); input()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        held = int(holder.stdout.readline())
        with pytest.raises(RuntimeError, match="unique ROS domain"):
            with domain_coordinator.domain_id(selector=lambda: held):
                pass
    finally:
        holder.communicate("\n", timeout=10)
    with domain_coordinator.domain_id(selector=lambda: held) as domain:   # free again
        assert domain == held


def test_missing_input_stops_the_run_naming_it():
    result = run_graph(_scenario("simulation.input_timeout_s=0.3"), nodes=("plant",))
    assert not result.ok
    assert result.terminated_reason.startswith("error: no surface_state stamped 0.000000 s")
    assert result.final_time_s == 0.0 and result.steps == 0


def test_terminal_altitude_until_and_the_single_threaded_executor():
    # the vehicle sinks about 12 m in the first second (20000 m start)
    low = run_graph(_scenario("simulation.terminal_altitude_m=19995"), nodes=LOOP,
                    executor="single")
    assert low.terminated_reason == "terminal_altitude"
    assert low.mode == "in-process (SingleThreadedExecutor)"
    assert low.diagnostics["plant"]["altitude_m"] <= 19995.0 < 20000.0
    assert 0.1 < low.final_time_s < 2.0
    seen = []
    stopped = run_graph(_scenario(), nodes=LOOP, until=lambda t, values: t >= 2.0,
                        progress=lambda t, h, values: seen.append((t, h)))
    assert stopped.terminated_reason == "until" and stopped.final_time_s == pytest.approx(2.0)
    assert [t for t, _ in seen] == [0.0, 1.0, 2.0]
    assert seen[0][1] == 20000.0 and seen[-1][1] < seen[0][1]
    timed = run_graph(_scenario(), nodes=LOOP, until=0.5)
    assert timed.terminated_reason == "duration" and timed.steps == 50


@pytest.mark.serial                # real time
def test_real_time_mode_runs_on_the_wall_clock():
    result = run_graph(_scenario("simulation.mode=realtime", "simulation.realtime_factor=4",
                                 "simulation.duration_s=1.0"), nodes=LOOP)
    assert result.ok and result.steps == 100
    # 1 s of flight at 4x real time takes about 0.25 s of wall time, never less
    assert result.wall_time_s >= 0.2
    actuators = result.diagnostics["actuators"]
    assert actuators["surface_command.received"] > 50         # the loop kept up most steps


@pytest.mark.serial                # real time
def test_real_time_guidance_replans_without_blocking_the_command_stream():
    result = run_graph(_scenario("simulation.mode=realtime", "simulation.realtime_factor=2",
                                 "simulation.duration_s=2.0"), nodes=LOOP + ("guidance",))
    assert result.ok and result.steps == 200
    guidance = result.diagnostics["guidance"]
    assert guidance["replans"] >= 1 and guidance["replan_wall_time_s"] > 0.05
    # a blocking 0.05+ s re-plan at 200 steps/s wall would drop commands (queue depth 10)
    commands = result.message_counts[TOPICS["attitude_command"].name]
    assert commands >= 0.95 * result.steps
