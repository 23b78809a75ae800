"""The controller's 8-state airframe model x1 = [Vc, alpha, beta, P, Q, R, Phi, Theta] (5.2-1).

Wind-relative form of Appendix A without wind: (A-67) airspeed, (A-71) angle of attack,
(A-73) sideslip, (A-75-a) body rates with the full inertia tensor (= A-76 for Ixy = Iyz = 0),
(A-58-c) roll and pitch. Corrections: (A-73) as printed has sin(beta) cos(alpha) sin(Phi) in the
gravity term; the derivation from (A-72) gives sin(beta) cos(alpha) sin(Theta) (implemented).
The Cm_alphadot term uses alpha_dot of (A-71), which holds Q but not Q_dot: substituted
explicitly, no algebraic loop (REFERENCE.md B.1). One source of truth for the inversion model:
the controller differentiates this function numerically, so it is smooth apart from the |de|
drag term of (A-47-b) (neglect "CD_de" for a smooth model) and does no set-up per call.
"""
import dataclasses
import math
from collections import namedtuple

import numpy as np

from wires_plant.aerodynamics import body_force, body_moment, check_neglect, force_coefficients

AIRFRAME_STATES = ("airspeed", "alpha", "beta", "p", "q", "r", "roll", "pitch")   # x1 of (5.2-1)
AirPoint = namedtuple("AirPoint", "density speed_of_sound gravity")   # [kg/m^3], [m/s], [m/s^2]


@dataclasses.dataclass(frozen=True)
class AirframeOptions:
    """neglect: subset of {"CL_de", "CD_de", "CL_q"} dropped from (A-47) (the plant drops none)."""
    neglect: frozenset = frozenset()

    def __post_init__(self):
        object.__setattr__(self, "neglect", check_neglect(self.neglect))


PLANT_OPTIONS = AirframeOptions()
INVERSION_OPTIONS = AirframeOptions(neglect=frozenset({"CL_de", "CD_de", "CL_q"}))   # A-2-2 end


def airframe_derivative(x1, controls_ade, air, vehicle, db, options=PLANT_OPTIONS):
    """d/dt of x1 for controls [delta_a, delta_e, delta_r] [rad] at an AirPoint (array of 8)."""
    airspeed, alpha, beta, p, q, r, roll, pitch = (float(v) for v in x1)
    if not airspeed > 0.0:
        raise ValueError(f"x1 airspeed must be > 0 m/s, got {airspeed}")
    da, de, dr = (float(v) for v in controls_ade)
    controls = (da, de, dr)
    rates = (p, q, r)
    g = air.gravity
    c = db.coefficient_vector(alpha, airspeed / air.speed_of_sound).tolist()
    cl, cd, cy = force_coefficients(c, beta, airspeed, rates, controls, vehicle, options.neglect)
    dynamic_pressure = 0.5 * air.density * airspeed * airspeed
    k = dynamic_pressure * vehicle.wing_area_m2 / vehicle.mass_kg            # rho V^2 S / (2 m)
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    airspeed_dot = (k * (-cd * cb + cy * sb)
                    + g * (-cb * ca * sp + sb * cp * sr + cb * sa * cp * cr))
    alpha_dot = (q - math.tan(beta) * (p * ca + r * sa) - k * cl / (airspeed * cb)
                 + g * (sa * sp + ca * cp * cr) / (airspeed * cb))
    beta_dot = (-r * ca + p * sa + k / airspeed * (cd * sb + cy * cb)
                + g / airspeed * (cp * sr * cb + sb * ca * sp - sb * sa * cp * cr))     # corrected
    force = body_force(cl, cd, cy, alpha, dynamic_pressure, vehicle)
    moment = body_moment(c, beta, airspeed, rates, controls, alpha_dot, force, dynamic_pressure, vehicle)
    p_dot, q_dot, r_dot = vehicle.angular_acceleration(rates, moment)                    # (A-75-a)
    roll_dot = p + (q * sr + r * cr) * math.tan(pitch)                                   # (A-58-c)
    pitch_dot = q * cr - r * sr
    return np.array([airspeed_dot, alpha_dot, beta_dot, p_dot, q_dot, r_dot, roll_dot, pitch_dot])
