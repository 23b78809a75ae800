"""Core control objects of a scenario's `control` and `actuators` sections (no ROS)."""
import math

from wires_control.hdi import AttitudeControllerConfig
from wires_control.servo import ServoBank, SurfaceConfig
from wires_msgs.contract import SURFACE_NAMES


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
        "pseudo_input": {"law": c.pseudo_input, "omega_hz": omega, "zeta": zeta,
                         "integrator_limit_deg_s": c.pid_integrator_limit_deg_s},
    })


def servo_bank(scenario) -> ServoBank:
    """The servo bank of a scenario's `actuators` section (failures scheduled)."""
    a = scenario.actuators
    order = 2 if a.model == "second_order" else 1
    travel = {"elevon_left": a.elevon_travel_deg, "elevon_right": a.elevon_travel_deg,
              "rudder": a.rudder_travel_deg}
    configs = [SurfaceConfig(name=name, order=order, frequency_hz=a.omega_hz, damping=a.zeta,
                             time_constant_s=a.time_constant_s,
                             command_limit_rad=math.radians(travel[name]),
                             travel_limit_rad=math.radians(travel[name]),
                             rate_limit_rps=math.radians(a.rate_limit_dps))
               for name in SURFACE_NAMES]
    bank = ServoBank(configs)
    for failure in a.failures:
        bank.set_failure(failure.surface, failure.mode, failure.time_s, failure.direction)
    return bank
