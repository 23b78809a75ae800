"""Core guidance objects of a scenario's `guidance` section (no ROS)."""
import math

from wires_guidance.planner import GuidanceConfig
from wires_guidance.point_mass import PointMassModel
from wires_plant.configure import (model_aero_database, model_vehicle, true_aero_database,
                                   true_vehicle)
from wires_plant.frames import local_north_east
from wires_plant.vehicle_polar import VehicleTrimmedPolar
from wires_plant.wind import WindProfile


def target_north_east(scenario) -> tuple:
    """Target (north, east) [m] in map_ned (local radii at the start, height 0)."""
    start, target = scenario.plant.initial, scenario.guidance.target
    return local_north_east(math.radians(target.latitude_deg), math.radians(target.longitude_deg),
                            math.radians(start.latitude_deg), math.radians(start.longitude_deg))


def guidance_wind(scenario) -> WindProfile:
    """The steady wind the guidance's prediction assumes: `guidance.wind_model`, each null field
    taking the environment's (true) value."""
    model, truth = scenario.guidance.wind_model, scenario.environment.wind
    def pick(name):
        return truth[name] if model[name] is None else model[name]
    return WindProfile.scaled_preset(pick("profile"), pick("direction_from_deg"), pick("scale"))


def true_wind(scenario) -> WindProfile:
    """The steady wind the plant flies (environment.wind)."""
    w = scenario.environment.wind
    return WindProfile.scaled_preset(w.profile, w.direction_from_deg, w.scale)


def true_elevator_travel_rad(scenario) -> float:
    """The real elevons' travel [rad]: actuators.elevon_travel_deg times
    truth.actuators.travel_scale (as the plant's servos: wires_control.configure)."""
    return math.radians(scenario.actuators.elevon_travel_deg
                        * scenario.truth.actuators.travel_scale)


def point_mass_model(scenario, truth=False) -> PointMassModel:
    """The point-mass glide of the guidance's prediction: the model vehicle, database and
    forecast wind (guidance_wind); truth=True: the vehicle, database and steady wind the plant
    flies, on the polar it can trim (its CG offset and elevon travel: VehicleTrimmedPolar; the
    reach tool's question: what the physics allows)."""
    if truth:
        vehicle, wind = true_vehicle(scenario), true_wind(scenario)
        aero = VehicleTrimmedPolar(vehicle, true_aero_database(scenario),
                                   true_elevator_travel_rad(scenario))
    else:
        vehicle, aero = model_vehicle(scenario), model_aero_database(scenario)
        wind = guidance_wind(scenario)
    return PointMassModel(vehicle, aero, wind_ned=wind.wind_ned,
                          wind_shear=scenario.guidance.wind_shear)


def guidance_config(scenario) -> GuidanceConfig:
    """The planner settings of a scenario's `guidance` section."""
    g = scenario.guidance
    north, east = target_north_east(scenario)
    return GuidanceConfig.from_mapping({
        "target_north_m": north, "target_east_m": east, "target_heading_deg": g.target.heading_deg,
        "population": g.population, "generations": g.generations,
        "warm_start_generations": g.warm_start_generations, "fitness_limit": g.fitness_limit,
        "mutation_rate": g.mutation_rate,
        "blend_alpha": g.blend_alpha, "harmonics": g.harmonics, "bank_limit_deg": g.bank_limit_deg,
        "omega_min_radps": g.omega_min_radps, "omega_max_radps": g.omega_max_radps,
        "alpha_high_deg": g.alpha_schedule.high_alpha_deg,
        "alpha_low_deg": g.alpha_schedule.low_alpha_deg,
        "range_alpha_deg": g.alpha_schedule.range_alpha_deg,
        "alpha_switch_altitude_m": g.alpha_schedule.switch_altitude_m,
        "weight_range": g.weights.range, "weight_distance": g.weights.distance,
        "weight_azimuth": g.weights.azimuth, "azimuth_in_degrees": g.azimuth_in_degrees,
        "terminal_altitude_m": g.terminal_altitude_m, "prediction_step_s": g.prediction_step_s,
        "max_prediction_time_s": g.max_prediction_time_s, "replan_period_s": g.replan_period_s,
        "warm_start_fraction": g.warm_start_fraction, "warm_start_spread": g.warm_start_spread,
        "bank_lag_s": g.bank_lag_s, "filter_time_constant_s": g.filter_time_constant_s,
        "reach_tolerance_m": g.reach_tolerance_m, "heading_tolerance_deg": g.heading_tolerance_deg,
        "heading_band_deg": g.heading_band.band_deg, "heading_band_weight": g.heading_band.weight,
        "wind_shear": g.wind_shear, "seed": g.seed,
        "kernel_threads": g.kernel_threads,
        "wind_estimation": g.wind_estimate.enabled,
        "wind_time_constant_s": g.wind_estimate.time_constant_s,
        "replan_bias_change_mps": g.wind_estimate.replan_change_mps,
        "polar_estimation": g.polar_estimate.enabled,
        "polar_time_constant_s": g.polar_estimate.time_constant_s,
        "polar_min_dynamic_pressure_pa": g.polar_estimate.min_dynamic_pressure_pa,
        "replan_polar_change": g.polar_estimate.replan_change,
        "polar_reference": g.polar_estimate.reference, "polar_restart": g.polar_estimate.restart,
        "polar_prior": (g.polar_estimate.prior.lift, g.polar_estimate.prior.drag),
        "polar_warm_up_s": g.polar_estimate.warm_up_s,
        "replan_min_interval_s": g.replan_min_interval_s,
        "energy_reserve_m": g.energy_reserve_m,
        "reserve_release_altitude_m": g.reserve_release_altitude_m,
        "reserve_spent_altitude_m": g.reserve_spent_altitude_m, "best_reach": g.best_reach,
        "node_fallback": g.node_fallback.enabled, "fallback_nodes": g.node_fallback.nodes,
        "fallback_nearest": g.node_fallback.nearest,
        "heading_reference": g.target.heading_reference,
    })


def default_guidance_config() -> GuidanceConfig:
    """The guidance settings of the default scenario (the single source of the defaults)."""
    from wires_msgs.scenario import load_scenario
    return guidance_config(load_scenario())
