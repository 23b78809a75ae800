# Default guidance target and GA settings of the WIRES#015 return flight (docs/DESIGN.md section 9).
# The thesis (section 5.4) does not give the target: we return toward the launch area, east of the
# start 35deg20'50.9"N 117deg48'33.1"W (table 5.4-1), which is the map_ned origin.
# The point is the one of scenarios/return_flight.yaml (guidance.target):
#   latitude 35.3474722 deg, longitude -117.48 deg  ->  0 m north, 29 924 m east of the start
#   (WGS84 local tangent plane: east = N(lat) cos(lat) dlon, N = prime-vertical radius).
# Heading 90 deg: the glide starts westbound (yaw -90 deg) and must turn round to land eastbound.
target:
  north_m: 0.0                 # [m] map_ned north of the target
  east_m: 29924.0              # [m] map_ned east of the target
  heading_deg: 90.0            # [deg] final heading (azimuth of the air-relative velocity)
  latitude_deg: 35.3474722     # [deg] same point, for reference
  longitude_deg: -117.48       # [deg]
guidance:
  population: 50               # [-] individuals (table C-1)
  generations: 200             # [-] generations per plan (table C-1)
  warm_start_generations: 0    # [-] generations of a warm-started re-plan (0 = generations)
  mutation_rate: 0.3           # [-] uniform mutation probability (table C-1)
  blend_alpha: 0.5             # [-] BLX-alpha extent (thesis: "blend crossover", extent not given)
  harmonics: 3                 # [-] Fourier harmonics of the bank series (C-2-b), 8 genes
  bank_limit_deg: 60.0         # [deg] Phi_lim of (C-2-b) (not given in the thesis)
  omega_min_radps: 0.002       # [rad/s] range of the series frequency gene omega (not given)
  omega_max_radps: 0.015       # [rad/s] (0.015: about one fundamental period per 20 km glide;
                               # the GA hits target and heading far more often than with 0.05)
  alpha_high_deg: 20.0         # [deg] alpha at and above the switch altitude (appendix C)
  alpha_low_deg: 12.0          # [deg] alpha below it (appendix C)
  alpha_switch_altitude_m: 12000.0  # [m] (appendix C)
  weight_range: 1.0            # [-] w_range of (C-3-a)
  weight_distance: 1.0         # [-] w_dis of (C-3-a)
  weight_azimuth: 1000.0       # [-] w_azi of (C-3-a)
  azimuth_in_degrees: true     # P_azi (C-3-d) with the heading error in degrees (unit not stated
                               # in the thesis; degrees make w_azi = 1000 "large", genetic.py)
  terminal_altitude_m: 0.0     # [m] prediction ends here (table C-1: sea level)
  prediction_step_s: 6.0       # [s] RK4 step of the GA's prediction (see test_point_mass.py)
  max_prediction_time_s: 3000.0  # [s] an individual still airborne then is penalised
  replan_period_s: 20.0        # [s] re-plan every 20 s of glide (appendix C)
  warm_start_fraction: 0.2     # [-] share of the population seeded from the previous plan
  warm_start_spread: 0.05      # [-] gene noise of the seeded copies, fraction of the gene range
  bank_lag_s: 0.4              # [s] bank transient in the prediction (= command filter, 5.4)
  filter_time_constant_s: 0.4  # [s] first-order command filter (section 5.4)
  reach_tolerance_m: 500.0     # [m] predicted miss above which the target is flagged out of reach
  heading_tolerance_deg: 5.0   # [deg] predicted heading error above which it is flagged
  wind_shear: true             # include the steady-wind gradient terms in the prediction
  seed: 3                      # [-] GA seed (numpy Generator)
