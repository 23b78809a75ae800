"""The harness: run a set of WIRES nodes in one process (one executor) or as separate processes.

    result = run_graph(scenario, nodes=("plant", "actuators", "controller"), processes=False)

Every run uses its own ROS domain (`DomainLease`: reserved per machine) and
ROS_AUTOMATIC_DISCOVERY_RANGE = LOCALHOST, so parallel runs never cross-talk. The plant starts
once every expected endpoint of the node set is discovered (WIRING), then the lockstep
handshake drives the run; the run ends when the plant finishes (terminal altitude, duration,
error) or `until` says so. The node processes start at once; the plant's start also waits for
the harness's go (its reader of the plant's diagnostics matched, _Observer.confirm_plant), and
every other node but the recorder subscribes to its inputs only once its own outputs reach
their readers (the recorder's and the harness's included: `process_endpoints`,
wires_msgs.node_base); the node processes create their DDS participants one at a time (the
run's start lock).
A multi-process run can kill, stop and restart node processes mid-flight: `events` is a list
of NodeEvent(time_s, action, node) (or plain tuples), applied when the plant's diagnostics first
report a simulation time >= time_s (so their resolution is simulation.diagnostics_period_s);
actions: "kill" (SIGKILL, a crash: no last diagnostics, an open recording stays unclosed),
"stop" (SIGINT, a clean exit) and "start" (the same command line again, log appended).
In-process runs use rclpy.experimental.EventsExecutor (executor="events", default) or the
SingleThreadedExecutor (executor="single"). Separate processes run the packages' console
scripts from the venv (`<prefix>/lib/<package>/<executable> --ros-args -p scenario_file:=...`).
In one process, `bag=False` runs no recorder node and writes no bag: what the recorder would
take (every node's tap) becomes the run's recording in memory (wires_msgs.recording), and the
RunResult's `write_bag(bag_dir)` writes its bag from those messages after the flight (every
node's messages; no recorder diagnostics: no recorder ran).
"""
from __future__ import annotations

import functools
import gc
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import domain_coordinator
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.task import Future

from wires_control.controller_loop import ACCEL_LAWS
from wires_guidance.guidance_loop import reads_accel as guidance_reads_accel
from wires_msgs.contract import TOPICS, decode_diagnostics, qos_profile
from wires_msgs.node_base import WiresNode
from wires_msgs.recorder import bag_of_sent
from wires_msgs.recording import recording_of_taps
from wires_msgs.scenario import Scenario, load_scenario
from wires_msgs.timebase import seconds_to_ns
from wires_bringup.run_result import RunResult

NODE_NAMES = ("plant", "actuators", "controller", "guidance", "recorder")
_DATA_TOPICS = tuple(k for k in TOPICS if not k.startswith("diagnostics_"))
# Contract topic keys each node publishes and subscribes (what the plant waits for at start),
# for every law and layout; `wiring(scenario, in_process)` is what a run of a scenario uses.
WIRING = {
    "plant": (("clock", "odometry", "navsat", "accel", "air_data", "wind"), ("surface_state",)),
    "actuators": (("surface_state",), ("surface_command",)),
    "controller": (("surface_command",), ("odometry", "air_data", "accel", "attitude_command")),
    "guidance": (("attitude_command", "plan"), ("odometry", "navsat", "air_data", "wind", "accel")),
    "recorder": ((), _DATA_TOPICS),
}
EXECUTABLES = {"plant": ("wires_plant", "plant_node"),
               "actuators": ("wires_control", "actuators_node"),
               "controller": ("wires_control", "controller_node"),
               "guidance": ("wires_guidance", "guidance_node"),
               "recorder": ("wires_msgs", "recorder_node")}
