"""The plant loop's outputs: the wire floats read out of the outputs' array and the due topics."""
import numpy as np
import pytest

from wires_msgs.contract import wire
from wires_msgs.scenario import load_scenario
from wires_plant.plant_loop import OUTPUT_KEYS, WIRE_ITEMS, PlantLoop


def test_the_wire_items_are_found_for_the_unconverted_outputs_only():
    """navsat converts radians to degrees and the clock sends no float: both go through wire."""
    assert {key for key, items in WIRE_ITEMS.items() if items is None} == {"navsat", "clock"}


@pytest.mark.parametrize("path", [None, "scenarios/tm600_dryden.yaml"])
def test_output_wire_is_the_contract_wire_of_the_output_value(path):
    """Bit for bit, on the 6-DOF plant and the short-period model, on sampled and plain steps;
    the due topics are every step's plus navsat and wind on their sample steps."""
    loop = PlantLoop(load_scenario(path))
    loop.start()
    surfaces = (np.array([0.01, 0.02, -0.01]), np.array([0.1, 0.0, 0.0]))
    sampled = []
    for _ in range(25):
        due = loop.due_outputs()
        if "navsat" in due:
            sampled.append(loop.k)
        assert set(due) >= {"odometry", "air_data", "accel", "clock"}
        for key in due:
            stamp, floats = loop.output_wire(key)
            expected_stamp, expected = wire(key, loop.output(key))
            assert stamp == expected_stamp
            assert floats == expected and all(type(value) is float for value in floats)
        loop.step(surfaces)
    assert sampled == [0, 10, 20]
    loop.stop("until")
    assert loop.due_outputs() == OUTPUT_KEYS        # the final step sends every output
