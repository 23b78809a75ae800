"""Steady straight glide at a given angle of attack.

chapter4_trim: thesis (4.4-1)..(4.4-6) with the Mach-0.7 fit and constants of tables 4.4-2..4.4-4:
    Theta = atan(-CD/CL) + alpha                       (4.4-3)
    Vc = sqrt(-2 m g sin(Theta - alpha) / (rho S CD))  (4.4-4, sign inside the root corrected,
                                                        REFERENCE.md B.1)
    delta_e = -Cm0 / Cm_de                             (4.4-6)
sixdof_trim: all six force/moment balances of the airframe model (A-67, A-71, A-73, A-75) with
beta = P = Q = R = 0, solved for (Vc, Theta, delta_a, delta_e, delta_r, Phi) by scipy root at the
US76 atmosphere, with the full database (CL_de, CD_de, Mach dependence).
moment_trim: the surfaces that zero the three angular accelerations (A-75-a) at a given
airframe state, which need not be a steady glide (the release of table 5.4-1 is not one).
residual_norm: Euclidean norm of the airframe derivative (A-67..A-76) at the trim point.
"""
import dataclasses
import math
import pathlib

import numpy as np
import yaml
from numpy.polynomial import polynomial as npoly

from wires_plant.aero_database import CHAPTER4_FILE, AeroDatabase
from wires_plant.airframe import PLANT_OPTIONS, AirPoint, airframe_derivative
from wires_plant.atmosphere import G0, us1976
from wires_plant.vehicle import VehicleParameters


@dataclasses.dataclass(frozen=True)
class TrimResult:
    """A trimmed glide (SI, rad). flight_path = Theta - alpha (wings level, beta = 0)."""
    model: str
    alpha_rad: float
    airspeed_mps: float
    pitch_rad: float
    flight_path_rad: float
    elevator_rad: float
    aileron_rad: float
    rudder_rad: float
    roll_rad: float
    altitude_m: float
    density_kgm3: float
    mach: float
    residual_norm: float

    def x1(self):
        """Airframe state [Vc, alpha, beta, P, Q, R, Phi, Theta] at the trim."""
        return np.array([self.airspeed_mps, self.alpha_rad, 0.0, 0.0, 0.0, 0.0, self.roll_rad, self.pitch_rad])

    def controls_ade(self):
        return np.array([self.aileron_rad, self.elevator_rad, self.rudder_rad])

    def as_dict(self):
        """CLI form (degrees where the name says so)."""
        return {"model": self.model, "alpha_deg": math.degrees(self.alpha_rad),
                "airspeed_mps": self.airspeed_mps, "pitch_deg": math.degrees(self.pitch_rad),
                "flight_path_deg": math.degrees(self.flight_path_rad),
                "elevator_deg": math.degrees(self.elevator_rad),
                "aileron_deg": math.degrees(self.aileron_rad), "rudder_deg": math.degrees(self.rudder_rad),
                "roll_deg": math.degrees(self.roll_rad), "altitude_m": self.altitude_m,
                "density_kgm3": self.density_kgm3, "mach": self.mach, "residual_norm": self.residual_norm}


def _check_alpha(alpha_rad):
    if not (math.isfinite(alpha_rad) and abs(alpha_rad) < math.radians(45.0)):
        raise ValueError("alpha_rad must be finite and within +-45 deg")


def chapter4_environment(path=None):
    """Table 4.4-3: (altitude_m, gravity_mps2, density_kgm3)."""
    env = yaml.safe_load(pathlib.Path(path or CHAPTER4_FILE).read_text())["environment"]
    return float(env["altitude_m"]), float(env["gravity_mps2"]), float(env["density_kgm3"])


def chapter4_trim(alpha_rad, density_kgm3=None, gravity_mps2=None, altitude_m=None, path=None):
    """Chapter-4 trim (4.4-3, 4.4-4 corrected, 4.4-6); density, gravity and altitude (used for
    the reported Mach only) default to table 4.4-3."""
    _check_alpha(alpha_rad)
    data = yaml.safe_load(pathlib.Path(path or CHAPTER4_FILE).read_text())
    aero, vehicle = data["aerodynamics"], data["vehicle"]
    table_altitude, table_gravity, table_density = chapter4_environment(path)
    altitude = table_altitude if altitude_m is None else float(altitude_m)
    rho = table_density if density_kgm3 is None else float(density_kgm3)
    g = table_gravity if gravity_mps2 is None else float(gravity_mps2)
    if not (math.isfinite(rho) and rho > 0.0):
        raise ValueError("density_kgm3 must be finite and > 0")
    if not (math.isfinite(g) and g > 0.0):
        raise ValueError("gravity_mps2 must be finite and > 0")
    alpha_deg = math.degrees(alpha_rad)
    cl = float(npoly.polyval(alpha_deg, aero["CL_poly_deg"]))
    cd = float(npoly.polyval(alpha_deg, aero["CD_poly_deg"]))
    cm0 = float(npoly.polyval(alpha_deg, aero["Cm0_poly_deg"]))
    if cl <= 0.0:
        raise ValueError(f"alpha_rad {alpha_rad:.6g}: CL = {cl:.4g} <= 0, no steady glide (4.4-3)")
    gamma = math.atan(-cd / cl)                                                   # (4.4-3)
    airspeed = math.sqrt(-2.0 * vehicle["mass_kg"] * g * math.sin(gamma)
                         / (rho * vehicle["wing_area_m2"] * cd))                 # (4.4-4) corrected
    elevator = -cm0 / (aero["Cm_delta_e_per_deg"] * math.degrees(1.0))          # (4.4-6), Cm_de per rad
    speed_of_sound = us1976(altitude).speed_of_sound_mps
    result = TrimResult("chapter4", alpha_rad, airspeed, gamma + alpha_rad, gamma, elevator, 0.0, 0.0,
                        0.0, altitude, rho, airspeed / speed_of_sound, 0.0)
    residual = airframe_derivative(result.x1(), result.controls_ade(),
                                   AirPoint(rho, speed_of_sound, g), VehicleParameters.chapter4(path),
                                   AeroDatabase.chapter4(path), PLANT_OPTIONS)
    return dataclasses.replace(result, residual_norm=float(np.linalg.norm(residual)))


