"""The plant's side of the lockstep loop (no ROS): owns simulation time, steps the plant of
`configure.build_plant`, ends the run, and says which outputs go out at each step.

    loop = PlantLoop(scenario)
    loop.start()                          # step 0; loop.outputs, loop.due_outputs()
    while not loop.end_reason:
        ... answer step loop.k with the surface state (positions[3], rates[3]) ...
        loop.step(surface_state)          # integrate to step k+1

After `start()` and every `step()`, `end_reason` is '' while the flight goes on; otherwise the
run is over: 'terminal_altitude' or 'duration' (the step's outputs still go out, as the final
ones), or 'diverged: ...' / 'error: ...' (no outputs: `sent` is False). Navsat and wind go out
every plant.navsat_rate_hz / plant.wind_rate_hz (the steps k that are multiples of their sample
period) and at the final step; the others at every step (docs/DESIGN.md section 4). The plant
node (wires_plant.plant_node) and the bare loop (wires_bringup.bare) both step this class.
"""
import math
import operator

import numpy as np

from wires_msgs.contract import AccelData, NamedValues, NavSatData, OdometryData, wire
from wires_msgs.scenario import sample_steps
from wires_msgs.timebase import seconds_to_ns, step_ns
from wires_plant.configure import build_plant
from wires_plant.sixdof import OUTPUT_SIZE, PlantOutputs

# Output topic keys in publishing order: what the guidance and the controller wait for first,
# the clock last.
OUTPUT_KEYS = ("odometry", "air_data", "navsat", "wind", "accel", "clock")
# PlantOutputs -> the contract value of each output topic (wires_msgs.contract.encode)
OUTPUT_VALUES = {
    "odometry": lambda stamp, out: OdometryData(
        stamp, out.position_ned, out.quaternion_wxyz, out.velocity_body, out.rates_body),
    "air_data": lambda stamp, out: NamedValues(stamp, (
        out.airspeed, out.alpha, out.beta, out.mach, out.dynamic_pressure, out.density,
        out.altitude, out.flight_path_angle, out.course)),
    "navsat": lambda stamp, out: NavSatData(stamp, out.latitude_rad, out.longitude_rad,
                                            out.height_m),
    "wind": lambda stamp, out: (stamp, out.wind_ned),
    "accel": lambda stamp, out: AccelData(stamp, out.specific_force_body, out.angular_accel_body),
    "clock": lambda stamp, out: stamp,
}



def _wire_items(key: str):
    """An itemgetter of the wire floats of output `key` out of PlantOutputs.values when
    contract.wire sends values of the array unchanged (found by sending two probes whose values
    are their own indices, and those plus one half); None when it converts them (navsat's
    degrees) or sends none (the clock)."""
    sent = [wire(key, OUTPUT_VALUES[key](0, PlantOutputs.over(
        0.0, np.arange(OUTPUT_SIZE) + offset)))[1] for offset in (0.0, 0.5)]
    indices = [int(value) for value in sent[0]]
    if len(indices) > 1 and sent == [tuple(map(float, indices)),
                                     tuple(index + 0.5 for index in indices)]:
        return operator.itemgetter(*indices)
    return None


# output key -> itemgetter of its wire floats in PlantOutputs.values (None: through the value)
WIRE_ITEMS = {key: _wire_items(key) for key in OUTPUT_KEYS}


def advance_of(model):
    """model.advance(dt, surface_state): the step and then its outputs in one call (the 6-DOF
    plant's is one compiled call); for a model without it, step() then outputs()."""
    advance = getattr(model, "advance", None)
    if advance is not None:
        return advance

    def step_then_outputs(dt, surface_state):
        model.step(dt, surface_state)
        return model.outputs()
    return step_then_outputs


