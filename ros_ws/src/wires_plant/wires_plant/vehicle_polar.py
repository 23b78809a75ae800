"""The trimmed polar a real vehicle flies: its CG offset and its elevon travel included.

AeroDatabase.trimmed_lift_drag trims the database's moment-reference point (delta_e = -Cm /
Cm_de, A-47-e) with no travel limit: the guidance's model. A vehicle whose CG is displaced from
that point (A-49: the moment about the CG adds d x F) trims at another elevator, and one whose
trim elevator lies beyond the elevon travel cannot hold the commanded alpha at all: with the
elevator at its stop it settles at the alpha where the pitching moment about the CG is zero.
VehicleTrimmedPolar gives that steady glide's (CL, CD) (A-47-a, b: the elevator's lift and drag
included) at a commanded alpha, from the plant's own force and moment functions (beta = 0, no
rates, alpha_dot = 0). The reach tool flies it for the truth (what the physics allows).
"""
import math

import numpy as np

from wires_plant.aerodynamics import body_force, body_moment, force_coefficients

ZERO_RATES = (0.0, 0.0, 0.0)
REFERENCE_AIRSPEED_MPS = 100.0   # with no rates the coefficients do not depend on the airspeed
SEARCH_LIMIT_RAD = math.radians(60.0)   # the trim elevator is sought within +-60 deg


class VehicleTrimmedPolar:
    """(CL, CD) of the steady glide of `vehicle` on `db` with the elevator within
    +-elevator_travel_rad (module docstring). Exposes `mach` and `trimmed_lift_drag` as the
    database does, so a PointMassModel takes it as its `aero`."""

    def __init__(self, vehicle, db, elevator_travel_rad):
        travel = float(elevator_travel_rad)
        if not (math.isfinite(travel) and travel > 0.0):
            raise ValueError(f"elevator_travel_rad must be finite and > 0, got {elevator_travel_rad}")
        self.vehicle, self.db, self.travel_rad = vehicle, db, travel
        self.mach = db.mach
        self.alpha_min_rad = float(db.alpha_rad[0])

    def _coefficients(self, alpha, mach, elevator):
        """(CL, CD, pitching moment per unit q [N m / Pa]) at (alpha, Mach, elevator)."""
        c = self.db.coefficient_vector(alpha, mach)
        controls = (0.0, elevator, 0.0)
        cl, cd, cy = force_coefficients(c, 0.0, REFERENCE_AIRSPEED_MPS, ZERO_RATES, controls,
                                        self.vehicle)
        force = body_force(cl, cd, cy, alpha, 1.0, self.vehicle)
        moment = body_moment(c, 0.0, REFERENCE_AIRSPEED_MPS, ZERO_RATES, controls, 0.0, force,
                             1.0, self.vehicle)
        return cl, cd, moment[1]

    def trim_elevator(self, alpha_rad, mach) -> float:
        """The elevator [rad] that zeroes the pitching moment about the CG (no travel limit);
        +-SEARCH_LIMIT_RAD, on the side of the smaller moment, when none within it does."""
        def moment(elevator):
            return self._coefficients(alpha_rad, mach, elevator)[2]
        low, high = moment(-SEARCH_LIMIT_RAD), moment(SEARCH_LIMIT_RAD)
        if low * high > 0.0:
            return -SEARCH_LIMIT_RAD if abs(low) < abs(high) else SEARCH_LIMIT_RAD
        from scipy.optimize import brentq   # on use: only the reach tool flies this polar
        return brentq(moment, -SEARCH_LIMIT_RAD, SEARCH_LIMIT_RAD, xtol=1e-12)

    def flown(self, alpha_rad, mach) -> tuple:
        """(alpha flown, elevator) [rad] at a commanded alpha: the trim, or with the elevator at
        its stop the alpha (between the database's first alpha and the command) of zero moment."""
        elevator = self.trim_elevator(alpha_rad, mach)
        if abs(elevator) <= self.travel_rad:
            return float(alpha_rad), elevator
        stop = math.copysign(self.travel_rad, elevator)
        def moment(alpha):
            return self._coefficients(alpha, mach, stop)[2]
        low = min(self.alpha_min_rad, float(alpha_rad))
        if moment(low) * moment(alpha_rad) > 0.0:
            return low, stop
        from scipy.optimize import brentq   # on use: only the reach tool flies this polar
        return brentq(moment, low, float(alpha_rad), xtol=1e-12), stop

    def trimmed_lift_drag(self, alpha_rad, mach):
        """(CL, CD) of the steady glide at a commanded alpha [rad] and Mach (broadcast arrays)."""
        alpha, mach = np.broadcast_arrays(np.asarray(alpha_rad, dtype=float),
                                          np.asarray(mach, dtype=float))
        cl, cd = np.empty(alpha.shape), np.empty(alpha.shape)
        for index in np.ndindex(alpha.shape):
            flown_alpha, elevator = self.flown(float(alpha[index]), float(mach[index]))
            cl[index], cd[index] = self._coefficients(flown_alpha, float(mach[index]), elevator)[:2]
        if alpha.ndim == 0:
            return float(cl), float(cd)
        return cl, cd
