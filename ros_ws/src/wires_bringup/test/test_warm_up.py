"""The warm-up (`python -m wires_bringup.warm_up`, run by ./scripts/setup) compiles or loads every
kernel specialisation that a default flight calls: after it, a flight's nodes compile nothing
(no module-level numba dispatcher of plant, control or guidance gains a signature), so the
first flight starts without a compile pause. Each case runs in a fresh process, whose
dispatchers know only what that process called."""
import json
import subprocess
import sys

import pytest

PROBE = """
import json, sys, tempfile
from pathlib import Path
from numba.core.registry import CPUDispatcher
from wires_bringup.bare import run_bare
from wires_bringup.warm_up import warm_up
from wires_msgs.scenario import load_scenario

def compiled():
    return {f"{name}.{attr}": len(value.signatures)
            for name, module in list(sys.modules.items())
            if name.split(".")[0] in ("wires_plant", "wires_control", "wires_guidance")
            for attr, value in vars(module).items() if isinstance(value, CPUDispatcher)}

warm_up(tuple(sys.argv[1:]))
before = compiled()
with tempfile.TemporaryDirectory() as folder:
    # 2 s of the default flight: a re-plan at 0 s, navsat and wind samples, every node's step
    run = run_bare(load_scenario(None, ["simulation.duration_s=2"]), Path(folder), bag=False)
print(json.dumps({"before": before, "after": compiled(), "reason": run.terminated_reason}))
"""
# kernels each node calls from Python at every step or re-plan (a few of those the probe sees)
CALLED_EVERY_FLIGHT = ("wires_plant.sixdof._entry", "wires_control.hdi._step_kernel",
                       "wires_guidance.kernels.integrate_population",
                       "wires_guidance.kernels.series_value",
                       "wires_plant.wind.profile_wind_kernel")


def _probe(*parts) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, *parts], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-4000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["reason"] == "duration"
    return result


def _compiled_by_the_flight(result) -> dict:
    return {name: (result["before"].get(name, 0), count)
            for name, count in result["after"].items() if count != result["before"].get(name, 0)}


def test_after_the_warm_up_a_flight_compiles_nothing():
    result = _probe("plant", "controller", "guidance")
    assert _compiled_by_the_flight(result) == {}
    for name in CALLED_EVERY_FLIGHT:
        assert result["before"][name] >= 1, name           # the warm-up called it


@pytest.mark.parametrize("left_out", ["plant", "controller", "guidance"])
def test_a_part_left_out_of_the_warm_up_is_compiled_by_the_flight(left_out):
    """The check sees a gap: without one part, the flight compiles that part's kernels."""
    parts = [part for part in ("plant", "controller", "guidance") if part != left_out]
    compiled = _compiled_by_the_flight(_probe(*parts))
    package = {"plant": "wires_plant.", "controller": "wires_control.",
               "guidance": "wires_guidance."}[left_out]
    assert any(name.startswith(package) for name in compiled), compiled
