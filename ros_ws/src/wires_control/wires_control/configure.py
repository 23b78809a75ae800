"""Core control objects of a scenario's `control` and `actuators` sections (no ROS)."""
import math

import numpy as np

from wires_control.chapter4_experiment import Experiment
from wires_control.hdi import AttitudeController, AttitudeControllerConfig
from wires_control.hdi_longitudinal import LongitudinalHDI
from wires_control.incremental import IncrementalCorrection
from wires_control.servo import ServoBank, SurfaceConfig
from wires_msgs.contract import SURFACE_NAMES
from wires_plant.airframe import AirPoint
from wires_plant.atmosphere import G0, us1976
from wires_plant.configure import model_aero_database, model_vehicle
from wires_plant.longitudinal import LongitudinalModel
from wires_plant.surfaces import mix
from wires_plant.trim import moment_trim

THREE_AXIS_LAWS = ("hdi", "indi")      # control.law values flown by AttitudeController


def attitude_controller_config(scenario) -> AttitudeControllerConfig:
    """The HDI settings of a scenario's `control` section (per-axis values override)."""
    c = scenario.control
    omega = [c.axes[a].omega_hz if c.axes[a].omega_hz is not None else c.omega_hz
             for a in ("alpha", "beta", "bank")]
    zeta = [c.axes[a].zeta if c.axes[a].zeta is not None else c.zeta
            for a in ("alpha", "beta", "bank")]
    return AttitudeControllerConfig.from_mapping({
        "surface_limit_deg": c.command_limit_deg,
        "max_condition_number": c.singularity_condition_max,
        "inversion_neglect": list(c.neglect),
        "authority_error_deg": c.authority_error_deg,
        "roll_reserve_deg": c.roll_reserve_deg,
        "pseudo_input": {"law": c.pseudo_input, "omega_hz": omega, "zeta": zeta,
                         "integrator_limit_deg_s": c.pid_integrator_limit_deg_s,
                         "feedback_omega_hz": c.feedback_omega_hz,
                         "feedback_zeta": c.feedback_zeta},
    })


def attitude_controller(scenario) -> AttitudeController:
    """The three-axis attitude controller of control.law hdi or indi on the flight software's
    model (model_vehicle, model_aero_database); indi with the nominal servo model."""
    law = scenario.control.law
    if law not in THREE_AXIS_LAWS:
        raise ValueError(f"control.law: {law!r} is not a three-axis law {THREE_AXIS_LAWS}")
    config = attitude_controller_config(scenario)
    incremental = (IncrementalCorrection(servo_model(scenario), config.max_condition_number)
                   if law == "indi" else None)
    return AttitudeController(config, model_vehicle(scenario), model_aero_database(scenario),
                              incremental=incremental)


def _law_fields(control) -> dict:
    """Experiment fields of the chapter-4 law: the alpha axis's omega/zeta, PD or PID, limits."""
    axis = control.axes["alpha"]
    return {"omega_att_hz": axis.omega_hz if axis.omega_hz is not None else control.omega_hz,
            "zeta_att": axis.zeta if axis.zeta is not None else control.zeta,
            "pid": control.pseudo_input == "pid", "command_limit_deg": control.command_limit_deg,
            "integrator_limit_rad_s": math.radians(control.pid_integrator_limit_deg_s)}


def longitudinal_hdi(scenario) -> LongitudinalHDI:
    """The chapter-4 law (4.2-22) of a scenario's `control` section on the chapter-4 model
    (tables 4.4-2..4.4-4), PD (4.2-23) or PID (D-47) pseudo-input of the alpha axis."""
    return Experiment(**_law_fields(scenario.control)).law(LongitudinalModel())


