"""The TM-600 pitch SAS flown through the node graph in Dryden turbulence (plant short_period,
law sas, first-order servo, recorder): sigma_q of the recording agrees with the Lyapunov sigma_q
(3.20) of the same K_q, T_q, T_a and turbulence within three standard deviations of the
estimate's sampling error over the 295 s record (3.2 %, from the model's autocorrelation), plus
1 % for the sampled loop (the SAS computed at 50 Hz, its command held over the step; 1000 s
runs of the same loop in the core at 50 and 100 Hz gave +0.2 .. +3.2 % at 1.7 % sampling error)."""
import math

import numpy as np
import pytest

from wires_bringup.graph import run_graph
from wires_control.analysis.tm600 import (compare_recording, rms_sampling_error, scenario_loop,
                                          sigma_from_recording)
from wires_msgs.recording import load_recording
from wires_msgs.scenario import SCENARIO_DIR, load_scenario
from wires_plant.turbulence import vertical_shaping_filter

SCENARIO = SCENARIO_DIR / "tm600_dryden.yaml"
DURATION_S = 300.0
LOOP_RATE_HZ = 50.0
SAMPLED_LOOP_ALLOWANCE = 0.01


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    scenario = load_scenario(SCENARIO, [f"simulation.duration_s={DURATION_S}",
                                        f"simulation.loop_rate_hz={LOOP_RATE_HZ}",
                                        f"plant.wind_rate_hz={LOOP_RATE_HZ}"])   # every step
    run = run_graph(scenario, nodes=("plant", "actuators", "controller", "recorder"),
                    out_dir=tmp_path_factory.mktemp("tm600"))
    assert run.ok and run.terminated_reason == "duration", run.terminated_reason
    assert run.diagnostics["controller"]["saturated_steps"] == 0     # the loop stays linear
    return scenario, load_recording(run.bag_dir)


@pytest.mark.slow
def test_the_plant_turbulence_has_the_configured_sigma(flight):
    """REFERENCE A.2 item 7: the recorded vertical gust has sigma_wg in the time domain (the
    paper's N = sigma^2 L / (pi U0) would give sigma / sqrt(pi) = 0.56 sigma)."""
    scenario, recording = flight
    case, _, _ = scenario_loop(scenario)
    wind = recording.series["wind"]
    w_gust = wind["wind_ned"][:, 2]
    measured = math.sqrt(np.mean(w_gust ** 2))
    F, g, c, intensity = vertical_shaping_filter(case.derivatives.airspeed,
                                                 case.dryden_scale_length_m, case.dryden_sigma_mps)
    error = rms_sampling_error(F, g, c, intensity, wind.t[-1])       # 3.6 % for 300 s
    assert measured == pytest.approx(case.dryden_sigma_mps, rel=3.0 * error)


@pytest.mark.slow
def test_recorded_sigma_q_matches_the_lyapunov_prediction(flight):
    scenario, recording = flight
    result = compare_recording(recording, scenario)
    assert result["record_s"] == pytest.approx(DURATION_S - 5.0)
    assert result["relative_sampling_error_1sigma"] < 0.035              # "a few %": 3.2 %
    tolerance = 3.0 * result["relative_sampling_error_1sigma"] + SAMPLED_LOOP_ALLOWANCE
    assert abs(result["relative_difference"]) < tolerance, result


def test_rms_sampling_error_of_a_first_order_process():
    """x' = -a x + n: R = sigma^2 e^{-a tau}, so the RMS has relative error 1 / sqrt(2 a T)."""
    a, duration = 0.8, 300.0
    error = rms_sampling_error(np.array([[-a]]), np.array([1.0]), np.array([1.0]), 2.0, duration)
    assert error == pytest.approx(1.0 / math.sqrt(2.0 * a * duration), rel=1e-9)


def test_sigma_from_recording_rejects_a_burn_in_past_the_record(flight):
    _, recording = flight
    with pytest.raises(ValueError, match="burn_in_s"):
        sigma_from_recording(recording, burn_in_s=DURATION_S + 1.0)
