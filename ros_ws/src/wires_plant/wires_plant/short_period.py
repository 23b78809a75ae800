"""TM-600 linear short-period airframe (states w, q) with vertical gust input.

Model: TM-600 (2.1), (2.2) with the corrected derivative definitions of REFERENCE A.1:
    w' = Z_w w + U0 q + Z_de de - Z_w w_g                                          (2.1)
    q' = M'_w w + M'_q q + M'_de de - M'_w w_g - M''_w w_g'                        (2.2), (2.3)
    M'_w = M_w + Z_w M_wdot, M'_q = M_q + U0 M_wdot, M'_de = M_de + Z_de M_wdot,
    M''_w = M_wdot - M_q / U0  (the printed M''_w = M'_w - M_q/U0 is wrong).
w is the vertical (stability z, down) velocity, w_g the gust along the same axis (air moving
down), so the air-relative angle of attack perturbation is (w - w_g) / U0.
"""
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.linalg import expm

from wires_plant.atmosphere import G0, clamp_altitude, us1976
from wires_plant.frames import quat_from_euler, quat_to_euler
from wires_plant.sixdof import PlantOutputs

TABLE1_PATH = Path(__file__).parent / "data" / "tm600_table1.yaml"


@dataclass(frozen=True)
class ShortPeriodDerivatives:
    """Dimensional stability-axis derivatives of TM-600 table 1 (SI, per rad)."""
    airspeed: float       # U0 [m/s]
    Z_w: float            # [1/s]
    Z_delta_e: float      # [m/s^2/rad]
    M_w: float            # [1/(m s)]
    M_w_dot: float        # [1/m]
    M_q: float            # [1/s]
    M_delta_e: float      # [1/s^2/rad]

    def __post_init__(self):
        for name, value in vars(self).items():
            if not math.isfinite(value):
                raise ValueError(f"ShortPeriodDerivatives.{name} must be finite")
        if self.airspeed <= 0.0:
            raise ValueError("ShortPeriodDerivatives.airspeed must be > 0 m/s")

    @property
    def M_w_prime(self):          # REFERENCE A.1
        return self.M_w + self.Z_w * self.M_w_dot

    @property
    def M_q_prime(self):
        return self.M_q + self.airspeed * self.M_w_dot

    @property
    def M_delta_e_prime(self):
        return self.M_delta_e + self.Z_delta_e * self.M_w_dot

    @property
    def M_w_double_prime(self):   # coefficient of w_g' (REFERENCE A.1 correction)
        return self.M_w_dot - self.M_q / self.airspeed

    def state_matrices(self):
        """TM-600 (2.3): A1 (2x2) and B1 (2x3) for x = [w, q], u = [de, w_g, w_g']."""
        A1 = np.array([[self.Z_w, self.airspeed], [self.M_w_prime, self.M_q_prime]])
        B1 = np.array([[self.Z_delta_e, -self.Z_w, 0.0],
                       [self.M_delta_e_prime, -self.M_w_prime, -self.M_w_double_prime]])  # A.2 item 1
        return A1, B1

    def characteristic_polynomial(self):
        """Delta(s) coefficients, descending powers (TM-600 3.1)."""
        return np.array([1.0, -(self.Z_w + self.M_q_prime),
                         self.Z_w * self.M_q_prime - self.airspeed * self.M_w_prime])

    def elevator_numerator(self):
        """N_de^q(s), descending powers (TM-600 3.1)."""
        return np.array([self.M_delta_e_prime, self.Z_delta_e * self.M_w_prime - self.Z_w * self.M_delta_e_prime])

    def gust_numerator(self):
        """N_wg^q(s) = -{M''_w s + (M'_w - Z_w M''_w)} s with Delta q = N_de de + N_wg w_g (A.2 item 2)."""
        m2 = self.M_w_double_prime
        return -np.array([m2, self.M_w_prime - self.Z_w * m2, 0.0])


