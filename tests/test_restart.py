"""Node processes killed mid-flight: the graph rides through and resumes (real time), a lockstep
run stops with an error naming the missing input, a killed recorder leaves a readable recording
and the run is reported incomplete."""
import json
import math
import os
from pathlib import Path
import signal
import time

import numpy as np
import pytest

from wires_bringup import graph
from wires_bringup.fly import fly
from wires_bringup.graph import NodeEvent, check_events, run_graph
from wires_bringup.summary import termination
from wires_msgs.recording import load_recording
from wires_msgs.scenario import load_scenario
from wires_plant.frames import roll_for_velocity_bank
from wires_plant.trim import sixdof_trim

pytestmark = pytest.mark.serial     # real time and node processes: wall-clock windows

LOOP = ("plant", "actuators", "controller")
# A trimmed straight glide at 8 km (wires_plant.trim): frozen surfaces keep the vehicle near
# trim while the controller is down, so the restarted controller takes over a flyable state.
TRIM_ALTITUDE_M, GUIDED_ALPHA_DEG = 8000.0, 12.0      # = guidance.alpha_schedule.low_alpha_deg
GUIDED_BANK_DEG, SAFE_ALPHA_DEG = 15.0, 6.0
# The restarted controller needs a few seconds of wall time to start (imports, kernels from the
# cache) and to be matched by discovery: about 4 s on a quiet machine, several times that on a
# busy one, and twice that in sim time at factor 2. A guidance kill at a fixed sim time (it was
# at 18 s) then found the vehicle not yet back on the guidance command when the machine was
# busy. So the guidance is killed once the vehicle has flown the guidance command again for a
# second (a NodeEvent with `when`), at KILL_GUIDANCE_S at the earliest. Likewise at the start: the
# plant starts once it has discovered every endpoint, but each writer-reader pair of the other
# processes matches on its own, and until guidance and controller have matched the controller
# flies the safe command (on a busy machine for more than the 6 s before the controller kill);
# so the controller is killed once the guidance command has been flown for a second.
KILL_CONTROLLER_S, KILL_GUIDANCE_S = 6.0, 18.0
# down time before the restart [s of sim time]: the controller as short as possible (nothing
# flies the vehicle meanwhile), guidance long enough for the safe command to settle
CONTROLLER_DOWN_S, GUIDANCE_DOWN_S = 0.2, 2.0
ATTITUDE_TOLERANCE_DEG = 1.5


def _trimmed_glide_overrides(trim):
    return [f"plant.initial.altitude_m={TRIM_ALTITUDE_M}",
            f"plant.initial.airspeed_mps={trim.airspeed_mps}",
            f"plant.initial.alpha_deg={GUIDED_ALPHA_DEG}",
            f"plant.initial.pitch_deg={math.degrees(trim.pitch_rad)}"]


def _near(value, target, tolerance=ATTITUDE_TOLERANCE_DEG):
    return abs(value - target) <= tolerance


