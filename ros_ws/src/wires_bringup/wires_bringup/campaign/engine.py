"""One flight of a campaign through the chosen engine: scenario, run folder -> summary dict.

`graph` flies the real node graph in one process (lockstep), the reference; `bare` the same
core objects by direct calls without ROS (wires_bringup.bare, bit-identical to the graph).
Both through `wires_bringup.fly.fly`, which writes the same summary.json and recording.
"""
from __future__ import annotations

from pathlib import Path

from wires_bringup.fly import ENGINES     # ("graph", "bare")

__all__ = ["ENGINES", "DEFAULT_ENGINE", "KEEP_BAGS", "fly_run"]
DEFAULT_ENGINE = "graph"
KEEP_BAGS = ("failed", "all", "none")     # which runs keep their bag (campaign.task.fly_task)


def fly_run(scenario, run_dir: Path, engine: str = DEFAULT_ENGINE, bag: bool = True,
            bag_when=None) -> dict:
    """Fly `scenario` with `engine` into `run_dir`; the run's summary (summary.json).
    bag=False: no bag (the recording kept in memory), unless bag_when(summary) is true: then
    run_dir/bag is written after the flight from the messages it sent (wires_bringup.fly)."""
    from wires_bringup.fly import fly
    return fly(scenario, run_dir, progress=False, report=False, engine=engine, bag=bag,
               bag_when=bag_when)