PROCESS_START_DELAY_S = 0.5   # wall time the plant waits after discovery for the others to match
DISCOVERY_TIMEOUT_S = 20.0  # wall time for a node process to appear in the graph
DRAIN_S = 0.3            # wall time to let the last messages reach the recorder
STOP_TIMEOUT_S = 10.0    # wall time a node process gets to exit after SIGINT
PLANT_SILENCE_S = 60.0   # wall time without news of the plant after which it is taken as hung
START_LOCK = "start.lock"  # (in the run's log folder while it runs) see node_process.participant_start
_run_counter = itertools.count()
# Fast DDS's start-up discovery of this process's participants and of the node processes'
# (announcing for 5 s: see the file); set before any participant exists (Fast DDS reads it once
# per process). A profile file the user has set wins.
FASTDDS_PROFILE = Path(__file__).parent / "data" / "fastdds_profile.xml"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
# the node processes' profile in a run that kills one: loopback UDP, no shared memory (see it)
FASTDDS_LOOPBACK_UDP_PROFILE = FASTDDS_PROFILE.with_name("fastdds_loopback_udp.xml")


EVENT_ACTIONS = ("kill", "stop", "start")


@dataclass(frozen=True)
class NodeEvent:
    """Act on one node process when the plant reaches simulation time `time_s` [s] and, when
    given, `when(time_s, values)` (the plant's diagnostics) holds: a step that must wait for
    the flight to be in some state, e.g. a restarted node to be flying again, whatever its
    start-up took in wall time. Events act in order: one waits for those before it."""
    time_s: float
    action: str          # one of EVENT_ACTIONS
    node: str
    when: object = None  # callable(time_s, values) -> bool, or None


def check_events(events, nodes) -> list:
    """NodeEvents (from NodeEvent or (time_s, action, node) tuples) sorted by time; every event
    must act on a running node (kill/stop) or a stopped one (start), never on the plant."""
    parsed = []
    for event in events:
        if not isinstance(event, NodeEvent):
            if not isinstance(event, (tuple, list)) or len(event) != 3:
                raise ValueError(f"events: {event!r} is not (time_s, action, node)")
            event = NodeEvent(*event)
        if event.when is not None and not callable(event.when):
            raise ValueError(f"events: {event}: when must be callable(time_s, values)")
        where = f"events: {event}"
        if isinstance(event.time_s, bool) or not isinstance(event.time_s, (int, float)) \
                or not 0.0 <= event.time_s < float("inf"):
            raise ValueError(f"{where}: time_s must be a number >= 0 s")
        if event.action not in EVENT_ACTIONS:
            raise ValueError(f"{where}: action not one of {list(EVENT_ACTIONS)}")
        if event.node not in nodes or event.node == "plant":
            raise ValueError(f"{where}: node must be one of {[n for n in nodes if n != 'plant']}")
        parsed.append(event)
    parsed.sort(key=lambda e: e.time_s)
    running = set(nodes)
    for event in parsed:
        where = f"events: {event}"
        if event.action == "start":
            if event.node in running:
                raise ValueError(f"{where}: {event.node} is already running")
            if event.node == "recorder":
                raise ValueError(f"{where}: a restarted recorder would overwrite the bag")
            running.add(event.node)
        else:
            if event.node not in running:
                raise ValueError(f"{where}: {event.node} is not running")
            running.discard(event.node)
    return parsed


class DomainLease:
    """A ROS domain (1..100) reserved for one run on this machine with PyPI's
    `domain_coordinator` (the reservation launch_testing uses: a TCP port bound per domain, held
    until released and freed by the kernel when the process dies), so WIRES runs, campaigns,
    tests and other ROS tools on this host never share one; released by `release()`."""

    def __init__(self):
        tries = itertools.count(os.getpid() * 7 + next(_run_counter) * 13)  # spread first tries
        self._reservation = domain_coordinator.domain_id(selector=lambda: 1 + next(tries) % 100)
        self.id = self._reservation.__enter__()

    def release(self):
        if self._reservation is not None:
            self._reservation.__exit__(None, None, None)
            self._reservation = None

    def __enter__(self):
        return self.id

    def __exit__(self, *exc):
        self.release()


