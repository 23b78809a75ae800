"""The node graph in lockstep: plant + actuators + controller (+ recorder) in one process and as
separate processes; every step is answered at its own stamp and runs are reproducible."""
from pathlib import Path

import numpy as np
import pytest

from wires_bringup.graph import run_graph
from wires_control.configure import servo_bank
from wires_msgs.contract import TOPICS
from wires_msgs.recorder import read_messages_tolerant
from wires_msgs.scenario import load_scenario
from wires_msgs.timebase import NS_PER_S

from rclpy.serialization import deserialize_message

LOOP = ("plant", "actuators", "controller")
GRAPH = LOOP + ("guidance", "recorder")
# diagnostics that carry wall-clock values (replan time, recorder flush state)
WALL_CLOCK_TOPICS = {TOPICS["diagnostics_recorder"].name, TOPICS["diagnostics_guidance"].name}
DATA_TOPICS = [t.name for key, t in TOPICS.items() if not key.startswith("diagnostics")]
SAMPLE_EVERY = {"navsat": 10, "wind": 10}     # default 10 Hz samples of the 100 Hz loop


def _scenario(duration_s, *overrides):
    return load_scenario(None, [f"simulation.duration_s={duration_s}", *overrides])


def _bag(result):
    bag = Path(result.bag_dir)
    _, channels, messages, _, _ = read_messages_tolerant(bag / f"{bag.name}_0.mcap")
    by_topic = {}
    for message in messages:
        by_topic.setdefault(channels[message.channel_id].topic, []).append(
            (message.log_time, bytes(message.data)))
    return by_topic


def _stamps(records):
    return np.array([t for t, _ in records], dtype=np.int64)


@pytest.fixture(scope="module")
def two_recorded_runs(tmp_path_factory):
    scenario = _scenario(3.0)
    return [run_graph(scenario, nodes=GRAPH,
                      out_dir=tmp_path_factory.mktemp(f"run{i}")) for i in range(2)]


