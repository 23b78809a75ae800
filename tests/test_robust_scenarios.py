"""The control side of issue 15's robustness scenarios (scenarios/robust/), each flight shortened to
its point and flown by the bare loop (the graph's flight bit for bit, tests/test_bare.py).

- rate_limit_60, first_order_fast: with a 60 deg/s servo the thesis law (PD on the state at
  1 Hz) stays in the rate-limit limit cycle after the release transient, as the pre-flight check
  predicts; the scenarios' law (1 Hz reference model, 0.6 Hz feedback, INDI) leaves the limits.
- aero_error, cg_aft: INDI measures the truth's moment error in flight: its elevator correction
  is 15 % of the elevator deflection (Cm_de -15 %) and -(dx / cbar) C_N / Cm_de for the CG 3 cm
  aft (A-49), C_N from the measured specific force.

The full flights (miss, heading error, saturation, alpha RMS, thesis law against the new law)
are tabled in README.md.
"""
import math

import numpy as np
import pytest

from wires_bringup.bare import run_bare
from wires_control.analysis.preflight import preflight_check
from wires_msgs.scenario import SCENARIO_DIR, load_scenario
from wires_plant.configure import model_aero_database, model_vehicle

ROBUST = SCENARIO_DIR / "robust"
# the thesis's attitude law and start in place of scenarios/robust_flight_software.yaml's
THESIS_LAW = ["control.law=hdi", "control.feedback_omega_hz=null", "control.authority_error_deg=null",
              "control.roll_reserve_deg=0",
              "actuators.initial_deflection=zero"]
SETTLED_S = (30.0, 60.0)      # after the release transient (dynamic pressure below 1 kPa)


def scenario(name, duration_s, *overrides):
    return load_scenario(ROBUST / f"{name}.yaml",
                         [f"simulation.duration_s={duration_s}", *overrides])


def saturation_after_release(recording, limit_rad):
    """Share of the surface commands at the command limit within SETTLED_S, per surface."""
    commands = recording.series["surface_command"]
    window = (commands.t >= SETTLED_S[0]) & (commands.t <= SETTLED_S[1])
    return {name: float(np.mean(np.abs(commands[name][window]) >= limit_rad * (1.0 - 1e-9)))
            for name in ("elevon_left", "elevon_right", "rudder")}


def indi_correction(recording, axis, window):
    """Mean INDI correction [deg] of `axis` (delta_a, delta_e, delta_r) in the controller's
    diagnostics within the time window."""
    values = [float(v[f"indi_correction.{axis}_deg"]) for t, v in recording.diagnostics["control"]
              if window[0] <= t <= window[1]]
    return float(np.mean(values))


@pytest.mark.parametrize("name", ["rate_limit_60", "first_order_fast"])
def test_rate_limited_servo_thesis_law_limit_cycles_the_scenarios_law_holds(name):
    """After the release transient the scenario's law keeps every surface off its limits; the
    pre-flight check finds the thesis law's loop unstable or marginal on this servo and passes
    the scenario's. rate_limit_60 also flies the thesis law: its surfaces stay at the limits
    (the limit cycle) more than 80 % of the time."""
    flown = scenario(name, SETTLED_S[1])
    limit = math.radians(flown.control.command_limit_deg)
    assert preflight_check(flown)["status"] == "ok"
    assert preflight_check(scenario(name, 1, *THESIS_LAW))["status"] in ("marginal", "unstable")
    held = saturation_after_release(run_bare(flown).recording, limit)
    assert max(held.values()) < 0.02, held
    if name == "rate_limit_60":
        thesis = saturation_after_release(
            run_bare(scenario(name, SETTLED_S[1], *THESIS_LAW)).recording, limit)
        assert min(thesis.values()) > 0.8, thesis


def test_aero_error_indi_measures_the_elevator_power_loss():
    """Cm_de 15 % low: the servo model's elevator is at its 20 deg stop in the alpha-20 deg
    phase, and the moment model credits it with 1/0.85 of what it does: INDI's elevator
    correction is 0.15 delta_e = -3.0 deg, to 0.01 deg (the rest is the inversion model's
    neglected terms, below 0.001 deg in the default flight)."""
    recording = run_bare(scenario("aero_error", 40)).recording
    state = recording.series["surface_state"]
    window = (25.0, 40.0)
    mask = (state.t >= window[0]) & (state.t <= window[1])
    elevator = math.degrees(float(np.mean(0.5 * (state["elevon_left"] + state["elevon_right"])[mask])))
    assert elevator == pytest.approx(-20.0, abs=0.05)   # the roll reserve lends roll a little
    assert indi_correction(recording, "delta_e", window) == pytest.approx(0.15 * elevator, abs=0.01)


