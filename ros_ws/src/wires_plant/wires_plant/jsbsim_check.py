"""Cross-check of the plant against JSBSim (PyPI `jsbsim`, a test dependency) on the same
vehicle: the aircraft of wires_plant.jsbsim_aircraft, the same initial state, the same Earth
(rotating WGS-84, J2) and atmosphere (US76), still air, open loop.

Both fly the same surface positions held over each step (zero-order hold: the plant gets zero
surface rates, JSBSim sets its surface properties before each run()), either fixed deflections
or the surface time series of a recorded flight. The plant steps at the loop step (10 ms, RK4,
converged to 1e-5 deg/s there); JSBSim runs JSBSIM_SUBSTEPS frames per step, since its
Adams-Bashforth integrators at 10 ms are off by up to 0.4 deg/s in roll rate behind the
step-wise surface inputs of a recorded flight (docs/DESIGN.md). Compared every step over the flight: altitude,
airspeed, alpha, beta, body rates (relative to the Earth) and Euler angles (local NED); JSBSim's
airspeed, alpha and beta are taken from its propagated state (its aero/* outputs lag one step).
docs/DESIGN.md "JSBSim cross-check" gives the tolerances and explains the deviations.
"""
import dataclasses
import math
import os
import pathlib
import tempfile
import time

import numpy as np

from wires_plant.aero_database import AeroDatabase
from wires_plant.earth import EarthModel
from wires_plant.environment import Environment
from wires_plant.frames import velocity_from_air_angles
from wires_plant.jsbsim_aircraft import SURFACE_PROPERTIES, write_aircraft
from wires_plant.sixdof import InitialCondition, SixDofPlant
from wires_plant.vehicle import VehicleParameters
from wires_plant.wind import read_csv_columns

FT = 0.3048
DATA_DIR = pathlib.Path(__file__).resolve().parent / "data" / "jsbsim"
RECORDED_SURFACES = DATA_DIR / "default_flight_surfaces.csv"
QUANTITIES = ("altitude", "airspeed", "alpha", "beta", "p", "q", "r", "roll", "pitch", "yaw")
UNITS = {"altitude": "m", "airspeed": "m/s", **{q: "deg" for q in ("alpha", "beta", "roll",
                                                                    "pitch", "yaw")},
         **{q: "deg/s" for q in ("p", "q", "r")}}
# largest allowed |ours - JSBSim| over 60 s: about twice the deviation left when both step
# sizes go to zero (docs/DESIGN.md "JSBSim cross-check")
TOLERANCES = {"altitude": 0.5, "airspeed": 0.01, "alpha": 0.01, "beta": 0.01, "p": 0.1,
              "q": 0.02, "r": 0.01, "roll": 0.1, "pitch": 0.01, "yaw": 0.15}
JSBSIM_SUBSTEPS = 10
WRAPPED = {"roll", "yaw"}
# JSBSim integrators (simulation/integrator/...): 4 = Adams-Bashforth 3 for every state, its
# most accurate multistep choice for rates and positions (defaults: Euler for the rotational
# rates and the attitude)
JSBSIM_INTEGRATORS = {"rate/rotational": 4, "rate/translational": 4, "position/rotational": 4,
                      "position/translational": 4}


@dataclasses.dataclass(frozen=True)
class CrossCheck:
    """An open-loop flight flown by both: start state, step, surfaces per step [rad]."""
    initial: InitialCondition
    dt: float
    surfaces: np.ndarray        # [steps, 3] elevon_left, elevon_right, rudder


def default_initial() -> InitialCondition:
    """The default scenario's start (table 5.4-1): 20 km, 80 m/s, alpha 5 deg, heading west."""
    from wires_plant.configure import initial_condition
    from wires_msgs.scenario import load_scenario
    return initial_condition(load_scenario())


def fixed_deflections(duration_s=60.0, dt=0.01, elevator_deg=-2.0, aileron_deg=0.2,
                      rudder_deg=0.0) -> CrossCheck:
    """Constant surfaces (delta_e, delta_a, delta_r in the thesis mixing, 5.4-1)."""
    from wires_plant.surfaces import mix
    positions = mix(math.radians(aileron_deg), math.radians(elevator_deg), math.radians(rudder_deg))
    steps = int(round(duration_s / dt))
    return CrossCheck(default_initial(), dt, np.tile(positions, (steps, 1)))