def test_every_step_is_answered_at_its_own_stamp(two_recorded_runs):
    result = two_recorded_runs[0]
    assert result.ok and result.terminated_reason == "duration"
    steps = 300                                        # 3 s at 100 Hz
    assert result.steps == steps and result.final_time_s == pytest.approx(3.0, abs=1e-12)
    bag = _bag(result)
    expected = np.arange(steps + 1, dtype=np.int64) * (NS_PER_S // 100)
    sampled = {TOPICS[key].name: every for key, every in SAMPLE_EVERY.items()}
    for topic in DATA_TOPICS:
        if topic == TOPICS["plan"].name:                 # one plan at t = 0 (replan every 20 s)
            assert _stamps(bag[topic]).tolist() == [0], topic
            continue
        # navsat and wind at 10 Hz: every 10th step (step 300, the last, is one of them)
        every = sampled.get(topic, 1)
        assert np.array_equal(_stamps(bag[topic]), expected[::every]), topic
    for name in ("/clock", "/wires/plant/odometry", "/wires/guidance/attitude_command",
                 "/wires/control/surface_command", "/wires/actuators/surface_state"):
        assert result.message_counts[name] == steps + 1
    for name, diagnostics in result.diagnostics.items():
        for key, value in diagnostics.items():
            if key.endswith((".rejected", ".duplicates")):
                assert value == 0, (name, key)
    controller = result.diagnostics["controller"]
    assert controller["safe_command_steps"] == 0 and controller["steps"] == steps + 1
    assert result.diagnostics["guidance"]["replans"] == 1


def test_surface_state_answers_the_command_of_the_step_before(two_recorded_runs):
    """Zero-order hold: the state at t_k+1 is the servo model driven by the command of t_k."""
    bag = _bag(two_recorded_runs[0])
    ss_type = TOPICS["surface_state"].msg_type
    cmd_type = TOPICS["surface_command"].msg_type
    states = [deserialize_message(d, ss_type) for _, d in bag["/wires/actuators/surface_state"]]
    commands = [deserialize_message(d, cmd_type) for _, d in bag["/wires/control/surface_command"]]
    servos = servo_bank(_scenario(3.0))
    for state, command in zip(states, commands):
        reference = servos.state
        assert np.allclose(state.position, reference.position, rtol=0, atol=1e-15)
        assert np.allclose(state.velocity, reference.rate, rtol=0, atol=1e-12)
        servos.step(0.01, np.array(command.position))
    position = np.array([s.position for s in states])
    assert np.ptp(position[:, 0]) > np.radians(5.0)       # the surfaces did move


def test_two_runs_give_identical_payloads(two_recorded_runs):
    first, second = (_bag(r) for r in two_recorded_runs)
    topics = [t for t in first if t not in WALL_CLOCK_TOPICS]
    assert set(DATA_TOPICS) <= set(topics)
    for topic in topics:
        assert first[topic] == second[topic], topic


@pytest.mark.serial                # node processes
def test_separate_processes_match_the_in_process_run(tmp_path):
    """Plant, actuators and controller as three processes exchange every step and fly the same
    trajectory, bit for bit, as the in-process graph."""
    scenario = _scenario(1.0)
    progress = []
    separate = run_graph(scenario, nodes=LOOP, processes=True, out_dir=tmp_path,
                         progress=lambda t, h, v: progress.append((t, h)))
    assert separate.ok, separate.terminated_reason
    assert separate.mode == "processes" and separate.steps == 100
    # one message per step; a step the plant had to re-send (a message lost while the
    # processes' readers were still matching its writers) goes out again, and so its answers
    retransmits = int(separate.diagnostics["plant"]["retransmits"])
    assert separate.message_counts["/wires/plant/odometry"] == 101 + retransmits
    for name in ("/wires/control/surface_command", "/wires/actuators/surface_state"):
        assert 101 <= separate.message_counts[name] <= 101 + retransmits, name
    together = run_graph(scenario, nodes=LOOP)
    final_separate = separate.diagnostics["plant"]
    final_together = together.diagnostics["plant"]
    for key in ("altitude_m", "airspeed_mps", "alpha_deg", "pitch_deg", "east_m"):
        assert float(final_separate[key]) == pytest.approx(final_together[key], rel=1e-15), key
    assert progress and progress[-1][0] == pytest.approx(1.0)
    assert (tmp_path / "logs" / "plant.log").exists()


def test_sampled_outputs_come_at_their_rate_and_at_the_last_step():
    """navsat at 20 Hz and wind at 10 Hz of a 100 Hz loop that ends at 0.55 s (step 55): the
    samples of the steps 0, 5 (10), ..., and the final step 55 also for the wind."""
    scenario = _scenario(0.55, "plant.navsat_rate_hz=20", "plant.wind_rate_hz=10")
    result = run_graph(scenario, nodes=("plant", "actuators", "controller"))
    assert result.ok and result.steps == 55, result.terminated_reason
    counts = result.message_counts
    assert counts[TOPICS["odometry"].name] == 56
    assert counts[TOPICS["navsat"].name] == 12              # steps 0, 5, .., 55
    assert counts[TOPICS["wind"].name] == 6 + 1             # steps 0, 10, .., 50 and 55


def test_guidance_takes_a_slow_navsat_as_fresh_until_two_samples_are_missed():
    """navsat at 1 Hz over 2.5 s (stale_after_s 0.5 s): guidance answers every step with the
    latest fix (samples at 0, 1, 2 s and the final 2.5 s) and never counts it stale."""
    scenario = _scenario(2.5, "plant.navsat_rate_hz=1")
    result = run_graph(scenario, nodes=("plant", "actuators", "controller", "guidance"))
    assert result.ok and result.steps == 250, result.terminated_reason
    guidance = result.diagnostics["guidance"]
    assert guidance["navsat.received"] == 4
    assert guidance["navsat.stale_steps"] == 0
    assert guidance["odometry.received"] == 251
    # a step the plant re-sent (the first plan can outlast half the input timeout on a loaded
    # machine) is answered once more
    retransmits = result.diagnostics["plant"]["retransmits"]
    assert 251 <= result.message_counts[TOPICS["attitude_command"].name] <= 251 + retransmits
