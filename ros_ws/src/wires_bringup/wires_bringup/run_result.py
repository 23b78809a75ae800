"""What a run of either engine returns (wires_bringup.graph.run_graph, wires_bringup.bare.run_bare)."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RunResult:
    final_time_s: float
    terminated_reason: str
    message_counts: dict          # topic name -> messages published (recorded in process mode)
    wall_time_s: float            # plant start to end (one process: to the last step's answers)
    steps: int
    domain_id: int | None         # the ROS domain (None: the bare loop)
    mode: str                     # "in-process (EventsExecutor)" / "processes" / "bare"
    diagnostics: dict = field(default_factory=dict)   # node -> last health values
    bag_dir: str = ""
    events: list = field(default_factory=list)       # applied NodeEvents: dicts (processes)
    alive_at_end: dict = field(default_factory=dict)  # node -> process running at the end
    recording: object = None      # the Recording (wires_msgs.recording) built as it flew: the
                                  # bare loop's, the graph's without a bag
    cpu_time_s: float | None = None   # this process's CPU time over wall_time_s (one process only)
    # bag_dir -> None: writes the bag of a run flown without one from the messages it kept (the
    # bare loop's, the graph's taps in one process)
    write_bag: object = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return not self.terminated_reason.startswith("error")

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_time_s if self.wall_time_s > 0 else 0.0

    @property
    def real_time_factor(self) -> float:
        return self.final_time_s / self.wall_time_s if self.wall_time_s > 0 else 0.0
