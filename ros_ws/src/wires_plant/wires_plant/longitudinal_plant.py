"""The chapter-4 longitudinal airframe (wires_plant.longitudinal) as a plant: `step`, `outputs`.

State x1 = [Vc, alpha, Q, Theta] of (4.2-5) with the constant density and gravity of table 4.4-3,
plus the flight-path kinematics (distance along the heading, height: Vc cos/sin(Theta - alpha)),
which the chapter-4 model does not feed back. Elevator delta_e = mean of the elevons (wire order
elevon_left, elevon_right, rudder; (5.4-1)); rudder and differential elevon have no effect. No
wind (the chapter-4 model has no wind input). Each step is RK4 with `substeps` sub-steps and the
surfaces extrapolated by their rates from the step start (and clipped to `surface_limits_rad`),
as the plant node's lockstep protocol says (docs/DESIGN.md section 4).
"""
import math

import numpy as np

from wires_plant.atmosphere import G0
from wires_plant.frames import geodetic_rates, quat_from_euler, quat_to_dcm, quat_to_euler
from wires_plant.sixdof import PlantOutputs


class LongitudinalPlant:
    """Plant of a LongitudinalModel started at x1 = [Vc, alpha, Q, Theta] (SI, rad)."""

    def __init__(self, model, x1, height_m, density_kgm3, heading_rad=0.0, latitude_rad=0.0,
                 longitude_rad=0.0, substeps=4, surface_limits_rad=None):
        """density_kgm3: the model's constant density (table 4.4-3), for the air data and forces;
        surface_limits_rad: symmetric travel limit of the surfaces (None = none)."""
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if not (math.isfinite(density_kgm3) and density_kgm3 > 0.0):
            raise ValueError(f"density_kgm3 must be finite and > 0, got {density_kgm3}")
        values = (height_m, heading_rad, latitude_rad, longitude_rad)
        if not all(math.isfinite(v) for v in values):
            raise ValueError("height_m, heading_rad, latitude_rad and longitude_rad must be finite")
        self.model, self.substeps, self.density = model, substeps, float(density_kgm3)
        self.heading, self.origin = float(heading_rad), (float(latitude_rad), float(longitude_rad))
        self._limit = None if surface_limits_rad is None else float(surface_limits_rad)
        self._per_metre = (geodetic_rates(latitude_rad, 0.0, (1.0, 0.0, 0.0))[0],   # d lat / d north
                           geodetic_rates(latitude_rad, 0.0, (0.0, 1.0, 0.0))[1])   # d lon / d east
        vehicle = model.vehicle
        self._area, self._mass, self._iyy = (vehicle.wing_area_m2, vehicle.mass_kg,
                                             vehicle.inertia_kgm2[1, 1])
        self.time = 0.0
        self.state = np.r_[np.asarray(x1, dtype=float), 0.0, float(height_m)]   # x1, along, height
        if self.state.shape != (6,) or not np.all(np.isfinite(self.state)):
            raise ValueError(f"x1 must be 4 finite values [Vc, alpha, Q, Theta], got {x1!r}")
        self._surfaces = np.zeros(3)

    def _derivative(self, state, elevator):
        x1 = state[:4]
        rates = np.empty(6)
        rates[:4] = self.model.derivative(x1, elevator)                             # (4.2-5)
        gamma = x1[3] - x1[1]
        rates[4], rates[5] = x1[0] * math.cos(gamma), x1[0] * math.sin(gamma)
        return rates

    def _clip(self, value):
        return value if self._limit is None else min(max(value, -self._limit), self._limit)

    def step(self, dt, surface_state):
        """Advance by dt [s]; surface_state = (positions[3], rates[3]) [rad, rad/s] at the current time."""
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0 s, got {dt}")
        positions, rates = (np.asarray(v, dtype=float) for v in surface_state)
        if positions.shape != (3,) or rates.shape != (3,) or not np.all(np.isfinite(positions + rates)):
            raise ValueError("surface_state must be (positions[3], rates[3]), finite")
        elevator, elevator_rate = 0.5 * (positions[0] + positions[1]), 0.5 * (rates[0] + rates[1])
        h = dt / self.substeps
        x = self.state
        for j in range(self.substeps):
            tau = j * h
            de0, de_mid, de1 = (self._clip(elevator + elevator_rate * s)
                                for s in (tau, tau + 0.5 * h, tau + h))
            k1 = self._derivative(x, de0)
            k2 = self._derivative(x + 0.5 * h * k1, de_mid)
            k3 = self._derivative(x + 0.5 * h * k2, de_mid)
            k4 = self._derivative(x + h * k3, de1)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"longitudinal state became non-finite at t = {self.time + dt} s")
        self.state = x
        self.time += dt
        self._surfaces = np.array([self._clip(p + r * dt) for p, r in zip(positions, rates)])

    def outputs(self):
        """PlantOutputs at the current time (lateral states zero, ground velocity = air velocity)."""
        airspeed, alpha, q, pitch, along, height = (float(v) for v in self.state)
        elevator = 0.5 * (self._surfaces[0] + self._surfaces[1])
        q_dot = float(self.model.derivative(self.state[:4], elevator)[2])
        cl, cd = self.model.coefficients(alpha, airspeed)[:2]
        pressure = 0.5 * self.density * airspeed ** 2
        ca, sa = math.cos(alpha), math.sin(alpha)
        force = pressure * self._area * np.array([cl * sa - cd * ca, 0.0, -cl * ca - cd * sa])
        quaternion = np.asarray(quat_from_euler(0.0, pitch, self.heading), dtype=float)
        velocity_body = np.array([airspeed * ca, 0.0, airspeed * sa])
        north, east = along * math.cos(self.heading), along * math.sin(self.heading)
        specific_force = force / self._mass
        return PlantOutputs.of(
            time=self.time, position_ned=np.array([north, east, -height]),
            latitude_rad=self.origin[0] + north * self._per_metre[0],
            longitude_rad=self.origin[1] + east * self._per_metre[1], height_m=height,
            quaternion_wxyz=quaternion, velocity_body=velocity_body,
            velocity_ned=quat_to_dcm(quaternion) @ velocity_body, rates_body=np.array([0.0, q, 0.0]),
            specific_force_body=specific_force, angular_accel_body=np.array([0.0, q_dot, 0.0]),
            euler=np.array(quat_to_euler(quaternion)), airspeed=airspeed, alpha=alpha, beta=0.0,
            mach=float(self.model.mach(airspeed)), dynamic_pressure=pressure, density=self.density,
            flight_path_angle=pitch - alpha, course=self.heading,
            wind_ned=np.zeros(3), aero_force_body=force,
            aero_moment_body=np.array([0.0, self._iyy * q_dot, 0.0]),
            load_factor_body=specific_force / G0, surfaces=self._surfaces.copy(),
            atmosphere_clamped=False)