def recorded_surfaces(duration_s=60.0, path=RECORDED_SURFACES) -> CrossCheck:
    """The surface positions of a recorded default flight (CSV: time_s and the three surfaces
    in rad, one row per loop step)."""
    table = read_csv_columns(path)
    t = table["time_s"]
    surfaces = np.column_stack([table[name] for name in ("elevon_left", "elevon_right", "rudder")])
    dt = float(np.median(np.diff(t)))
    steps = min(int(round(duration_s / dt)), len(t))
    return CrossCheck(default_initial(), dt, surfaces[:steps])


def our_plant(case: CrossCheck, vehicle=None, db=None) -> SixDofPlant:
    vehicle, db = vehicle or VehicleParameters.load(), db or AeroDatabase.load()
    return SixDofPlant(vehicle, db, case.initial, substeps=1, earth=EarthModel.load("wgs84"),
                       environment=Environment(sample_time_s=case.dt))


def jsbsim_exec(case: CrossCheck, root_dir, vehicle=None, db=None, substeps=1):
    """A JSBSim FGFDMExec with the written aircraft, at the case's start state, its frame
    dt / substeps."""
    import jsbsim
    write_aircraft(root_dir, vehicle, db)
    os.environ.setdefault("JSBSIM_DEBUG", "0")     # no start-up banner on stdout (--json)
    fdm = jsbsim.FGFDMExec(str(root_dir), None)
    fdm.set_debug_level(0)
    if not fdm.load_model("wires015"):
        raise RuntimeError("JSBSim could not load the written aircraft")
    fdm.set_dt(case.dt / substeps)
    for name, value in JSBSIM_INTEGRATORS.items():
        fdm[f"simulation/integrator/{name}"] = value
    i = case.initial
    u, v, w = velocity_from_air_angles(i.airspeed_mps, i.alpha_rad, i.beta_rad) / FT
    for name, value in {"ic/lat-geod-rad": i.latitude_rad, "ic/long-gc-rad": i.longitude_rad,
                        "ic/h-sl-ft": i.height_m / FT, "ic/u-fps": u, "ic/v-fps": v,
                        "ic/w-fps": w, "ic/phi-rad": i.roll_rad, "ic/theta-rad": i.pitch_rad,
                        "ic/psi-true-rad": i.yaw_rad % (2 * math.pi),
                        "ic/p-rad_sec": i.rates_body[0], "ic/q-rad_sec": i.rates_body[1],
                        "ic/r-rad_sec": i.rates_body[2]}.items():
        fdm[name] = value
    _set_surfaces(fdm, case.surfaces[0])
    if not fdm.run_ic():
        raise RuntimeError("JSBSim run_ic failed")
    return fdm


def _set_surfaces(fdm, positions):
    for name, value in zip(SURFACE_PROPERTIES, positions):
        fdm[name] = float(value)


def _ours_sample(out) -> tuple:
    return (out.altitude, out.airspeed, out.alpha, out.beta, *out.rates_body, *out.euler)


def _jsbsim_sample(fdm) -> tuple:
    u, v, w = fdm["velocities/u-fps"] * FT, fdm["velocities/v-fps"] * FT, fdm["velocities/w-fps"] * FT
    airspeed = math.sqrt(u * u + v * v + w * w)
    return (fdm["position/h-sl-ft"] * FT, airspeed, math.atan2(w, u), math.asin(v / airspeed),
            fdm["velocities/p-rad_sec"], fdm["velocities/q-rad_sec"], fdm["velocities/r-rad_sec"],
            fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], fdm["attitude/psi-rad"])


def fly_both(case: CrossCheck, root_dir=None) -> dict:
    """{"time", "ours": {quantity: SI}, "jsbsim": {...}} over the case."""
    with tempfile.TemporaryDirectory(prefix="wires_jsbsim_") as scratch:
        fdm = jsbsim_exec(case, root_dir or scratch, substeps=JSBSIM_SUBSTEPS)
        plant = our_plant(case)
        rows_ours, rows_jsbsim = [_ours_sample(plant.outputs())], [_jsbsim_sample(fdm)]
        zero = (0.0, 0.0, 0.0)
        for positions in case.surfaces:
            _set_surfaces(fdm, positions)
            for _ in range(JSBSIM_SUBSTEPS):
                fdm.run()
            plant.step(case.dt, (positions, zero))
            rows_ours.append(_ours_sample(plant.outputs()))
            rows_jsbsim.append(_jsbsim_sample(fdm))
    t = case.dt * np.arange(len(rows_ours))
    return {"time": t, "ours": dict(zip(QUANTITIES, np.array(rows_ours).T)),
            "jsbsim": dict(zip(QUANTITIES, np.array(rows_jsbsim).T))}


