# NAL TM-600 table-1 airframe (short-period model, U0 = 40 m/s) with the pitch SAS
# u = K_q (q + T_q q_dot) and a first-order servo T_a, flown through Dryden turbulence
# (TM-600 2.10-2.13; MIL-F-8785C light, L = 50 m as table 1). sigma_q of the recording is
# compared with the Lyapunov prediction (3.20): ./scripts/analyze tm600 --fly
extends: return_flight.yaml

simulation:
  loop_rate_hz: 100.0          # [Hz]
  duration_s: 200.0            # [s] sigma_q sampling error ~ 0.54 / sqrt(200 s) = 3.9 %

plant:
  model: short_period
  wind_rate_hz: 100.0          # [Hz] the gust recorded at every step (sigma_wg check)
  initial:
    altitude_m: 1000.0         # [m] MIL-F-8785C light: sigma_w = 2.22 m/s (table 1: 2.0 m/s)

environment:
  wind: {profile: calm, direction_from_deg: 270.0, scale: 0.0}
  turbulence:
    enabled: true
    intensity: light
    sigma_scale: 1.0
    scale_length_m: 50.0       # [m] Dryden L of table 1
    seed: 2

control:
  law: sas
  sas:
    gain_kq: 0.6               # [rad/(rad/s)] K_q (TM-600 section 4)
    lead_tq_s: 0.2             # [s] T_q (TM-600 figure 13 case T_q = T_a = 0.2 s)

actuators:
  model: first_order           # TM-600 (2.4)
  time_constant_s: 0.2         # [s] T_a