def expected_endpoints(nodes, extra_subscribers=(), wires=WIRING) -> dict:
    """{topic name: (publishers, subscribers)} of the data topics used by the node set (under
    the wiring `wires`, default WIRING)."""
    counts = _topic_counts(nodes, wires, extra_subscribers)
    return {TOPICS[key].name: value for key, value in counts.items() if value[0] or value[1]}


def process_endpoints(scenario, nodes) -> dict:
    """expected_endpoints of a run as processes: the data topics (wiring), and every node's
    diagnostics, read by the harness's observer and the recorder. The observer reads the
    plant's twice: the plant's last diagnostics (its terminated_reason) must reach it even when
    a short run ends within a second; a writer can match a reader seconds before that reader
    matches it (and a volatile reader drops what came before), so the second subscription is
    its go, made once the first has matched the plant's writer (_Observer.confirm_plant)."""
    diagnostics = [key for key in TOPICS if key.startswith("diagnostics_")]
    readers = diagnostics * (2 if "recorder" in nodes else 1) + ["diagnostics_plant"]
    return expected_endpoints(nodes, extra_subscribers=readers,
                              wires=wiring(scenario, in_process=False))


def _topic_counts(nodes, wires, extra_subscribers=()) -> dict:
    """{topic key: (publishers, subscribers)} of the node set's data topics under `wires`."""
    counts = {}
    for node in nodes:
        publishes, subscribes = wires[node]
        for key in publishes:
            pubs, subs = counts.get(key, (0, 0))
            counts[key] = (pubs + 1, subs)
        for key in subscribes:
            pubs, subs = counts.get(key, (0, 0))
            counts[key] = (pubs, subs + 1)
    for key in extra_subscribers:
        pubs, subs = counts.get(key, (0, 0))
        counts[key] = (pubs, subs + 1)
    return counts


def wiring(scenario, in_process: bool) -> dict:
    """WIRING of a run: the controller reads accel with laws `sas` and `indi` only
    (ControllerLoop.reads_accel), the guidance with its polar estimate only
    (guidance_loop.reads_accel); in one process the recorder takes every message from its
    publisher (WiresNode.tap) and subscribes to nothing."""
    result = dict(WIRING)
    for node, reads in (("controller", scenario.control.law in ACCEL_LAWS),
                        ("guidance", guidance_reads_accel(scenario))):
        if not reads:
            publishes, subscribes = WIRING[node]
            result[node] = (publishes, tuple(k for k in subscribes if k != "accel"))
    if in_process:
        result["recorder"] = ((), ())
    return result


def message_pattern(scenario, nodes, in_process: bool) -> dict:
    """Data-topic messages published and delivered (to each subscriber, the recorder included)
    per loop step by the node set, on average over a flight (sampled topics at their rate,
    plans at the re-plan period; the diagnostics, one per node and second, aside)."""
    from wires_msgs.scenario import sample_steps
    every = sample_steps(scenario)
    rate = {key: 1.0 / every.get(key, 1) for key in _DATA_TOPICS}
    rate["plan"] = 1.0 / (scenario.guidance.replan_period_s * scenario.simulation.loop_rate_hz)
    publishes = deliveries = 0.0
    for key, (pubs, subs) in _topic_counts(nodes, wiring(scenario, in_process)).items():
        publishes += pubs * rate[key]
        deliveries += pubs * subs * rate[key]
    return {"publishes_per_step": publishes, "deliveries_per_step": deliveries}


def _check_nodes(nodes) -> tuple:
    nodes = tuple(nodes)
    unknown = [n for n in nodes if n not in NODE_NAMES]
    if unknown or "plant" not in nodes or len(set(nodes)) != len(nodes):
        raise ValueError(f"nodes: {list(nodes)} must be distinct names from {list(NODE_NAMES)} "
                         "and include 'plant'")
    return nodes


def _until_time(until) -> float | None:
    return float(until) if isinstance(until, (int, float)) else None


def _progress_values(values: dict) -> dict:
    """Diagnostics values (text over the wire) back to numbers where they are numbers."""
    result = {}
    for key, value in values.items():
        try:
            result[key] = float(value)
        except (TypeError, ValueError):
            result[key] = value
    return result