def sixdof_trim(alpha_rad, altitude_m, vehicle=None, db=None, gravity_mps2=G0, air=None):
    """Steady straight glide at alpha, beta = 0, over all six balances (scipy root, hybr).

    The air point is the US76 atmosphere at altitude_m and gravity_mps2 unless `air` is given."""
    _check_alpha(alpha_rad)
    vehicle = vehicle or VehicleParameters.load()
    db = db or AeroDatabase.load()
    if air is None:
        atm = us1976(altitude_m)
        air = AirPoint(atm.density_kgm3, atm.speed_of_sound_mps, float(gravity_mps2))

    def residual(x):
        airspeed, pitch, da, de, dr, roll = x
        x1 = [airspeed, alpha_rad, 0.0, 0.0, 0.0, 0.0, roll, pitch]
        return airframe_derivative(x1, (da, de, dr), air, vehicle, db, PLANT_OPTIONS)[:6]

    # initial guess: (4.4-3, 4.4-4, 4.4-6) with the database's static coefficients at Mach 0.5
    c = db.coefficients(alpha_rad, 0.5)
    if c.CL <= 0.0:
        raise ValueError(f"alpha_rad {alpha_rad:.6g}: CL <= 0, no steady glide")
    gamma = math.atan(-c.CD / c.CL)
    guess_v = math.sqrt(-2.0 * vehicle.mass_kg * air.gravity * math.sin(gamma)
                        / (air.density * vehicle.wing_area_m2 * c.CD))
    guess = [guess_v, gamma + alpha_rad, 0.0, -c.Cm / c.Cm_de, 0.0, 0.0]
    from scipy.optimize import root   # on use: most node processes never trim
    solution = root(residual, guess, method="hybr", options={"xtol": 1e-14})
    airspeed, pitch, da, de, dr, roll = solution.x
    norm = float(np.linalg.norm(residual(solution.x)))
    if not (solution.success or norm < 1e-9) or airspeed <= 0.0:
        raise ValueError(f"alpha_rad {alpha_rad:.6g}: no 6-DOF trim found ({solution.message})")
    x1 = [airspeed, alpha_rad, 0.0, 0.0, 0.0, 0.0, roll, pitch]
    norm = float(np.linalg.norm(airframe_derivative(x1, (da, de, dr), air, vehicle, db, PLANT_OPTIONS)))
    return TrimResult("sixdof", alpha_rad, float(airspeed), float(pitch), float(pitch - alpha_rad),
                      float(de), float(da), float(dr), float(roll), float(altitude_m), air.density,
                      float(airspeed / air.speed_of_sound), norm)


RATE_ROWS = slice(3, 6)            # P_dot, Q_dot, R_dot of the airframe derivative (A-75-a)


def moment_trim(x1, air, vehicle=None, db=None):
    """[delta_a, delta_e, delta_r] [rad] with P_dot = Q_dot = R_dot = 0 (A-75-a) at the airframe
    state x1 = [Vc, alpha, beta, P, Q, R, Phi, Theta] and AirPoint `air`, the full model
    (PLANT_OPTIONS, Cm_alphadot with the alpha_dot of x1 included). The moments are affine in the
    surfaces but for the |delta_e| drag term (A-47-b), so the affine solution is refined by
    scipy root. Raises ValueError if no trim is found."""
    vehicle = vehicle or VehicleParameters.load()
    db = db or AeroDatabase.load()
    x1 = np.asarray(x1, dtype=float)

    def residual(controls):
        return airframe_derivative(x1, controls, air, vehicle, db, PLANT_OPTIONS)[RATE_ROWS]

    free = residual(np.zeros(3))
    columns = np.column_stack([residual(np.eye(3)[i]) - free for i in range(3)])
    guess = np.linalg.lstsq(columns, -free, rcond=None)[0]
    from scipy.optimize import root   # on use: most node processes never trim
    solution = root(residual, guess, method="hybr", options={"xtol": 1e-14})
    if not (solution.success or np.linalg.norm(residual(solution.x)) < 1e-12):
        raise ValueError(f"x1 {x1.tolist()}: no moment trim found ({solution.message})")
    return solution.x