def test_killed_controller_and_guidance_are_restarted_and_the_flight_resumes(tmp_path):
    """Real time (simulation.mode=realtime, factor 2), every node its own process, guidance law
    `hold` (alpha schedule, constant bank: a guidance command that differs from the safe one in
    both axes and costs no GA time). Real time, not lockstep: in lockstep the plant waits for
    every step, so an outage only pauses the loop; in real time the flight goes on and what
    the nodes do meanwhile is visible. The controller is killed (SIGKILL) once the guidance
    command has been flown for a second (at 6 s at the earliest, after the start-up
    transient), and started again 0.2 s later (the actuators hold position meanwhile: a
    trimmed glide, so the vehicle stays flyable); guidance is killed once the restarted controller has
    flown the guidance command for a second (at 18 s at the earliest) and started again 2 s
    later (the restarted controller flies the safe command, wings level at
    control.safe_alpha_deg, until the new guidance process answers: several seconds, it imports
    and sets up first). The run stops once the vehicle tracks the guidance command again
    (bounded by duration_s).
    """
    trim = sixdof_trim(math.radians(GUIDED_ALPHA_DEG), TRIM_ALTITUDE_M)
    guided_roll = math.degrees(roll_for_velocity_bank(          # what guidance commands
        trim.alpha_rad, 0.0, trim.flight_path_rad, math.radians(GUIDED_BANK_DEG)))
    scenario = load_scenario(None, _trimmed_glide_overrides(trim) + [
        "simulation.mode=realtime", "simulation.realtime_factor=2",
        "simulation.duration_s=90", "simulation.diagnostics_period_s=0.2",
        "guidance.law=hold", f"guidance.hold_bank_deg={GUIDED_BANK_DEG}",
        f"control.safe_alpha_deg={SAFE_ALPHA_DEG}", "control.safe_bank_deg=0"])
    samples = []                                   # (t, roll_deg, alpha_deg) of the plant

    def guided(sample):
        return _near(sample[1], guided_roll, 3.0) and _near(sample[2], GUIDED_ALPHA_DEG)

    def safe(sample):
        return _near(sample[1], 0.0, 3.0) and _near(sample[2], SAFE_ALPHA_DEG)

    def guided_for_a_second(time_s):
        recent = [s for s in samples if s[0] >= time_s - 1.0]
        return len(recent) >= 4 and all(guided(s) for s in recent)

    killed = {}

    def controller_down_long_enough(time_s, _values):
        return time_s >= killed["controller"] + CONTROLLER_DOWN_S

    def controller_back(time_s, _values):
        """The restarted controller flies the guidance command again: kill the guidance."""
        if guided_for_a_second(time_s):
            killed["guidance"] = time_s
            return True
        return False

    def guidance_down_long_enough(time_s, _values):
        return time_s >= killed["guidance"] + GUIDANCE_DOWN_S

    def resumed(time_s, _values):
        """Safe command flown after the guidance kill, then 1 s of guided flight again."""
        after = [s for s in samples if s[0] > killed.get("guidance", math.inf)]
        first_safe = next((i for i, s in enumerate(after) if safe(s)), None)
        if first_safe is None:
            return False
        later = [s for s in after[first_safe:] if s[0] >= time_s - 1.0]
        return len(later) >= 4 and all(guided(s) for s in later)

    def guided_now(time_s, _values):
        if guided_for_a_second(time_s):
            killed["controller"] = time_s
            return True
        return False

    events = [NodeEvent(KILL_CONTROLLER_S, "kill", "controller", when=guided_now),
              NodeEvent(KILL_CONTROLLER_S + CONTROLLER_DOWN_S, "start", "controller",
                        when=controller_down_long_enough),
              NodeEvent(KILL_GUIDANCE_S, "kill", "guidance", when=controller_back),
              NodeEvent(KILL_GUIDANCE_S + GUIDANCE_DOWN_S, "start", "guidance",
                        when=guidance_down_long_enough)]
    result = run_graph(scenario, nodes=LOOP + ("guidance",), processes=True, out_dir=tmp_path,
                       progress=lambda t, h, v: samples.append(
                           (t, v["roll_deg"], v["alpha_deg"])),
                       until=resumed, events=events)
    trace = [(round(t, 1), round(r, 1), round(a, 1)) for t, r, a in samples[::5]]
    if result.terminated_reason != "until":
        pytest.fail(f"{result.terminated_reason}; events {result.events}; (t, roll, alpha) "
                    f"{trace}", pytrace=False)
    assert [(e["action"], e["node"]) for e in result.events] == [(e.action, e.node)
                                                                  for e in events]
    assert [e.get("returncode") for e in result.events if e["action"] == "kill"] == [-9, -9]
    assert result.alive_at_end == {"actuators": True, "controller": True, "guidance": True}
    # guided before the first kill, and the restarted controller tracks it before the second
    controller_kill = result.events[0]["time_s"]
    assert controller_kill == killed["controller"] >= KILL_CONTROLLER_S
    assert result.events[1]["time_s"] >= controller_kill + CONTROLLER_DOWN_S
    assert all(guided(s) for s in samples
               if controller_kill - 1.0 <= s[0] <= controller_kill), trace
    guidance_kill = result.events[2]["time_s"]
    assert guidance_kill == killed["guidance"] >= KILL_GUIDANCE_S
    assert all(guided(s) for s in samples if guidance_kill - 1.0 <= s[0] <= guidance_kill), trace
    assert result.events[3]["time_s"] >= guidance_kill + GUIDANCE_DOWN_S
    controller, actuators = result.diagnostics["controller"], result.diagnostics["actuators"]
    # the restarted controller flew the safe command for the guidance outage (stale > 0.5 s)
    assert controller["safe_command_steps"] > 0
    assert controller["attitude_command.stale_steps"] >= controller["safe_command_steps"]
    assert controller["air_data.rejected"] == 0 and controller["steps"] > 0
    # the actuators held position while the controller was down (after 0.5 s of staleness)
    assert actuators["hold_steps"] > 0
    assert actuators["surface_command.rejected"] == 0
    assert result.diagnostics["guidance"]["published.attitude_command"] > 0
    log = (tmp_path / "logs" / "guidance.log").read_text()
    assert "restarted by the harness" in log


