"""Chapter-4 longitudinal airframe of the thesis: x1 = [Vc, alpha, Q, Theta], input delta_e.

    x1_dot = f1(x1) + g1(x1) delta_e                                  (4.2-5), (4.2-6-a)

with the f/g terms of (4.2-7), the vehicle of table 4.4-2, the environment of table 4.4-3 and the
Mach-0.7 fit of table 4.4-4 (`data/chapter4.yaml`, the fit through `AeroDatabase.chapter4()`).
Constant altitude, gravity and density, as the thesis's simulation.
Corrections (shared REFERENCE.md B.1): f13 carries c-bar as (4.2-3) does (4.2-7-c omits it);
Cm_q and Cm_alpha_dot are per rad of cbar Q/(2V) and cbar alpha_dot/(2V); alpha_dot = f12
contains Q, not Q_dot or delta_e (C_L,de = C_D,de = 0), so the Cm_alpha_dot term is substituted
explicitly; J34 of (4.3-25-34) has no minus sign.
"""
import math

import numpy as np

from wires_plant.aero_database import COEFFICIENT_NAMES, AeroDatabase
from wires_plant.atmosphere import us1976
from wires_plant.trim import chapter4_environment
from wires_plant.vehicle import VehicleParameters

STATES = ("airspeed", "alpha", "pitch_rate", "pitch")
_CL, _CD, _CM, _CM_DE, _CM_Q, _CM_AD = (COEFFICIENT_NAMES.index(n) for n in
                                        ("CL", "CD", "Cm", "Cm_de", "Cm_q", "Cm_alphadot"))
_SLOPE_STEP_RAD = 1e-6      # central differences of the (piecewise-linear) coefficient tables
_SLOPE_STEP_MACH = 1e-6


