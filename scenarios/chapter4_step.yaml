# Thesis chapter 4 (section 4.4, table 4.4-1): alpha step 5 -> 12 deg of the longitudinal model
# (tables 4.4-2..4.4-4: constant density 0.736 kg/m^3, g 9.806 m/s^2, Iyy 1138 kg m^2) under the
# single-input HDI (4.2-22), PD pseudo-input at 1 Hz, second-order elevator servo at 4 Hz.
# Run with plant + actuators + controller (no guidance: control.alpha_command_deg is the step).
# Other frequency ratios: --set actuators.omega_hz=1 (diverges), =2 (converges slowly).
extends: return_flight.yaml

simulation:
  loop_rate_hz: 200.0          # [Hz] controller/servo sampling of the continuous experiment
  duration_s: 10.0             # [s] table 4.4-1

plant:
  model: chapter4
  integrator_substeps: 4       # [-] RK4 sub-steps per loop step
  initial:                     # glide trim at alpha_deg (4.4-1..4.4-6, wires_plant.trim):
    altitude_m: 5000.0         # [m] table 4.4-3 (the model holds density and gravity constant)
    airspeed_mps: 161.04       # [m/s] not used: the trim gives 161.04 m/s
    alpha_deg: 5.0             # [deg] start of the step
    pitch_deg: -16.81          # [deg] not used: the trim gives -16.81 deg
    yaw_deg: 90.0              # [deg] heading east

environment:
  wind: {profile: calm, direction_from_deg: 270.0, scale: 0.0}   # the chapter-4 model has no wind

control:
  law: hdi_longitudinal
  pseudo_input: pd             # (4.2-23)
  omega_hz: 1.0                # [Hz] omega_alpha (table 4.4-1)
  alpha_command_deg: 12.0      # [deg] end of the step, commanded from t = 0
  command_limit_deg: 90.0      # [deg] table 4.4-1 has no elevator limit; 90 (the schema's
                               #   maximum) is reached only by the diverging 1:1 case, whose
                               #   oscillation still doubles every second (chapter 5's 20 deg
                               #   turns it into a bounded limit cycle of ~115 % overshoot)

actuators:
  model: second_order          # (A-83-a)
  omega_hz: 4.0                # [Hz] omega_delta_e (table 4.4-1: 1, 2, 4, 10 Hz)
  elevon_travel_deg: 90.0      # [deg] no travel limit in the thesis experiment
  rudder_travel_deg: 90.0
  rate_limit_dps: 10000.0      # [deg/s] none (the schema's maximum)