def test_lockstep_stops_with_an_error_naming_the_missing_input(tmp_path):
    """Lockstep, three processes: the controller is killed at 0.5 s; the plant waits for the
    surface state of its step for simulation.input_timeout_s of wall time and ends the run with
    an error naming it (no hang)."""
    scenario = load_scenario(None, ["simulation.duration_s=30", "simulation.input_timeout_s=2"])
    started = time.monotonic()
    result = run_graph(scenario, nodes=LOOP, processes=True, out_dir=tmp_path,
                       events=[(0.5, "kill", "controller")])
    assert not result.ok
    assert result.terminated_reason.startswith("error: no surface_state stamped")
    assert "within 2.0 s" in result.terminated_reason
    assert 0.5 <= result.final_time_s < 30.0
    assert result.alive_at_end == {"actuators": True, "controller": False}
    assert time.monotonic() - started < 120.0           # bounded: the run did not hang


def _child_process(name: str) -> int:
    """The pid of this process's child whose command line names `name`."""
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            ppid = int(next(line.split()[1] for line in status.read_text().splitlines()
                            if line.startswith("PPid:")))
            command = (status.parent / "cmdline").read_bytes()
        except (OSError, StopIteration, ValueError):
            continue
        if ppid == os.getpid() and name.encode() in command:
            return int(status.parent.name)
    raise LookupError(name)


def test_a_hung_plant_process_is_killed_and_the_run_ends_with_an_error(
        tmp_path, monkeypatch, process_running):
    """A plant that sends nothing any more (here stopped with SIGSTOP at 1 s, as a Fast DDS call
    that never returns would leave it) is taken as hung after graph.plant_silence_s of wall time
    (2 s here): killed, the run ends with an error saying so, and nothing is left running. (Over
    loopback UDP: a plant killed in a shared-memory call could hang the others.)"""
    monkeypatch.setattr(graph, "plant_silence_s", lambda scenario: 2.0)
    usual_env = graph.process_env
    monkeypatch.setattr(graph, "process_env", lambda domain_id, start_lock, **_: usual_env(
        domain_id, start_lock, shared_memory=False))
    stopped = []

    def stop_the_plant(time_s, _altitude_m, _values):
        if time_s >= 1.0 and not stopped:
            stopped.append(_child_process("plant_node"))
            os.kill(stopped[0], signal.SIGSTOP)

    scenario = load_scenario(None, ["simulation.duration_s=30"])
    result = run_graph(scenario, nodes=LOOP, processes=True, out_dir=tmp_path,
                       progress=stop_the_plant)
    assert not process_running(stopped[0])                               # killed
    assert result.terminated_reason.startswith(
        "error: the plant process sent no progress for 2 s of wall time")
    assert 1.0 <= result.final_time_s < 30.0
    assert result.alive_at_end == {"actuators": True, "controller": True}