# ---------------------------------------------------------------- in one process

def _make_node(name, scenario, context, nodes, bag_dir, floor=False):
    """A node of an in-process run (its recorder is fed by the others' taps)."""
    endpoints = expected_endpoints(nodes, wires=wiring(scenario, in_process=True))
    if floor:
        from wires_bringup.floor import NODES
        if name == "plant":
            return NODES[name](scenario=scenario, context=context, expected_endpoints=endpoints)
        if name == "recorder":
            return NODES[name](context=context, subscribe=False)
        return NODES[name](scenario=scenario, context=context)
    if name == "plant":
        from wires_plant.plant_node import PlantNode
        return PlantNode(scenario=scenario, context=context, expected_endpoints=endpoints)
    if name == "actuators":
        from wires_control.actuators_node import ActuatorsNode
        return ActuatorsNode(scenario=scenario, context=context)
    if name == "controller":
        from wires_control.controller_node import ControllerNode
        return ControllerNode(scenario=scenario, context=context,
                              wait_for_guidance="guidance" in nodes)
    if name == "guidance":
        from wires_guidance.guidance_node import GuidanceNode
        return GuidanceNode(scenario=scenario, context=context)
    from wires_msgs.recorder_node import RecorderNode
    return RecorderNode(output_dir=str(bag_dir), scenario=scenario, context=context,
                        subscribe=False)


def _all_matched(created, endpoints) -> bool:
    """Every contract publisher of the in-process nodes reaches its expected subscribers (the
    recorder publishes no contract topic)."""
    return all(node.publishers_matched(endpoints) for node in created.values()
               if isinstance(node, WiresNode))


def _make_executor(kind: str, context):
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context), "EventsExecutor"
    if kind == "single":
        return SingleThreadedExecutor(context=context), "SingleThreadedExecutor"
    raise ValueError(f"executor: {kind!r} not one of ['events', 'single']")


def _drain(executor, created) -> bool:
    """Run the events still queued after the plant's end until every node that answers the
    plant's steps has answered its last one (so that the recorder holds the flight's last
    messages), at most DRAIN_S (a run that ended on an error, the floor's nodes); whether they
    all answered."""
    plant = created["plant"]
    answering = [node for node in created.values()
                 if isinstance(node, WiresNode) and node is not plant]

    def answered():
        return all(node.answered_ns == plant.stamp_ns for node in answering)
    end = time.monotonic() + DRAIN_S
    while time.monotonic() < end and not answered():
        executor.spin_once(timeout_sec=0.02)
    return answered()