def test_cg_aft_indi_measures_the_cg_moment():
    """CG 3 cm aft: the lift pitches the real vehicle up by dM = dx q S C_N (A-49); INDI's
    elevator correction is -(dx / cbar) C_N / Cm_de (about 3.1 deg at alpha 20 deg), C_N from the
    measured specific force, Cm_de from the model's database, to 1 %."""
    flown = scenario("cg_aft", 40)
    recording = run_bare(flown).recording
    window = (25.0, 40.0)
    vehicle, db = model_vehicle(flown), model_aero_database(flown)
    air, accel = recording.series["air_data"], recording.series["accel"]
    mask = (air.t >= window[0]) & (air.t <= window[1])
    normal_force = -vehicle.mass_kg * np.interp(air.t[mask], accel.t,
                                                accel["specific_force_body"][:, 2])
    c_n = normal_force / (air["dynamic_pressure"][mask] * vehicle.wing_area_m2)
    cm_de = np.array([db.coefficients(a, m).Cm_de for a, m in zip(air["alpha"][mask],
                                                                  air["mach"][mask])])
    dx = flown.truth.cg_offset_m.dx
    expected = math.degrees(float(np.mean(-(dx / vehicle.mean_chord_m) * c_n / cm_de)))
    assert expected == pytest.approx(3.1, abs=0.2)
    assert indi_correction(recording, "delta_e", window) == pytest.approx(expected, rel=0.01)


# campaign_dispersed.yaml's run 81 (docs/campaign_dispersed): a truth whose elevons can hardly
# trim alpha 20 deg (Cm_de x 0.80, CG 1.6 cm high), with its release state
RUN_81 = ["truth.aero.CL.scale=1.165", "truth.aero.CD.scale=0.9376", "truth.aero.Cm.scale=0.9308",
          "truth.aero.Cm_de.scale=0.8049", "truth.aero.Cm_q.scale=0.9437",
          "truth.aero.Cy_beta.scale=0.9599", "truth.aero.Cl_beta.scale=0.836",
          "truth.aero.Cl_p.scale=1.16", "truth.aero.Cl_da.scale=0.982",
          "truth.aero.Cn_beta.scale=1.049", "truth.aero.Cn_r.scale=1.079",
          "truth.aero.Cn_dr.scale=0.9001", "truth.mass_scale=0.9216",
          "truth.inertia_scale.xx=1.037", "truth.inertia_scale.yy=0.9563",
          "truth.inertia_scale.zz=1.006", "truth.ixz_offset_kgm2=169.3",
          "truth.cg_offset_m.dx=-0.002531", "truth.cg_offset_m.dz=-0.01559",
          "truth.actuators.omega_scale=1.082", "truth.actuators.zeta_scale=1.174",
          "plant.initial.altitude_m=19923", "plant.initial.airspeed_mps=79.05",
          "plant.initial.alpha_deg=5.675", "plant.initial.beta_deg=-0.5637",
          "plant.initial.roll_deg=-1.193", "plant.initial.yaw_deg=-91.35"]


def test_roll_reserve_keeps_the_sideslip_loop_closed_at_the_elevons_stop():
    """Run 81's truth holds both elevons at the -20 deg stop for pitch in the alpha-20 deg phase.
    With the thesis's pitch priority (roll_reserve_deg 0) no differential is left: from 20 to
    50 s the sideslip limit-cycles (RMS above 5 deg) with the rudder at its stops most of the
    time; with the robust flight software's reserve (2.5 deg) beta stays within 0.5 deg RMS and
    the rudder off its stops."""
    def lateral(*overrides):
        recording = run_bare(load_scenario(
            SCENARIO_DIR / "robust_flight_software.yaml",
            ["simulation.duration_s=50", *overrides, *RUN_81])).recording
        air, commands = recording.series["air_data"], recording.series["surface_command"]
        beta = np.degrees(air["beta"][air.t >= 20.0])
        rudder = np.abs(commands["rudder"][commands.t >= 20.0])
        return float(np.sqrt(np.mean(beta ** 2))), float(np.mean(rudder >= math.radians(20.0) * (1 - 1e-9)))
    beta_rms, rudder_stopped = lateral("control.roll_reserve_deg=0")
    assert beta_rms > 5.0 and rudder_stopped > 0.5, (beta_rms, rudder_stopped)
    beta_rms, rudder_stopped = lateral()
    assert beta_rms < 0.5 and rudder_stopped < 0.01, (beta_rms, rudder_stopped)
