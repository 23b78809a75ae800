"""The thesis's chapter-5 results: the return flights of tables 5.4-1/5.4-2 (attitude 1.0, 0.8,
0.4 Hz; actuators 4 Hz) reach the ground near the target with the target heading, none
diverges, and along the 1.0 Hz flight the closed-loop eigenvalues stay near the ATF ones
(section 5.3). Flown by the bare engine, which flies the node graph's flight bit for bit
(tests/test_bare.py compares the two on a flight to the ground), with its bag for the
linearization."""
import numpy as np
import pytest

from wires_bringup.fly import fly
from wires_control.analysis.linearize import along_flight, load_flight
from wires_msgs.scenario import SCENARIO_DIR, load_scenario

MISS_LIMIT_M = 500.0
HEADING_LIMIT_DEG = 5.0


class ReturnFlight:
    """The checks of one return flight (a class each: pytest-xdist's loadscope runs a class on
    one worker, so the three flights spread over the workers and each is flown once)."""
    SCENARIO = ""

    @pytest.fixture(scope="class")
    def flight(self, request, tmp_path_factory):
        out = tmp_path_factory.mktemp(request.cls.__name__)
        summary = fly(load_scenario(SCENARIO_DIR / request.cls.SCENARIO), out, progress=False,
                      report=False, engine="bare")
        return out, summary

    def test_return_flight_reaches_the_target_with_its_heading(self, flight):
        _out, summary = flight
        case = self.SCENARIO
        assert summary["terminated_reason"] == "ground", (case, summary["plant_reason"])
        assert summary["recording_complete"]
        assert summary["miss_distance_m"] < MISS_LIMIT_M, (case, summary["miss_distance_m"])
        assert abs(summary["final_heading_error_deg"]) < HEADING_LIMIT_DEG, case
        assert 200.0 < summary["flight_time_s"] < 600.0
        assert summary["max_axial_load_factor"] < 2.0          # thesis: axial load at most ~2 g
        assert summary["guidance"]["replans"] >= summary["flight_time_s"] // 20.0


class TestTable541At1Hz(ReturnFlight):
    SCENARIO = "return_flight.yaml"

    def test_closed_loop_eigenvalues_stay_near_the_atf(self, flight):
        """(On the default case only: the linearization costs ~10 ms a sample.)"""
        out, _summary = flight
        result = along_flight(load_flight(out), every_s=10.0)
        atf = result["atf"]["alpha"]                            # the alpha axis: 4 poles
        fast = np.array([sorted(row, key=abs)[-4:] for row in result["longitudinal"]])
        assert np.all(fast.real < 0.0)                          # stable at every sample
        # the ATF's repeated pair splits under the neglected C_L,de and C_L,q terms, but the
        # closed-loop poles keep the ATF's centre (sum) and size (product): measured within 2 %
        # and 3 %
        np.testing.assert_allclose(fast.sum(axis=1).real, atf.sum().real, rtol=0.05)
        np.testing.assert_allclose(np.abs(np.prod(fast, axis=1)), abs(np.prod(atf)), rtol=0.05)
        lateral = result["lateral"]
        assert np.all(lateral.real < 1e-6)


class TestTable542At0p8Hz(ReturnFlight):
    SCENARIO = "return_flight_0p8hz.yaml"


class TestTable542At0p4Hz(ReturnFlight):
    SCENARIO = "return_flight_0p4hz.yaml"