def _run_in_process(scenario, nodes, bag_dir, progress, until, executor_kind, domain_id,
                    floor=False, taps=None):
    """taps: a list (no recorder node) that takes every node's messages as the recorder
    would; the RunResult's recording is built from it."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    created = {}
    try:
        executor, executor_name = _make_executor(executor_kind, context)
        for name in nodes:
            created[name] = _make_node(name, scenario, context, nodes, bag_dir, floor)
            executor.add_node(created[name])
        # one process: the recorder (or the taps list) takes each message as sent
        tap = created["recorder"].tap if "recorder" in created else (
            None if taps is None else taps.append)
        for node in created.values():
            if isinstance(node, WiresNode):
                node.tap = tap
        gc.freeze()     # the set-up's objects are never scanned again by the cyclic collector
        plant = created["plant"]
        plant.ready_check = functools.partial(_all_matched, created, expected_endpoints(
            nodes, wires=wiring(scenario, in_process=True)))
        until_s = _until_time(until)
        if until_s is not None:
            plant.loop.end_ns = min(plant.loop.end_ns, seconds_to_ns(until_s))
        done = Future()
        clock = {}

        def on_progress(node):
            clock.setdefault("start", (time.perf_counter(), time.process_time()))
            values = node.diagnostic_values()
            if progress is not None:
                progress(values["time_s"], values.get("altitude_m", float("nan")), values)
            if callable(until) and until(values["time_s"], values):
                node.finish("until")

        def on_finish(node):
            clock["end"] = (time.perf_counter(), time.process_time())
            done.set_result(node.terminated_reason)

        plant.on_progress, plant.on_finish = on_progress, on_finish
        while not done.done():      # EventsExecutor runs no timers when given no timeout
            executor.spin_until_future_complete(done, timeout_sec=1.0)
        if _drain(executor, created):   # the wall time holds the last step's answers, as the
            clock["end"] = (time.perf_counter(), time.process_time())   # bare loop's does
        reason = plant.terminated_reason
        if reason.startswith("error: no surface_state"):
            waiting = {n: node.waiting_for(plant.stamp_ns) for n, node in created.items()
                       if hasattr(node, "waiting_for") and node.waiting_for(plant.stamp_ns)}
            if waiting:
                reason += f"; waiting for inputs: {waiting}"
        counts = {}
        for node in created.values():
            for key, n in getattr(node, "published", {}).items():
                counts[TOPICS[key].name] = counts.get(TOPICS[key].name, 0) + n
        diagnostics = {name: node.health() for name, node in created.items()
                       if hasattr(node, "health")}
        return RunResult(final_time_s=plant.stamp_ns * 1e-9, terminated_reason=reason,
                         message_counts=counts,
                         wall_time_s=clock.get("end", (0.0,))[0] - clock.get("start", (0.0,))[0],
                         cpu_time_s=clock.get("end", (0, 0.0))[1] - clock.get("start", (0, 0.0))[1],
                         steps=plant.k, domain_id=domain_id,
                         mode=f"in-process ({executor_name})", diagnostics=diagnostics,
                         bag_dir=str(bag_dir) if "recorder" in nodes and not floor else "",
                         recording=None if taps is None else recording_of_taps(taps),
                         write_bag=None if taps is None else functools.partial(
                             bag_of_sent, scenario=scenario, messages=taps))
    finally:
        for node in created.values():
            node.destroy_node()
        rclpy.shutdown(context=context)


# ---------------------------------------------------------------- separate processes

def executable(name: str) -> Path:
    """The console script of a node in this environment (<prefix>/lib/<package>/<exe>)."""
    package, exe = EXECUTABLES[name]
    path = Path(sys.prefix) / "lib" / package / exe
    if not path.exists():
        raise FileNotFoundError(f"{name}: console script {path} not found (run ./scripts/setup)")
    return path


def _yaml_list(items) -> str:
    return "[" + ", ".join("'" + str(i).replace("'", "''") + "'" for i in items) + "]"


def node_command(name, scenario: Scenario, nodes, bag_dir, extra_overrides=(),
                 floor=False, running=None) -> list:
    """Command line of one node process (floor: its floor node, wires_bringup.floor); running:
    the nodes whose readers it expects (default `nodes`; a node restarted mid-flight, the
    processes alive then)."""
    program = ([sys.executable, "-m", "wires_bringup.floor", name] if floor
               else [str(executable(name))])
    command = program + ["--ros-args", "-p", f"scenario_file:={scenario.source}"]
    overrides = list(scenario.overrides) + list(extra_overrides)
    if overrides:
        command += ["-p", f"overrides:={_yaml_list(overrides)}"]
    if name == "recorder":
        return command + ["-p", f"output_dir:={bag_dir}"]
    # the plant starts once every endpoint is there, the others subscribe to their inputs once
    # their outputs reach their readers (wires_msgs.node_base)
    command += ["-p", "expected_endpoints:=" + _yaml_list(
        f"{topic}:{p}:{s}"
        for topic, (p, s) in process_endpoints(scenario, running or nodes).items())]
    if name == "plant":
        command += ["-p", f"start_delay_s:={PROCESS_START_DELAY_S}"]
    if name == "controller":
        command += ["-p", f"wait_for_guidance:={'true' if 'guidance' in nodes else 'false'}"]
    return command


class _Observer(Node):
    """The harness's view of a multi-process run: the nodes' diagnostics (plant progress and
    the final published-message counters each node sends when it stops)."""

    def __init__(self, context):
        super().__init__("wires_harness", context=context)
        self.health = {}                 # node name -> last diagnostics values
        self.finished_values = None
        # DDS source timestamps [ns] of the plant's first diagnostics and of its finished one
        self.plant_first_ns = self.plant_last_ns = None
        self._diagnostics = {key: self.create_subscription(
            topic.msg_type, topic.name, self._receive, qos_profile(topic))
            for key, topic in TOPICS.items() if key.startswith("diagnostics_")}
        self._plant_go = None

    def confirm_plant(self, executor, process):
        """Spin until this observer's reader has matched the plant's diagnostics writer (at
        most DISCOVERY_TIMEOUT_S, while the plant runs), then give the plant its go: a second
        subscription to its diagnostics, the last subscriber its start waits for."""
        subscription = self._diagnostics["diagnostics_plant"]
        deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
        while (subscription.get_publisher_count() < 1 and time.monotonic() < deadline
               and process.poll() is None):
            executor.spin_once(timeout_sec=0.02)
        if self._plant_go is None:
            topic = TOPICS["diagnostics_plant"]
            self._plant_go = self.create_subscription(topic.msg_type, topic.name,
                                                      lambda msg: None, qos_profile(topic))

    def plant_wall_time_s(self) -> float:
        """Wall time [s] between the plant's first diagnostics received and its finished one, by
        when the plant sent them (however late they were read); 0 with fewer than two."""
        if self.plant_first_ns is None:
            return 0.0
        return (self.plant_last_ns - self.plant_first_ns) * 1e-9

    @property
    def plant(self) -> dict:
        return self.health.get("plant", {})

    def _receive(self, msg, info):
        for name, values in decode_diagnostics(msg).items():
            values = _progress_values(values)
            self.health[name.split("/", 1)[-1]] = values
            if name == "wires/plant" and self.finished_values is None:
                self.plant_last_ns = info["source_timestamp"]
                self.plant_first_ns = self.plant_first_ns or self.plant_last_ns
            if name == "wires/plant" and values.get("finished") == "True":
                self.finished_values = values

    def message_counts(self) -> dict:
        counts = {}
        for values in self.health.values():
            for key, value in values.items():
                if key.startswith("published."):
                    name = TOPICS[key.split(".", 1)[1]].name
                    counts[name] = counts.get(name, 0) + int(value)
        return counts


def process_env(domain_id: int, start_lock: Path, shared_memory: bool = True) -> dict:
    """The environment of a run's node processes: this one's (the Fast DDS profile included),
    the run's domain, localhost discovery, and the start lock under which they create their DDS
    participants one at a time (wires_msgs.node_process.participant_start); this process's pid, so
    that they end with it (node_process.exit_with_harness: the harness starts them from the thread
    that runs the flight, which the kernel takes as their parent).

    shared_memory=False (a run with node events: a kill, or a stop that can end in one): Fast
    DDS over loopback UDP only, through FASTDDS_LOOPBACK_UDP_PROFILE, which replaces any other
    profile (its discovery confined to 127.0.0.1 as localhost discovery is; that range would
    have rmw_fastrtps add shared memory again)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               WIRES_START_LOCK=str(start_lock), WIRES_HARNESS_PID=str(os.getpid()))
    if not shared_memory:
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT",
                   FASTRTPS_DEFAULT_PROFILES_FILE=str(FASTDDS_LOOPBACK_UDP_PROFILE))
    return env