class LongitudinalModel:
    """f1, g1 of (4.2-7) and their Jacobian (4.3-24/25) for x1 = [Vc, alpha, Q, Theta].

    Defaults: the vehicle of table 4.4-2 (`VehicleParameters.chapter4()`), the environment of
    table 4.4-3 (`trim.chapter4_environment()`) and the Mach-0.7 fit of table 4.4-4
    (`AeroDatabase.chapter4()`). Any AeroDatabase works (Mach = Vc / speed of sound of US-1976 at
    the altitude; CL_de, CD_de, CL_q are not used, as in the chapter-4 model).
    """

    def __init__(self, vehicle=None, aero=None, environment=None):
        """environment = (altitude_m, gravity_mps2, density_kgm3)."""
        self.vehicle = VehicleParameters.chapter4() if vehicle is None else vehicle
        self.aero = AeroDatabase.chapter4() if aero is None else aero
        altitude, gravity, density = chapter4_environment() if environment is None else environment
        for name, value in (("gravity_mps2", gravity), ("density_kgm3", density)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"environment {name} must be finite and > 0, got {value}")
        v = self.vehicle
        self.gravity = float(gravity)
        self.mean_chord = v.mean_chord_m
        self._speed_of_sound = float(us1976(altitude).speed_of_sound_mps)
        self._mach_independent = np.size(getattr(self.aero, "mach", ())) == 1
        self._force = density * v.wing_area_m2 / (2.0 * v.mass_kg)                  # rho S / (2 m)
        self._moment = (density * v.wing_area_m2 * v.mean_chord_m
                        / (2.0 * v.inertia_kgm2[1, 1]))                            # rho S cbar / (2 Iyy)

    # --- aerodynamics ------------------------------------------------------------------------
    def mach(self, airspeed):
        return airspeed / self._speed_of_sound

    def coefficients(self, alpha, airspeed):
        """(CL, CD, Cm0, Cm_de, Cm_q, Cm_alphadot) at alpha [rad], Vc [m/s]."""
        c = self.aero.coefficient_vector(float(alpha), self.mach(float(airspeed)))
        return c[_CL], c[_CD], c[_CM], c[_CM_DE], c[_CM_Q], c[_CM_AD]

    # --- dynamics (4.2-7) ------------------------------------------------------------------
    def drift_and_gain(self, x):
        """(f1(x1), g13(x1)): f1 = [f11, f12, f13, f14] (4.2-7-a..d), f13 with c-bar (REFERENCE B.1);
        g13 = rho V^2 S cbar Cm_de / (2 Iyy) (4.2-7-g), the Q_dot per rad of delta_e."""
        airspeed, alpha, q, pitch = (float(v) for v in x)
        self._check_airspeed(airspeed)
        cl, cd, cm0, cm_de, cm_q, cm_ad = self.coefficients(alpha, airspeed)
        gamma = pitch - alpha
        f11 = -self.gravity * math.sin(gamma) - self._force * airspeed ** 2 * cd         # (4.2-7-a)
        f12 = q + self.gravity / airspeed * math.cos(gamma) - self._force * airspeed * cl  # (4.2-7-b)
        pressure = self._moment * airspeed ** 2
        f13 = pressure * (cm0 + self.mean_chord / (2.0 * airspeed) * (cm_q * q + cm_ad * f12))  # (4.2-7-c)
        return np.array([f11, f12, f13, q]), pressure * cm_de                           # (4.2-7-d, g)

    def drift(self, x):
        """f1(x1) of (4.2-7-a..d)."""
        return self.drift_and_gain(x)[0]

    def control_gain(self, x):
        """g13 of (4.2-7-g)."""
        return self.drift_and_gain(x)[1]

    def derivative(self, x, delta_e):
        """x1_dot = f1 + g1 delta_e (4.2-5)."""
        xdot, gain = self.drift_and_gain(x)
        xdot[2] += gain * delta_e
        return xdot

    def alpha_dot_gradient(self, x):
        """d f12 / d x1 = [J21, J22, J23, J24] (4.3-25-21..24), row 2 of `jacobian`."""
        airspeed, alpha, q, pitch = (float(v) for v in x)
        self._check_airspeed(airspeed)
        g, gamma = self.gravity, pitch - alpha
        cl = self.coefficients(alpha, airspeed)[0]
        (dcl, *_), (dcl_v, *_) = self._all_slopes(alpha, airspeed, (_CL,))
        return np.array([-g / airspeed ** 2 * math.cos(gamma) - self._force * cl
                         - self._force * airspeed * dcl_v,
                         g / airspeed * math.sin(gamma) - self._force * airspeed * dcl,
                         1.0,
                         -g / airspeed * math.sin(gamma)])

    def jacobian(self, x, delta_e=0.0):
        """d(f1 + g1 delta_e)/dx1 (4.3-24/25; J34 without the spurious minus, REFERENCE B.1)."""
        airspeed, alpha, q, pitch = (float(v) for v in x)
        self._check_airspeed(airspeed)
        g = self.gravity
        gamma = pitch - alpha
        cl, cd, cm0, cm_de, cm_q, cm_ad = self.coefficients(alpha, airspeed)
        (dcl, dcd, dcm0, dcm_de, dcm_q, dcm_ad), slopes_v = self._all_slopes(alpha, airspeed)
        dcl_v, dcd_v, dcm0_v, dcm_de_v, dcm_q_v, dcm_ad_v = slopes_v
        f12 = q + g / airspeed * math.cos(gamma) - self._force * airspeed * cl
        jac = np.zeros((4, 4))
        jac[0] = [-2.0 * self._force * airspeed * cd - self._force * airspeed ** 2 * dcd_v,  # (4.3-25-11)
                  g * math.cos(gamma) - self._force * airspeed ** 2 * dcd,               # (4.3-25-12)
                  0.0,
                  -g * math.cos(gamma)]                                                  # (4.3-25-14)
        jac[1] = [-g / airspeed ** 2 * math.cos(gamma) - self._force * cl
                  - self._force * airspeed * dcl_v,                                      # (4.3-25-21)
                  g / airspeed * math.sin(gamma) - self._force * airspeed * dcl,         # (4.3-25-22)
                  1.0,
                  -g / airspeed * math.sin(gamma)]                                       # (4.3-25-24)
        k, half_chord = self._moment, 0.5 * self.mean_chord
        static = cm0 + cm_de * delta_e
        rates = cm_q * q + cm_ad * f12
        damping = k * half_chord * airspeed                                   # rho S cbar^2 V / (4 Iyy)
        jac[2] = [2.0 * k * airspeed * static + k * airspeed ** 2 * (dcm0_v + dcm_de_v * delta_e)
                  + k * half_chord * rates
                  + damping * (dcm_q_v * q + dcm_ad_v * f12 + cm_ad * jac[1, 0]),        # (4.3-25-31)
                  k * airspeed ** 2 * (dcm0 + dcm_de * delta_e)
                  + damping * (dcm_q * q + dcm_ad * f12 + cm_ad * jac[1, 1]),            # (4.3-25-32)
                  damping * (cm_q + cm_ad),                                              # (4.3-25-33)
                  damping * cm_ad * jac[1, 3]]                                           # (4.3-25-34)
        jac[3, 2] = 1.0
        return jac

    def _all_slopes(self, alpha, airspeed, idx=(_CL, _CD, _CM, _CM_DE, _CM_Q, _CM_AD)):
        """d/dalpha and d/dVc of the coefficients idx (default: CL, CD, Cm0, Cm_de, Cm_q,
        Cm_alphadot) by central differences; no Mach slope for a single-Mach database."""
        idx = list(idx)
        mach = self.mach(airspeed)
        table = self.aero.coefficient_vector
        d_alpha = (table(alpha + _SLOPE_STEP_RAD, mach)[idx]
                   - table(alpha - _SLOPE_STEP_RAD, mach)[idx]) / (2.0 * _SLOPE_STEP_RAD)
        if self._mach_independent:
            return d_alpha, np.zeros(len(idx))
        low = max(mach - _SLOPE_STEP_MACH, 0.0)
        d_mach = ((table(alpha, mach + _SLOPE_STEP_MACH)[idx] - table(alpha, low)[idx])
                  / (mach + _SLOPE_STEP_MACH - low))
        return d_alpha, d_mach / self._speed_of_sound

    @staticmethod
    def _check_airspeed(airspeed):
        if not (math.isfinite(airspeed) and airspeed > 0.0):
            raise ValueError(f"airspeed must be finite and > 0 m/s, got {airspeed}")