def compare(flights: dict) -> dict:
    """Per quantity: largest |ours - JSBSim| (report units), its time, mean deviation, the
    tolerance and pass/fail."""
    result = {}
    for name in QUANTITIES:
        d = flights["ours"][name] - flights["jsbsim"][name]
        if name in WRAPPED:
            d = (d + math.pi) % (2 * math.pi) - math.pi
        scale = 1.0 if UNITS[name].startswith("m") else 180.0 / math.pi
        worst = int(np.argmax(np.abs(d)))
        deviation = float(abs(d[worst]) * scale)
        result[name] = {"unit": UNITS[name], "max_deviation": deviation,
                        "at_time_s": float(flights["time"][worst]),
                        "mean_deviation": float(np.mean(d) * scale),
                        "tolerance": TOLERANCES[name], "passed": deviation <= TOLERANCES[name]}
    return result


# what a JSBSim plant would read each step for the messages the plant node publishes
# (odometry, navsat, accel, air data): the counterpart of our outputs()
JSBSIM_OUTPUTS = (
    "position/lat-geod-rad", "position/long-gc-rad", "position/h-sl-ft", "attitude/phi-rad",
    "attitude/theta-rad", "attitude/psi-rad", "velocities/u-fps", "velocities/v-fps",
    "velocities/w-fps", "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
    "accelerations/a-pilot-x-ft_sec2", "accelerations/a-pilot-y-ft_sec2",
    "accelerations/a-pilot-z-ft_sec2", "accelerations/pdot-rad_sec2",
    "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2", "velocities/vt-fps",
    "aero/alpha-rad", "aero/beta-rad", "velocities/mach", "aero/qbar-psf",
    "atmosphere/rho-slugs_ft3", "flight-path/gamma-rad", "flight-path/psi-gt-rad")


def step_rates(steps=3000, repeats=3) -> dict:
    """Steps per second on the same aircraft, flight and Earth (rotating WGS-84), measured
    alternately in this process (median of `repeats`): the plant's step() and JSBSim's run()
    at the same 10 ms (`*_step_only`), and each with its outputs as a plant node needs them
    (our advance(), the step and its outputs as the plant loop calls it; JSBSim's
    JSBSIM_OUTPUTS read from its property tree). The surface state is float arrays, as the
    actuators' messages deliver it."""
    case = fixed_deflections(duration_s=steps * 0.01)
    rates = {"ours": [], "jsbsim": [], "ours_step_only": [], "jsbsim_step_only": []}
    surface_state = (np.array(case.surfaces[0], dtype=float), np.zeros(3))

    def timed(label, body):
        started = time.perf_counter()
        for _ in range(steps):
            body()
        rates[label].append(steps / (time.perf_counter() - started))

    with tempfile.TemporaryDirectory(prefix="wires_jsbsim_") as scratch:
        for _ in range(repeats):
            plant, fdm = our_plant(case), jsbsim_exec(case, scratch)
            timed("ours_step_only", lambda: plant.step(case.dt, surface_state))
            timed("jsbsim_step_only", fdm.run)
            plant, fdm = our_plant(case), jsbsim_exec(case, scratch)
            timed("ours", lambda: plant.advance(case.dt, surface_state))
            timed("jsbsim", lambda: (fdm.run(), [fdm[name] for name in JSBSIM_OUTPUTS]))
    median = {label: float(np.median(values)) for label, values in rates.items()}
    return {"steps_per_s": median["ours"], "jsbsim_steps_per_s": median["jsbsim"],
            "ratio": median["ours"] / median["jsbsim"],
            "steps_per_s_step_only": median["ours_step_only"],
            "jsbsim_steps_per_s_step_only": median["jsbsim_step_only"],
            "ratio_step_only": median["ours_step_only"] / median["jsbsim_step_only"]}
