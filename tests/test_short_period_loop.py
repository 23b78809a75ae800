"""TM-600 short-period airframe with the pitch SAS through the node graph (lockstep)."""
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from wires_bringup.graph import run_graph
from wires_msgs.contract import TOPICS
from wires_msgs.recorder import read_messages_tolerant
from wires_msgs.scenario import load_scenario
from wires_plant.configure import build_plant

GUST = "environment.gusts=[{start_s: 1.0, amplitude_mps: 3.7, length_m: 55.0, axis: down}]"


def _scenario(gain_kq):
    return load_scenario(None, [
        "simulation.duration_s=4", "plant.model=short_period", "plant.initial.altitude_m=6000",
        "control.law=sas", f"control.sas.gain_kq={gain_kq}", "environment.wind.profile=calm",
        GUST])


def _pitch_rates(result) -> np.ndarray:
    bag = Path(result.bag_dir)
    _, channels, messages, _, _ = read_messages_tolerant(bag / f"{bag.name}_0.mcap")
    odometry = TOPICS["odometry"]
    return np.array([deserialize_message(m.data, odometry.msg_type).twist.twist.angular.y
                     for m in messages if channels[m.channel_id].topic == odometry.name])


def test_open_loop_graph_equals_the_core_stepped_directly():
    scenario = _scenario(0.0)
    result = run_graph(scenario)
    assert result.ok and result.steps == 400
    plant, environment = build_plant(scenario)
    for _ in range(400):                                 # what the plant node does per step
        out = plant.outputs()
        environment.set_air_path(out.airspeed, out.course)
        plant.step(0.01, (np.zeros(3), np.zeros(3)))
    pitch_deg = np.degrees(plant.outputs().euler[1])
    assert result.diagnostics["plant"]["pitch_deg"] == pytest.approx(pitch_deg, rel=1e-12)
    assert abs(pitch_deg) > 0.5                          # the gust did pitch the airframe


def test_pitch_sas_reduces_the_gust_pitch_rate(tmp_path):
    free = _pitch_rates(run_graph(_scenario(0.0), nodes=("plant", "actuators", "controller",
                                                        "recorder"), out_dir=tmp_path / "a"))
    damped = _pitch_rates(run_graph(_scenario(0.6), nodes=("plant", "actuators", "controller",
                                                          "recorder"), out_dir=tmp_path / "b"))
    assert free.size == damped.size == 401
    # K_q = 0.6 (TM-600 section 4) cuts the peak pitch rate of the 1-cosine gust response
    assert np.max(np.abs(damped)) < 0.8 * np.max(np.abs(free))