def longitudinal_experiment(scenario) -> Experiment:
    """The chapter-4 experiment (table 4.4-1) a scenario flies: the law of `longitudinal_hdi`,
    the alpha step plant.initial.alpha_deg -> control.alpha_command_deg at t = 0 and the servo
    frequency and damping of the `actuators` section."""
    c, a = scenario.control, scenario.actuators
    if c.alpha_command_deg is None:
        raise ValueError("control.alpha_command_deg: null; the chapter-4 experiment needs an "
                         "alpha step command in [-30, 45] deg")
    if a.model != "second_order":
        raise ValueError(f"actuators.model: {a.model!r}; the chapter-4 experiment needs "
                         "second_order (A-83-a)")
    return Experiment(omega_act_hz=a.omega_hz, zeta_act=a.zeta,
                      alpha_start_deg=scenario.plant.initial.alpha_deg,
                      alpha_end_deg=c.alpha_command_deg, duration_s=scenario.simulation.duration_s,
                      **_law_fields(c))


def _servo_configs(actuators, scales=None) -> list:
    """SurfaceConfigs of an `actuators` section, each parameter times its `truth.actuators`
    scale when `scales` is given (the real servos) and as written otherwise (the model)."""
    a = actuators

    def scaled(value, key):
        return value if scales is None else value * scales[key]

    order = 2 if a.model == "second_order" else 1
    travel = {"elevon_left": a.elevon_travel_deg, "elevon_right": a.elevon_travel_deg,
              "rudder": a.rudder_travel_deg}
    return [SurfaceConfig(name=name, order=order,
                          frequency_hz=scaled(a.omega_hz, "omega_scale"),
                          damping=scaled(a.zeta, "zeta_scale"),
                          time_constant_s=scaled(a.time_constant_s, "time_constant_scale"),
                          command_limit_rad=math.radians(scaled(travel[name], "travel_scale")),
                          travel_limit_rad=math.radians(scaled(travel[name], "travel_scale")),
                          rate_limit_rps=math.radians(scaled(a.rate_limit_dps, "rate_limit_scale")))
            for name in SURFACE_NAMES]


def initial_deflection(scenario):
    """The surfaces' start position [eL, eR, rudder] rad of actuators.initial_deflection: zero,
    or trim: the moment trim (wires_plant.trim.moment_trim) of the flight software's model at
    the release state plant.initial (air-relative, US76 air, standard gravity), within travel."""
    if scenario.actuators.initial_deflection == "zero":
        return np.zeros(len(SURFACE_NAMES))
    i = scenario.plant.initial
    x1 = np.radians([0.0, i.alpha_deg, i.beta_deg, i.roll_rate_dps, i.pitch_rate_dps,
                     i.yaw_rate_dps, i.roll_deg, i.pitch_deg])
    x1[0] = i.airspeed_mps
    atmosphere = us1976(i.altitude_m)
    air = AirPoint(atmosphere.density_kgm3, atmosphere.speed_of_sound_mps, G0)
    trim = mix(*moment_trim(x1, air, model_vehicle(scenario), model_aero_database(scenario)))
    travel = np.radians([scenario.actuators.elevon_travel_deg] * 2
                        + [scenario.actuators.rudder_travel_deg])
    if np.any(np.abs(trim) > travel):
        raise ValueError(f"actuators.initial_deflection: trim: the moment trim at plant.initial "
                         f"{np.degrees(trim).round(2).tolist()} deg is beyond the travel")
    return trim


def servo_bank(scenario) -> ServoBank:
    """The real servos of the actuators node: the `actuators` section with the `truth.actuators`
    scales, failures scheduled, at rest at `initial_deflection`."""
    bank = ServoBank(_servo_configs(scenario.actuators, scenario.truth.actuators),
                     initial_deflection(scenario))
    for failure in scenario.actuators.failures:
        bank.set_failure(failure.surface, failure.mode, failure.time_s, failure.direction)
    return bank


def servo_model(scenario) -> ServoBank:
    """The servos as the flight software models them: the `actuators` section as written (no
    truth scales, no failures), at rest at `initial_deflection`."""
    return ServoBank(_servo_configs(scenario.actuators), initial_deflection(scenario))