class PlantLoop:
    """Plant, time and the end of the run for one scenario."""

    def __init__(self, scenario):
        sim = scenario.simulation
        self.model, self.environment = build_plant(scenario)
        self.step_ns = step_ns(sim.loop_rate_hz)
        self.dt = self.step_ns * 1e-9
        self.k = 0
        self.stamp_ns = 0
        self.end_ns = seconds_to_ns(sim.duration_s)
        self.terminal_altitude = sim.terminal_altitude_m
        self.divergence_angle = math.radians(sim.divergence_angle_deg)
        sample_every = sample_steps(scenario)
        # the due outputs of each step k by k modulo the sample periods' common multiple
        self._cycle = math.lcm(1, *sample_every.values())
        self._due = tuple(tuple(key for key in OUTPUT_KEYS
                                if (every := sample_every.get(key)) is None
                                or phase % every == 0) for phase in range(self._cycle))
        self.end_reason = ""
        self.sent = False           # the outputs of step k go out
        self.outputs = None         # PlantOutputs of the last step sent
        self._items = None          # its values as floats (output_wire)
        # step + outputs in one call where the model has it (SixDofPlant: one compiled call)
        self._advance = advance_of(self.model)

    def start(self) -> bool:
        """Outputs of step 0; True when they go out."""
        return self._sample()

    def step(self, surface_state) -> bool:
        """Integrate step k -> k+1 under surface_state = (positions[3], rates[3]) [rad, rad/s],
        valid at t_k; True when the outputs of step k+1 go out."""
        try:
            out = self._advance(self.dt, surface_state)
        except ValueError as error:
            return self._end(f"error: plant: {error}")
        self.k += 1
        self.stamp_ns = self.k * self.step_ns
        return self._sample(out)

    def _end(self, reason: str) -> bool:
        self.end_reason, self.sent = reason, False
        return False

    def _sample(self, out=None) -> bool:
        """Check and keep the outputs of step k (out: from the step; None: asked now)."""
        if out is None:
            try:
                out = self.model.outputs()
            except ValueError as error:
                return self._end(f"error: plant outputs: {error}")
        divergence = self.divergence(out)
        if divergence:
            return self._end(f"diverged: {divergence}")
        self.outputs, self._items = out, None
        self.environment.set_air_path(out.airspeed, out.course)   # frozen-field gusts/turbulence
        if out.altitude <= self.terminal_altitude:
            self.end_reason = "terminal_altitude"
        elif self.stamp_ns >= self.end_ns:
            self.end_reason = "duration"
        self.sent = True
        return True

    def stop(self, reason: str):
        """End the run from outside (e.g. 'until', a timeout) after the step sent last."""
        if not self.end_reason:
            self.end_reason = reason

    def divergence(self, out) -> str:
        """Why the flight has left the envelope ('' while it has not)."""
        values = (out.airspeed, out.alpha, out.beta, out.altitude, *out.rates_body)
        if not all(map(math.isfinite, values)):
            return "non-finite plant state"
        for name, angle in (("alpha", out.alpha), ("beta", out.beta)):
            if abs(angle) > self.divergence_angle:
                return (f"|{name}| = {math.degrees(abs(angle)):.1f} deg beyond "
                        f"simulation.divergence_angle_deg = {math.degrees(self.divergence_angle):g}")
        return ""

    def due_outputs(self) -> tuple:
        """The output keys that go out at step k, in OUTPUT_KEYS order (sampled topics on their
        sample steps and at the final step)."""
        return OUTPUT_KEYS if self.end_reason else self._due[self.k % self._cycle]

    def output(self, key: str):
        """The contract value of output `key` at step k (wires_msgs.contract.encode)."""
        return OUTPUT_VALUES[key](self.stamp_ns, self.outputs)

    def output_wire(self, key: str) -> tuple:
        """(stamp_ns, wire floats) of output `key` at step k: wires_msgs.contract.wire of
        `output(key)`, read straight out of the outputs' array where the wire sends its values
        unchanged (WIRE_ITEMS)."""
        items = WIRE_ITEMS[key]
        if items is None:
            return wire(key, self.output(key))
        if self._items is None:
            self._items = self.outputs.values.tolist()
        return self.stamp_ns, items(self._items)

    def diagnostic_values(self) -> dict:
        """Time, step and the flight state of the last outputs (diagnostics and progress)."""
        out = self.outputs
        values = {"time_s": self.stamp_ns * 1e-9, "step": self.k}
        if out is not None:
            values.update({
                "altitude_m": out.altitude, "airspeed_mps": out.airspeed, "mach": out.mach,
                "alpha_deg": math.degrees(out.alpha), "beta_deg": math.degrees(out.beta),
                "roll_deg": math.degrees(out.euler[0]), "pitch_deg": math.degrees(out.euler[1]),
                "yaw_deg": math.degrees(out.euler[2]),
                "latitude_deg": math.degrees(out.latitude_rad),
                "longitude_deg": math.degrees(out.longitude_rad),
                "north_m": float(out.position_ned[0]), "east_m": float(out.position_ned[1]),
                "atmosphere_clamped": out.atmosphere_clamped})
        database = getattr(self.model, "db", None)          # the short-period model has none
        if database is not None:
            values.update({f"aero_clamped.{k}": v for k, v in database.clamp_counts.items()})
        return values