def test_the_plant_is_taken_as_hung_only_after_its_own_timeouts():
    """plant_silence_s: at least PLANT_SILENCE_S, three lockstep input timeouts and ten
    diagnostics periods in wall time (real time at its factor, lockstep at 0.25x)."""
    assert graph.plant_silence_s(load_scenario()) == graph.PLANT_SILENCE_S
    slow = load_scenario(None, ["simulation.input_timeout_s=40"])
    assert graph.plant_silence_s(slow) == 120.0
    sparse = load_scenario(None, ["simulation.diagnostics_period_s=2"])
    assert graph.plant_silence_s(sparse) == 80.0
    real_time = load_scenario(None, ["simulation.diagnostics_period_s=4", "simulation.mode=realtime",
                                     "simulation.realtime_factor=0.5"])
    assert graph.plant_silence_s(real_time) == 80.0


def test_killed_recorder_leaves_a_readable_recording_and_an_incomplete_run(tmp_path):
    """Lockstep, every node its own process; the recorder is killed (SIGKILL) at 3 s. The flight
    goes on (the recorder is not in the loop); fly recovers the unclosed recording and writes
    summary.json with recording_complete: false. (The recorder takes its messages in batches
    off the loop and may lag behind the plant: at 2 s a loaded machine once left it without a
    closed chunk. The harness applies the kill when it reads the plant's diagnostics of 3 s,
    while the plant runs: at a real-time factor of 10 a 5 s flight left it 0.2 s, and once its
    bag was found closed, most likely a flight that ended before the kill came.)"""
    scenario = load_scenario(None, ["simulation.duration_s=10"])
    summary = fly(scenario, tmp_path, processes=True, progress=False, report=False,
                  events=[NodeEvent(3.0, "kill", "recorder")])
    assert summary["terminated_reason"] == termination("duration")      # the flight went on
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["recording_complete"] is False
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    recording = load_recording(tmp_path / "bag")
    assert recording.complete is False
    odometry = recording.series["odometry"]
    # every flushed chunk (1 s of sim time each; at least the first one by the kill at 3 s) is
    # read back, in order, without a gap (a step may be there twice: a plant re-send); the
    # end of the flight is missing
    assert (np.diff(odometry.t) >= 0.0).all()
    steps = np.unique(np.round(odometry.t * 100.0))
    assert np.array_equal(steps, np.arange(steps.size))
    assert 100 <= steps.size < 1000
    assert on_disk["flight_time_s"] == pytest.approx(odometry.t[-1] - odometry.t[0])


def test_events_are_checked():
    nodes = LOOP + ("guidance",)
    assert [e.time_s for e in check_events([(2, "start", "guidance"), (1, "kill", "guidance")],
                                           nodes)] == [1, 2]
    for events, message in [([(1, "kill", "plant")], "node must be one of"),
                            ([(1, "restart", "guidance")], "action not one of"),
                            ([(1, "start", "guidance")], "already running"),
                            ([(1, "kill", "recorder")], "node must be one of"),
                            ([(-1, "kill", "guidance")], "time_s must be"),
                            ([("soon", "kill", "guidance")], "time_s must be"),
                            ([(1, "kill")], "is not \\(time_s, action, node\\)"),
                            ([(1, "stop", "guidance"), (2, "stop", "guidance")], "not running")]:
        with pytest.raises(ValueError, match=message):
            check_events(events, nodes)
    with pytest.raises(ValueError, match="processes=True"):
        run_graph(None, nodes=LOOP, events=[(1, "kill", "controller")])