@dataclass(frozen=True)
class TM600Case:
    """TM-600 table 1: airframe plus the gust and turbulence parameters."""
    derivatives: ShortPeriodDerivatives
    gust_amplitude_mps: float     # V_m
    gust_length_m: float          # d_m
    dryden_scale_length_m: float  # L
    dryden_sigma_mps: float       # sigma_wg


def load_tm600_table1(path=None):
    """TM600Case from data/tm600_table1.yaml (or a file of the same layout)."""
    data = yaml.safe_load(Path(path or TABLE1_PATH).read_text())
    try:
        derivatives = ShortPeriodDerivatives(airspeed=float(data["flight"]["airspeed_mps"]),
                                             **{k: float(v) for k, v in data["derivatives"].items()})
        return TM600Case(derivatives, float(data["gust_1cos"]["amplitude_mps"]), float(data["gust_1cos"]["length_m"]),
                         float(data["dryden"]["scale_length_m"]), float(data["dryden"]["sigma_mps"]))
    except (KeyError, TypeError) as error:
        raise ValueError(f"{path or TABLE1_PATH}: bad TM-600 table layout ({error})") from error


class ShortPeriodPlant:
    """TM-600 short-period airframe as a plant: `step(dt, surface_state)`, `outputs()`.

    Elevator de = mean of the elevons (wire order elevon_left, elevon_right, rudder; rudder and
    differential elevon have no effect). The gust w_g is the down component of
    wind_ned(t, position_ned) (TM-600's stability z axis in level flight). To avoid w_g' (white for
    Dryden turbulence) the state q~ = q + M''_w w_g is integrated, which is (2.2) exactly:
        w'  = Z_w w + U0 q~ + Z_de de - (Z_w + U0 M''_w) w_g
        q~' = M'_w w + M'_q q~ + M'_de de - (M'_w + M'_q M''_w) w_g,   theta' = q~ - M''_w w_g
    Each step is exact for de and w_g linear in time over the step (first-order hold).
    """

    def __init__(self, derivatives=None, wind_ned=None, wind_rate_ned=None, altitude_m=0.0):
        self.derivatives = derivatives or load_tm600_table1().derivatives
        if not math.isfinite(altitude_m):
            raise ValueError("altitude_m must be finite")
        self.altitude_m = float(altitude_m)
        self.wind_ned = wind_ned
        self.wind_rate_ned = wind_rate_ned
        d = self.derivatives
        m2 = d.M_w_double_prime
        self._A = np.array([[d.Z_w, d.airspeed, 0.0], [d.M_w_prime, d.M_q_prime, 0.0], [0.0, 1.0, 0.0]])
        self._B = np.array([[d.Z_delta_e, -(d.Z_w + d.airspeed * m2)],
                            [d.M_delta_e_prime, -(d.M_w_prime + d.M_q_prime * m2)],
                            [0.0, -m2]])
        self._transitions = {}
        self.reset()

    def reset(self, w=0.0, q=0.0, pitch=0.0, time=0.0):
        """Initial perturbation state: w [m/s], q [rad/s], pitch [rad] at time [s]."""
        if not all(math.isfinite(v) for v in (w, q, pitch, time)):
            raise ValueError("w, q, pitch and time must be finite")
        self.time = float(time)
        self._gust, self._gust_slope = self._vertical_gust(self.time), 0.0
        self._x = [float(w), q + self.derivatives.M_w_double_prime * self._gust, float(pitch)]
        self._surfaces = (0.0, 0.0, 0.0)

    def _position(self, t):
        return np.array([self.derivatives.airspeed * t, 0.0, -self.altitude_m])

    def _vertical_gust(self, t):
        return 0.0 if self.wind_ned is None else float(self.wind_ned(t, self._position(t))[2])

    def _transition(self, dt):
        """Rows [Phi | Gamma0 | Gamma1] (3 x 7) of the exact first-order-hold step over dt."""
        rows = self._transitions.get(dt)
        if rows is None:
            n, m = self._A.shape[0], self._B.shape[1]
            M = np.zeros((n + 2 * m, n + 2 * m))
            M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = self._A, self._B, np.eye(m)
            rows = self._transitions[dt] = expm(M * dt)[:n]
        return rows

    def step(self, dt, surface_state):
        """Advance by dt [s]; surface_state = (positions[3], rates[3]) [rad, rad/s] at the current time."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError("dt must be finite and > 0 s")
        positions, rates = surface_state
        positions, rates = tuple(map(float, positions)), tuple(map(float, rates))
        if len(positions) != 3 or len(rates) != 3 or not all(map(math.isfinite, positions + rates)):
            raise ValueError("surface_state must be (positions[3], rates[3]), finite")
        elevator, elevator_rate = 0.5 * (positions[0] + positions[1]), 0.5 * (rates[0] + rates[1])
        gust_end = self._vertical_gust(self.time + dt)
        gust_slope = (gust_end - self._gust) / dt
        x = self._transition(dt) @ np.array((*self._x, elevator, self._gust, elevator_rate, gust_slope))
        if not math.isfinite(x.sum()):
            raise ValueError(f"short-period state became non-finite at t = {self.time + dt} s")
        self._x = x.tolist()
        self.time += dt
        self._gust, self._gust_slope = gust_end, gust_slope
        self._surfaces = tuple(p + r * dt for p, r in zip(positions, rates))

    @property
    def state(self):
        """(w [m/s], q [rad/s], pitch [rad]) at the current time."""
        return self._x[0], self._x[1] - self.derivatives.M_w_double_prime * self._gust, self._x[2]

    def outputs(self):
        """PlantOutputs at the current time. Not modelled (TM-600 has no mass, position, lateral
        motion): aero force/moment are zeros, latitude/longitude 0, position = U0 t north."""
        d = self.derivatives
        w, q, pitch = self.state
        gust = self._gust
        gust_rate = (self._gust_slope if self.wind_rate_ned is None
                     else float(self.wind_rate_ned(self.time, self._position(self.time))[2]))
        elevator = 0.5 * (self._surfaces[0] + self._surfaces[1])
        q_dot = (d.M_w_prime * w + d.M_q_prime * q + d.M_delta_e_prime * elevator
                 - d.M_w_prime * gust - d.M_w_double_prime * gust_rate)             # (2.2), (2.3)
        normal = d.Z_w * (w - gust) + d.Z_delta_e * elevator                       # w' - U0 q, (2.1)
        quaternion = np.asarray(quat_from_euler(0.0, pitch, 0.0), dtype=float)
        velocity_body = np.array([d.airspeed, 0.0, w])
        c, s = math.cos(pitch), math.sin(pitch)
        velocity_ned = np.array([c * d.airspeed + s * w, 0.0, -s * d.airspeed + c * w])
        height, clamped = clamp_altitude(self.altitude_m)
        atm = us1976(height)
        specific_force = np.array([0.0, 0.0, normal])
        wind = (np.zeros(3) if self.wind_ned is None
                else np.asarray(self.wind_ned(self.time, self._position(self.time)), dtype=float))
        return PlantOutputs.of(
            time=self.time, position_ned=self._position(self.time), latitude_rad=0.0, longitude_rad=0.0,
            height_m=self.altitude_m, quaternion_wxyz=quaternion, velocity_body=velocity_body,
            velocity_ned=velocity_ned, rates_body=np.array([0.0, q, 0.0]), specific_force_body=specific_force,
            angular_accel_body=np.array([0.0, q_dot, 0.0]), euler=np.array(quat_to_euler(quaternion)),
            airspeed=d.airspeed, alpha=(w - gust) / d.airspeed, beta=0.0,
            mach=d.airspeed / atm.speed_of_sound_mps, dynamic_pressure=0.5 * atm.density_kgm3 * d.airspeed ** 2,
            density=atm.density_kgm3,
            flight_path_angle=math.atan2(-velocity_ned[2], velocity_ned[0]), course=0.0, wind_ned=wind,
            aero_force_body=np.zeros(3), aero_moment_body=np.zeros(3), load_factor_body=specific_force / G0,
            surfaces=np.array(self._surfaces), atmosphere_clamped=bool(clamped))
