"""What a run was asked to do, recovered from its scenario (the one stored in the recording)."""
from dataclasses import dataclass
import math

from wires_bringup.summary import FlightGoal, target_north_east
from wires_msgs.recording import recorded_scenario
from wires_msgs.scenario import Scenario
from wires_plant.vehicle import VehicleParameters


def flight_goal(scenario: Scenario) -> FlightGoal:
    initial, target = scenario.plant.initial, scenario.guidance.target
    control, guidance = scenario.control, scenario.guidance
    omega = 2.0 * math.pi * control.omega_hz
    # the attitude loop settles in ~4/(zeta omega); the command filter adds ~4 tau
    settle = 4.0 / (control.zeta * omega) + 4.0 * guidance.filter_time_constant_s
    return FlightGoal(
        origin_latitude=math.radians(initial.latitude_deg),
        origin_longitude=math.radians(initial.longitude_deg),
        target_latitude=math.radians(target.latitude_deg),
        target_longitude=math.radians(target.longitude_deg),
        target_heading=math.radians(target.heading_deg),
        surface_limit=math.radians(control.command_limit_deg),
        settle_time_s=settle)


@dataclass
class RunContext:
    scenario: Scenario
    goal: FlightGoal
    vehicle: VehicleParameters

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "RunContext":
        vehicle = VehicleParameters.load(scenario.resolve_path(scenario.plant.vehicle_file))
        return cls(scenario, flight_goal(scenario), vehicle)

    @classmethod
    def from_recording(cls, recording) -> "RunContext":
        return cls.from_scenario(recorded_scenario(recording))

    @property
    def target_ne(self):
        return target_north_east(self.goal)
