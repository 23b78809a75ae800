"""Aerodynamic forces and moments in body axes, thesis (A-43)..(A-51).

Coefficients (A-47): CL = CL0 + CL_de de + CL_q cbar Q/2V; CD = CD0 + CD_de sign(de) de (= |de|);
Cy, Cl, Cn linear in beta, da, dr, b P/2V, b R/2V; Cm = Cm0 + Cm_de de + Cm_q cbar Q/2V
+ Cm_alphadot cbar alpha_dot/2V (A-47-e; (A-46-e) prints b for cbar, REFERENCE.md B.1).
Lift and drag act along -Z and -X of the stability axes, side force along body Y (A-45); a
database with `force_axes: wind` (generic vehicles, e.g. the NESC sphere, whose drag opposes
the air-relative velocity at any sideslip) has drag, side force and lift along -X, Y, -Z of the
wind axes (A-13) instead; both agree at beta = 0.
CG offset (A-49): moment about the flight CG = database moment + d x F_aero with
d = (dx, 0, dz) the moment-reference point relative to the CG; this is (A-51) term by term
((A-51-d) as printed lacks the 1/cbar of (A-51-b, c)).
`c` below is a database's coefficients in COEFFICIENT_NAMES order (`db.coefficient_vector`).
The equations are compiled (numba) `*_kernel` functions, called by the compiled plant and
airframe models; force_coefficients, body_force, body_moment are their Python entries.
"""
import math

import numpy as np
from numba import njit

from wires_plant.aero_database import COEFFICIENT_NAMES
from wires_plant.vehicle import AREA, CG_DX, CG_DZ, CHORD, SPAN

NEGLECTABLE_TERMS = frozenset({"CL_de", "CD_de", "CL_q"})   # the inversion model's omissions (A-2-2 end)
_ORDER = ("CL", "CD", "Cm", "CL_de", "CD_de", "Cm_de", "CL_q", "Cm_q", "Cm_alphadot",
          "Cy_beta", "Cy_da", "Cy_dr", "Cy_p", "Cy_r", "Cl_beta", "Cl_da", "Cl_dr", "Cl_p", "Cl_r",
          "Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r")
if COEFFICIENT_NAMES != _ORDER:   # the unpacking below relies on this order
    raise ImportError("aero_database.COEFFICIENT_NAMES changed order")


def check_neglect(neglect):
    """Validated frozenset of neglected terms."""
    neglect = frozenset(neglect)
    unknown = neglect - NEGLECTABLE_TERMS
    if unknown:
        raise ValueError(f"neglect: unknown terms {sorted(unknown)}; allowed {sorted(NEGLECTABLE_TERMS)}")
    return neglect


def model_flags(neglect=frozenset()):
    """(use CL_de, use CD_de, use CL_q) of a neglect set, the flags of the compiled kernels."""
    neglect = check_neglect(neglect)
    return "CL_de" not in neglect, "CD_de" not in neglect, "CL_q" not in neglect


@njit(cache=True, inline='always')
def force_coefficients_kernel(c, beta, airspeed, p, q, r, da, de, dr, geometry,
                              use_cl_de, use_cd_de, use_cl_q):
    """(CL, CD, Cy) of (A-47-a..c); c: coefficient array, geometry: VehicleParameters.kernel_geometry."""
    cl = c[0]
    if use_cl_de:
        cl += c[3] * de
    if use_cl_q:
        cl += c[6] * geometry[CHORD] * q / (2.0 * airspeed)
    cd = c[1] + c[4] * abs(de) if use_cd_de else c[1]               # sign(de) de = |de| (A-48)
    half_span_rate = geometry[SPAN] / (2.0 * airspeed)
    cy = (c[9] * beta + c[10] * da + c[11] * dr
          + (c[12] * p + c[13] * r) * half_span_rate)
    return cl, cd, cy


@njit(cache=True, inline='always')
def body_force_kernel(cl, cd, cy, alpha, dynamic_pressure, geometry):
    """(X, Y, Z) aerodynamic force [N] in body axes (A-43-a, A-45)."""
    qs = dynamic_pressure * geometry[AREA]
    ca, sa = math.cos(alpha), math.sin(alpha)
    return (qs * (-cd * ca + cl * sa), qs * cy, qs * (-cd * sa - cl * ca))


@njit(cache=True, inline='always')
def body_force_axes_kernel(cl, cd, cy, alpha, beta, dynamic_pressure, geometry, wind_axes):
    """(X, Y, Z) [N] in body axes of (CL, CD, Cy): A-45 (body_force_kernel) or, with wind_axes,
    F_body = (W_B R)^T qS (-CD, Cy, -CL) with W_B R = R_z(beta) R_y(-alpha) (A-13)."""
    if not wind_axes:
        return body_force_kernel(cl, cd, cy, alpha, dynamic_pressure, geometry)
    qs = dynamic_pressure * geometry[AREA]
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    x_stability = qs * (-cd * cb - cy * sb)
    return (ca * x_stability + sa * qs * cl, qs * (-cd * sb + cy * cb),
            sa * x_stability - ca * qs * cl)


@njit(cache=True, inline='always')
def body_moment_kernel(c, beta, airspeed, p, q, r, da, de, dr, alpha_dot, x, y, z,
                       dynamic_pressure, geometry):
    """(l, M, N) aerodynamic moment [N m] about the flight CG (A-43-b, A-47-d..f, A-49) of the
    body force (x, y, z)."""
    b, cbar = geometry[SPAN], geometry[CHORD]
    half_span_rate = b / (2.0 * airspeed)
    half_chord_rate = cbar / (2.0 * airspeed)
    coef_l = (c[14] * beta + c[15] * da + c[16] * dr + (c[17] * p + c[18] * r) * half_span_rate)
    coef_m = c[2] + c[5] * de + (c[7] * q + c[8] * alpha_dot) * half_chord_rate
    coef_n = (c[19] * beta + c[20] * da + c[21] * dr + (c[22] * p + c[23] * r) * half_span_rate)
    qs = dynamic_pressure * geometry[AREA]
    dx, dz = geometry[CG_DX], geometry[CG_DZ]
    return (qs * b * coef_l - dz * y,                 # d x F, d = (dx, 0, dz)
            qs * cbar * coef_m + dz * x - dx * z,
            qs * b * coef_n + dx * y)


def _floats(values):
    return tuple(float(v) for v in values)


def force_coefficients(c, beta, airspeed, rates, controls_ade, vehicle, neglect=frozenset()):
    """(CL, CD, Cy) of (A-47-a..c) (Python entry to force_coefficients_kernel)."""
    return force_coefficients_kernel(np.asarray(c, dtype=float), float(beta), float(airspeed),
                                     *_floats(rates), *_floats(controls_ade),
                                     vehicle.kernel_geometry, *model_flags(neglect))


def body_force(cl, cd, cy, alpha, dynamic_pressure, vehicle):
    """(X, Y, Z) aerodynamic force [N] in body axes (A-43-a, A-45)."""
    return body_force_kernel(*_floats((cl, cd, cy, alpha, dynamic_pressure)), vehicle.kernel_geometry)


def body_moment(c, beta, airspeed, rates, controls_ade, alpha_dot, force, dynamic_pressure, vehicle):
    """(l, M, N) aerodynamic moment [N m] about the flight CG (A-43-b, A-47-d..f, A-49)."""
    return body_moment_kernel(np.asarray(c, dtype=float), float(beta), float(airspeed),
                              *_floats(rates), *_floats(controls_ade), float(alpha_dot),
                              *_floats(force), float(dynamic_pressure), vehicle.kernel_geometry)