def _run_processes(scenario, nodes, bag_dir, progress, until, domain_id, log_dir, events=(),
                   floor=False):
    log_dir.mkdir(parents=True, exist_ok=True)
    start_lock = log_dir / START_LOCK
    # a killed process can leave a shared-memory port locked for ever: none in a run with events
    # (a kill, or a stop that ends in one after STOP_TIMEOUT_S)
    env = process_env(domain_id, start_lock, shared_memory=not events)
    until_s = _until_time(until)
    extra = [f"simulation.duration_s={until_s}"] if until_s is not None else []
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    observer = _Observer(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(observer)
    processes, logs = {}, {}
    pending, applied = list(events), []

    def launch(name):
        restart = name in logs
        # a restarted node expects the readers of the processes alive (a killed one's are gone)
        running = tuple(n for n in nodes if n == name or processes[n].poll() is None) \
            if restart else nodes
        logs[name] = open(log_dir / f"{name}.log", "a" if restart else "w")
        processes[name] = subprocess.Popen(
            node_command(name, scenario, nodes, bag_dir, extra, floor, running), env=env,
            stdout=logs[name], stderr=subprocess.STDOUT)

    try:
        # all at once; the plant waits for its endpoints, then for the harness's go
        for name in nodes:
            launch(name)
        for name in nodes:
            _wait_discovered(observer, executor, name, processes[name])
        observer.confirm_plant(executor, processes["plant"])
        for name in nodes:      # (a short run's plant may be done already)
            code = processes[name].poll()
            if code is not None and not (name == "plant" and code == 0):
                raise RuntimeError(f"{name} exited at start-up with code "
                                   f"{processes[name].returncode} (log {log_dir / (name + '.log')})")
        last_progress, heard = -1.0, time.monotonic()
        plant = processes["plant"]
        silence_s = plant_silence_s(scenario)
        hung = ""
        while plant.poll() is None:
            executor.spin_once(timeout_sec=0.05)
            values = observer.plant
            if values and values.get("time_s", -1.0) > last_progress:
                last_progress, heard = values["time_s"], time.monotonic()
                while pending and pending[0].time_s <= last_progress and (
                        pending[0].when is None or pending[0].when(last_progress, values)):
                    applied.append(_apply_event(pending.pop(0), last_progress, processes,
                                                logs, launch))
                if progress is not None:
                    progress(values["time_s"], values.get("altitude_m", float("nan")), values)
                if callable(until) and until(values["time_s"], values):
                    plant.send_signal(signal.SIGINT)
            elif time.monotonic() - heard > silence_s and plant.poll() is None:
                hung = (f"error: the plant process sent no progress for {silence_s:g} s of wall "
                        f"time (taken as hung and killed at t = {max(last_progress, 0.0):.3f} s)")
                plant.kill()
                plant.wait()
        alive = {name: p.poll() is None for name, p in processes.items() if name != "plant"}
        _stop(processes, executor)
        drain_end = time.monotonic() + DRAIN_S
        while time.monotonic() < drain_end:
            executor.spin_once(timeout_sec=0.02)
        final = observer.finished_values or observer.plant
        reason = hung or (final.get("terminated_reason", "") if final else "")
        if not reason:
            reason = "until" if callable(until) else (
                f"error: plant exited with code {plant.returncode} "
                f"(log {log_dir / 'plant.log'})")
        return RunResult(
            final_time_s=float(final.get("time_s", 0.0)) if final else 0.0,
            terminated_reason=str(reason), message_counts=observer.message_counts(),
            wall_time_s=observer.plant_wall_time_s(),
            steps=int(final.get("step", 0)) if final else 0, domain_id=domain_id,
            mode="processes", diagnostics={**observer.health, "plant": final or {}},
            bag_dir=str(bag_dir) if "recorder" in nodes and not floor else "", events=applied,
            alive_at_end=alive)
    finally:
        _stop(processes, executor)
        for log in logs.values():
            log.close()
        start_lock.unlink(missing_ok=True)
        observer.destroy_node()
        rclpy.shutdown(context=context)


def plant_silence_s(scenario) -> float:
    """Wall time without news of the plant (its diagnostics' simulation time moving on) after
    which a run as processes takes the plant as hung (a Fast DDS call that never returns): it is
    killed and the run ends with an error. The largest of PLANT_SILENCE_S, three of the plant's
    lockstep input timeouts and ten diagnostics periods (in wall time at the real-time factor;
    lockstep at a quarter of real time or faster)."""
    simulation = scenario.simulation
    speed = simulation.realtime_factor if simulation.mode == "realtime" else 0.25
    return max(PLANT_SILENCE_S, 3.0 * simulation.input_timeout_s,
               10.0 * simulation.diagnostics_period_s / speed)


def _apply_event(event, time_s, processes, logs, launch) -> dict:
    """Kill, stop or start one node process; returns what was done (for RunResult.events)."""
    record = {"time_s": time_s, "action": event.action, "node": event.node,
              "requested_time_s": event.time_s}
    process = processes[event.node]
    logs[event.node].flush()
    if event.action == "start":
        logs[event.node].write(f"\n--- restarted by the harness at t = {time_s:.3f} s ---\n")
        logs[event.node].flush()
        launch(event.node)
        record["pid"] = processes[event.node].pid
        return record
    record["pid"] = process.pid
    if process.poll() is None:
        process.send_signal(signal.SIGKILL if event.action == "kill" else signal.SIGINT)
        try:
            record["returncode"] = process.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            record["returncode"] = process.wait()
    else:
        record["returncode"] = process.returncode     # it had already exited
    return record


def _wait_discovered(observer, executor, name, process):
    """Spin until the observer sees node `name` (its process alive) or DISCOVERY_TIMEOUT_S."""
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    while time.monotonic() < deadline and process.poll() is None:
        if name in observer.get_node_names():
            return
        executor.spin_once(timeout_sec=0.02)


def _stop(processes, executor):
    """SIGINT every node process still running (they send a last diagnostics and exit), spinning
    the observer meanwhile; kill what is left after STOP_TIMEOUT_S."""
    for process in processes.values():
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + STOP_TIMEOUT_S
    while any(p.poll() is None for p in processes.values()) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    for process in processes.values():
        if process.poll() is None:
            process.kill()
            process.wait()


# ---------------------------------------------------------------- entry point

def run_graph(scenario=None, nodes=("plant", "actuators", "controller"), processes=False,
              out_dir=None, progress=None, until=None, executor="events",
              domain_id=None, events=(), floor=False, bag=True) -> RunResult:
    """Run the node set on a scenario (a Scenario, a path, or None for the default).

    progress(time_s, altitude_m, values) is called about once per simulated second (values: the
    plant's diagnostics); `until` is a stop time [s] or a predicate until(time_s, values).
    out_dir holds the bag (`bag/`, when the recorder runs) and the node logs (processes); when
    None and either is written, a new temporary folder (wires_run_*) that the caller removes.
    events: NodeEvents (kill / stop / start a node process mid-flight), processes only.
    floor: the floor nodes instead (wires_bringup.floor: rclpy's cost of the same message
    pattern, callbacks that only answer; the plant steps for simulation.duration_s).
    bag: False, in one process with the recorder among the nodes: no recorder node and no
    bag; the RunResult's `recording` holds what the recorder would have taken, and its
    `write_bag(bag_dir)` writes the bag of those messages.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    nodes = _check_nodes(nodes)
    events = check_events(events, nodes)
    if events and not processes:
        raise ValueError("events: node processes can only be killed or restarted with "
                         "processes=True")
    taps = None
    if not bag and "recorder" in nodes:
        if processes or floor:
            raise ValueError("bag=False: in one process only, not the floor (a recorder "
                             "process is its bag's writer)")
        nodes, taps = tuple(n for n in nodes if n != "recorder"), []
    lease = DomainLease() if domain_id is None else None
    domain_id = lease.id if lease else int(domain_id)
    if out_dir is None and (processes or ("recorder" in nodes and not floor)):
        out_dir = tempfile.mkdtemp(prefix="wires_run_")
    base = Path(out_dir) if out_dir else None
    bag_dir = base / "bag" if base else None
    try:
        if processes:
            return _run_processes(scenario, nodes, bag_dir, progress, until, domain_id,
                                  base / "logs", events, floor)
        return _run_in_process(scenario, nodes, bag_dir, progress, until, executor, domain_id,
                               floor, taps)
    finally:
        if lease:
            lease.release()
