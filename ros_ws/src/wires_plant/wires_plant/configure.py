"""Core plant objects of a scenario's `plant` and `environment` sections (no ROS)."""
import math

from wires_plant.aero_database import AeroDatabase
from wires_plant.environment import Environment
from wires_plant.short_period import ShortPeriodPlant
from wires_plant.sixdof import InitialCondition, SixDofPlant
from wires_plant.vehicle import VehicleParameters


def initial_condition(scenario) -> InitialCondition:
    i = scenario.plant.initial
    return InitialCondition(
        latitude_rad=math.radians(i.latitude_deg), longitude_rad=math.radians(i.longitude_deg),
        height_m=i.altitude_m, airspeed_mps=i.airspeed_mps, alpha_rad=math.radians(i.alpha_deg),
        beta_rad=math.radians(i.beta_deg), roll_rad=math.radians(i.roll_deg),
        pitch_rad=math.radians(i.pitch_deg), yaw_rad=math.radians(i.yaw_deg),
        rates_body=tuple(math.radians(v) for v in (i.roll_rate_dps, i.pitch_rate_dps,
                                                   i.yaw_rate_dps)))


def build_plant(scenario):
    """(plant, environment) of a scenario's `plant` and `environment` sections: the 6-DOF plant
    or the TM-600 short-period airframe (Table 1 derivatives, at plant.initial.altitude_m)."""
    p = scenario.plant
    unsteady = bool(scenario.environment.gusts) or scenario.environment.turbulence.enabled
    sample_time_s = 1.0 / scenario.simulation.loop_rate_hz
    if p.model == "short_period":
        plant = ShortPeriodPlant(altitude_m=p.initial.altitude_m)
        environment = Environment.from_scenario(scenario.environment, plant.derivatives.airspeed,
                                                sample_time_s=sample_time_s)
        plant.wind_ned = environment.wind_ned
        plant.wind_rate_ned = environment.wind_rate_ned if unsteady else None
        plant.reset()
        return plant, environment
    vehicle = VehicleParameters.load(scenario.resolve_path(p.vehicle_file))
    db = AeroDatabase.load(scenario.resolve_path(p.aero_database_dir))
    initial = initial_condition(scenario)
    environment = Environment.from_scenario(scenario.environment, initial.airspeed_mps,
                                            initial.yaw_rad, sample_time_s=sample_time_s)
    plant = SixDofPlant(vehicle, db, initial, substeps=p.integrator_substeps,
                        wind_ned=environment.wind_ned,
                        wind_rate_ned=environment.wind_rate_ned if unsteady else None)
    return plant, environment
