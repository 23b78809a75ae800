# WIRES#015 return flight, thesis section 5.4 (tables 5.4-1 .. 5.4-3), attitude 1.0 Hz case.
# Every field is required (or inherited with `extends: <file>`); unknown fields are errors.
# Units are in the field names; ranges are checked by wires_msgs.scenario (SCHEMA).
# Override any field on the command line: --set control.omega_hz=0.8

simulation:
  loop_rate_hz: 100.0          # [Hz] plant/control step rate, 1..10000; 1 s / rate must be whole ns
  duration_s: 900.0            # [s] stop after this much simulation time, > 0
  mode: lockstep               # lockstep (deterministic handshake) | realtime (wall-clock timer)
  realtime_factor: 1.0         # [-] realtime mode only: sim seconds per wall second, > 0
  terminal_altitude_m: 0.0     # [m] stop when the altitude falls below this
  divergence_angle_deg: 80.0   # [deg] |alpha| or |beta| beyond this (or a non-finite state)
                               #   ends the run as diverged, 1..90
  input_timeout_s: 10.0        # [s] wall time a lockstep node waits for an input before failing
  stale_after_s: 0.5           # [s] sim time after which a held input counts as stale
  diagnostics_period_s: 1.0    # [s] sim-time period of every node's diagnostics

plant:
  model: sixdof                # sixdof (thesis appendix A) | short_period (TM-600 airframe)
                               #   | chapter4 (thesis chapter-4 longitudinal model, calm air)
  earth: flat                  # sixdof only: flat (thesis appendix A: flat, non-rotating,
                               #   constant g) | wgs84 (rotating WGS-84 ellipsoid, J2 gravity)
                               #   | sphere (round Earth, point-mass gravity); data/earth.yaml
  earth_rotation: true         # wgs84 / sphere: the Earth turns (7.292115e-5 rad/s); false =
                               #   inertial Earth (flat never turns)
  vehicle_file: ""             # vehicle YAML ("" = shipped WIRES#015, table 5.4-3)
  aero_database_dir: ""        # aero CSV directory ("" = shipped representative database)
  integrator_substeps: 1       # [-] RK4 sub-steps per loop step, 1..1000
  navsat_rate_hz: 10.0         # [Hz] navsat (GNSS fix) rate, a divisor of loop_rate_hz
  wind_rate_hz: 10.0           # [Hz] wind (steady + gusts) topic rate, a divisor of loop_rate_hz
  initial:                     # table 5.4-1
    latitude_deg: 35.3474722   # [deg] 35 deg 20' 50.9" N
    longitude_deg: -117.8091944  # [deg] 117 deg 48' 33.1" W
    altitude_m: 20000.0        # [m] geometric altitude
    airspeed_mps: 80.0         # [m/s] initial airspeed
    alpha_deg: 5.0             # [deg] angle of attack
    beta_deg: 0.0              # [deg] sideslip
    roll_deg: 0.0              # [deg] ZYX Euler roll (NED)
    pitch_deg: 0.0             # [deg] ZYX Euler pitch
    yaw_deg: -90.0             # [deg] ZYX Euler yaw (heading west)
    roll_rate_dps: 0.0         # [deg/s] body rate P
    pitch_rate_dps: 0.0        # [deg/s] body rate Q
    yaw_rate_dps: 0.0          # [deg/s] body rate R

environment:
  wind:                        # steady horizontal wind (table 5.4-1: steady wind only)
    profile: moderate          # calm | moderate | strong (shared/aero AERO.md 5.2 profiles)
    direction_from_deg: 270.0  # [deg] direction the wind blows from, 0..360 (270 = westerly)
    scale: 1.0                 # [-] multiplies the profile speed, 0..10
  gusts: []                    # 1-cosine gusts, TM-600 (2.6); entries:
                               #   {start_s: [s], amplitude_mps: [m/s], length_m: [m],
                               #    axis: north|east|down}
  turbulence:                  # Dryden (TM-600 2.10-2.13, MIL-F-8785C)
    enabled: false
    intensity: light           # light | moderate | severe (MIL-F-8785C fig. 7 sigma vs altitude)
    sigma_scale: 1.0           # [-] multiplies the sigma of the table, 0..10
    scale_length_m: 533.0      # [m] Dryden scale length above 2000 ft (1750 ft)
    seed: 2                    # [-] turbulence noise seed

control:
  law: hdi                     # hdi (hierarchical dynamic inversion) | sas (TM-600 pitch SAS)
                               #   | hdi_longitudinal (chapter-4 single-input law (4.2-22))
                               #   | indi (hdi in incremental form: the measured angular
                               #   acceleration and the servo model's deflection replace the
                               #   moment model; Sieberling 2010, Smeur 2016)
  pseudo_input: pd             # pd (5.2-19) | pid (appendix D, with anti-windup)
  omega_hz: 1.0                # [Hz] attitude natural frequency of alpha, beta, bank (table 5.4-2)
  zeta: 0.7071067811865476     # [-] attitude damping, 1/sqrt(2) (table 5.4-2)
  axes:                        # per-axis values; null = use omega_hz / zeta above
    alpha: {omega_hz: null, zeta: null}
    beta: {omega_hz: null, zeta: null}
    bank: {omega_hz: null, zeta: null}
  pid_integrator_limit_deg_s: 5.0  # [deg s] PID integrator clamp (anti-windup), 0..1000
  command_limit_deg: 20.0      # [deg] elevon and rudder command limit (table 5.4-1)
  neglect: [CL_de, CD_de, CL_q]  # terms the inversion model neglects (thesis 5.2)
  singularity_condition_max: 1.0e+4  # [-] condition number of L_G L_f h (5.2-14) above which
                               #   the inversion falls back to damped least squares
  safe_bank_deg: 0.0           # [deg] bank held when the guidance command is stale (wings level)
  safe_alpha_deg: 5.0          # [deg] alpha held when the guidance command is stale
  alpha_command_deg: null      # [deg] alpha command without a guidance node (a step from
                               #   plant.initial.alpha_deg at t = 0); null = hold the safe command
  sas:                         # TM-600 pitch SAS u = K_q (q + T_q q_dot) (law: sas)
    gain_kq: 0.6               # [rad/(rad/s)] K_q
    lead_tq_s: 0.0             # [s] T_q
  feedback_omega_hz: null      # [Hz] hdi/indi with pd: model following. The command response
                               #   comes from a reference model at omega_hz/zeta (the ideal loop
                               #   4.3-7), fed forward; the PD feedback on its error runs at this
                               #   frequency, the one the servos must hold (rate limits: see the
                               #   pre-flight check). null = the thesis law (PD on the state), 0..50
  feedback_zeta: 0.7071067811865476  # [-] damping of that feedback (model following only)
  authority_error_deg: null    # [deg] hdi/indi with pd: control-power-aware bandwidth. Where
                               #   the surfaces' whole travel gives less pitch (roll, yaw)
                               #   acceleration than omega^2 times this error (low dynamic
                               #   pressure: the release), the axis's frequency is lowered until
                               #   it does not; the feedback's with feedback_omega_hz. null = the
                               #   thesis law (docs/DESIGN.md "Start-up"), 0..90
  roll_reserve_deg: 0.0        # [deg] hdi/indi: differential elevon kept from the pitch command
                               #   where an elevon would pass command_limit_deg (an elevon held at
                               #   its stop for pitch still rolls). 0 = pitch priority (5.4-1),
                               #   0..command_limit_deg

actuators:
  model: second_order          # second_order (A-83) | first_order (TM-600 2.4)
  omega_hz: 4.0                # [Hz] servo natural frequency (table 5.4-2)
  zeta: 0.7071067811865476     # [-] servo damping, 1/sqrt(2) (table 5.4-2)
  time_constant_s: 0.1         # [s] first-order servo time constant T_a (model: first_order)
  elevon_travel_deg: 20.0      # [deg] +- travel of each elevon (thesis: the 20 deg limit)
  rudder_travel_deg: 20.0      # [deg] +- rudder travel
  rate_limit_dps: 1000.0       # [deg/s] rate limit; 1000 = none, as the thesis
                               #   (AERO.md 7 suggests 60 deg/s for a physical actuator)
  initial_deflection: zero     # zero (table 5.4-1 gives none: the servos start at 0, the
                               #   thesis) | trim (servos and the controller's servo model start
                               #   at the moment trim of the model at plant.initial)
  failures: []                 # entries: {surface: elevon_left|elevon_right|rudder, time_s: [s],
                               #   mode: stuck|hard_over|zero, direction: 1|-1 (hard_over side)}

guidance:                      # thesis appendix C (table C-1); the defaults of wires_guidance
  law: ga                      # ga (appendix C genetic algorithm) | hold (constant command)
  target:                      # 18 km east of the start, back toward the launch area
    latitude_deg: 35.3473100   # [deg] (the thesis gives no target: this one is well inside the
    longitude_deg: -117.6111767  # [deg] glide's reach of ~26 km east after turning round)
    heading_deg: 90.0          # [deg] final heading (azimuth of the air-relative velocity)
    heading_reference: air     # air: heading_deg is the air-relative velocity's (the thesis's
                               #   C-3-d); ground: the ground course's, which summary.json's
                               #   final_heading_error_deg measures (the plans aim off the
                               #   crab angle of the forecast wind at the ground)
  population: 50               # [-] individuals (table C-1), 2..10000
  generations: 200             # [-] generations per plan (table C-1)
  warm_start_generations: 0    # [-] generations of a warm-started re-plan (0 = generations)
  fitness_limit: null          # [-] >= 0: the GA stops once its best fitness (C-3-a) is at or
                               #   below it (null: table C-1's fixed generations). With the
                               #   default weights the fitness is the miss in metres plus
                               #   1000 x P_azi plus P_dis (>= 1): 10 stops a plan landing within
                               #   about 9 m and 0.2 deg (./scripts/bench guidance: 3x faster)
  mutation_rate: 0.3           # [-] uniform mutation probability (table C-1)
  blend_alpha: 0.5             # [-] BLX-alpha extent of the blend crossover
  harmonics: 3                 # [-] Fourier harmonics of the bank series (C-2-b), 8 genes
  bank_limit_deg: 60.0         # [deg] bank limit Phi_lim of (C-2-b)
  omega_min_radps: 0.002       # [rad/s] range of the series frequency gene
  omega_max_radps: 0.015       # [rad/s] (about one period per glide: the GA hits target and
                               #   heading far more often than with 0.05)
  seed: 3                      # [-] GA seed
  kernel_threads: 1            # [-] threads of the GA's population glide (capped at the cores).
                               #   The plan is the same for any count. 1 bounds the plan's wall
                               #   time under CPU contention; 2 is ~1.6x faster on an idle
                               #   2-core machine, but a descheduled worker stalls each
                               #   generation (plans of 0.1 s took up to 4.5 s under load)
  replan_period_s: 20.0        # [s] re-plan every 20 s of glide (appendix C)
  prediction_step_s: 6.0       # [s] RK4 step of the point-mass prediction
  max_prediction_time_s: 3000.0  # [s] an individual still airborne then is penalised
  terminal_altitude_m: 0.0     # [m] prediction ends at this altitude (table C-1: sea level)
  weights: {range: 1.0, distance: 1.0, azimuth: 1000.0}   # w_range, w_dis, w_azi of (C-3)
  azimuth_in_degrees: true     # heading error of P_azi (C-3-d) in degrees
  alpha_schedule:              # alpha command vs altitude (appendix C)
    high_alpha_deg: 20.0       # [deg] at and above switch_altitude_m
    low_alpha_deg: 12.0        # [deg] below
    switch_altitude_m: 12000.0 # [m]
    range_alpha_deg: null      # [deg] (0, 45]: a plan out of reach is re-planned with the low
                               #   band at this alpha, kept from then on when it reaches or
                               #   lands nearer (wires_guidance.planner; null: the schedule
                               #   above throughout, appendix C)
  warm_start_fraction: 0.2     # [-] share of the population seeded from the previous plan
  warm_start_spread: 0.05      # [-] gene noise of the seeded copies, fraction of the gene range
  bank_lag_s: 0.4              # [s] bank transient in the prediction (= command filter)
  filter_time_constant_s: 0.4  # [s] first-order command filter (section 5.4); 0 = none
  bank_rate_limit_dps: null    # [deg/s] (0, 1000]: the filtered bank command changes no faster
                               #   (a re-plan's new bank is rolled into); null = the thesis's filter
  reach_tolerance_m: 500.0     # [m] predicted miss above which the target is flagged out of reach
  heading_tolerance_deg: 5.0   # [deg] predicted heading error above which it is flagged
  heading_band:                # the heading term P_azi of (C-3-d) with a band (issue 15)
    band_deg: 0.0              # [deg] 0..180: a heading error e inside it counts `weight` times,
    weight: 1.0                #   beyond it in full: (weight min(|e|,b)^2 + max(|e|-b,0)^2)/2pi
                               #   [-] 0..1; band 0 = the thesis's term (the GA then never trades
                               #   heading for miss: 4 deg costs as much as a 2.5 km miss)
  wind_shear: true             # steady-wind gradient terms in the prediction
  hold_bank_deg: 0.0           # [deg] bank command of law: hold (alpha from the schedule)
  wind_model:                  # the steady wind the guidance's prediction assumes (its forecast);
    profile: null              #   calm | moderate | strong; null = environment.wind.profile
    direction_from_deg: null   # [deg] 0..360; null = environment.wind.direction_from_deg
    scale: null                # [-] 0..10; null = environment.wind.scale
  wind_estimate:               # the guidance learns the wind it flies through (issue 15)
    enabled: false             # true: the prediction flies wind_model plus the filtered
                               #   difference (vertical included) of the measured wind = odometry
                               #   ground velocity - air-data velocity; false: wind_model alone
    time_constant_s: 3.0       # [s] first-order filter of that difference, (0, 1000]
    replan_change_mps: 2.0     # [m/s] 0..100: re-plan at once when the filtered difference has
                               #   moved this much since the plan (0 = only every replan_period_s)
  polar_estimate:              # the guidance learns the lift and drag it really has (issue 15)
    enabled: false             # true: the prediction's CL and CD are scaled by the filtered
                               #   ratio of the accelerometers' lift and drag per mass to its
                               #   model's at the same airspeed, alpha and altitude; false: the
                               #   model's trimmed polar (plant.aero_database_dir, vehicle file)
    time_constant_s: 10.0      # [s] first-order filter of both, (0, 1000]
    min_dynamic_pressure_pa: 1000.0  # [Pa] samples below it are skipped (the release's low q)
    replan_change: 0.03        # [-] 0..1: re-plan at once when a scale has moved this much
                               #   since the plan (the first estimate: at about 15 s); 0 = never
    reference: commanded       # the alpha the model is taken at: commanded (the scale then also
                               #   takes up what the vehicle does not track) or measured (the
                               #   polar's error at the alpha flown; polar_estimate.py)
    restart: false             # true: each steady command (the release's alpha, the low alpha
                               #   after the switch) restarts the filter
    prior: {lift: 1.0, drag: 1.0}  # [-] 0.5..2: the scale flown before the first sample (about
                               #   15 s; < 1 lift, > 1 drag: a glide planned short, safe side)
    warm_up_s: 0.0             # [s] 0..1000: a (re)started estimate is given once its samples
                               #   span this long (before: the previous scale, or the prior)
  replan_min_interval_s: 0.0   # [s] 0..10000: early re-plans (wind bias or polar moved) come no
                               #   sooner than this after the last plan; 0 = at the next step
  energy_reserve_m: 0.0        # [m] 0..10000: the plan arrives this high over the target (an
                               #   energy reserve against an unforeseen sink), burned off late;
                               #   0 = the thesis's plan to the terminal altitude
  reserve_release_altitude_m: 10000.0  # [m] the reserve is held in full above this altitude,
  reserve_spent_altitude_m: 3000.0     # [m] and released linearly down to 0 at this one
                               #   (terminal_altitude_m <= spent < release)
  best_reach: false            # true: a plan out of reach is re-planned without the heading
                               #   term; when that one misses too it is flown (best reach)
  node_fallback:               # a GA plan off target is re-planned as a piecewise-linear bank
    enabled: false             #   program (the reach search's, wires_guidance/node_program.py),
    nodes: 8                   #   flown when it reaches on the heading [-] 2..60 nodes
    nearest: false             # true: also flown out of reach, when it lands nearer than the
                               #   GA's plan (by 0.2 x reach_tolerance_m) on the heading

truth:                         # the real vehicle and servos, as differences from the model the
                               # flight software flies (plant.vehicle_file, plant.aero_database_dir
                               # and the actuators section); the plant and the actuators node fly
                               # the truth, the controller and the guidance keep the model.
                               # All neutral here: truth = model.
  aero:                        # per database coefficient: truth = scale * model + offset
    CL: {scale: 1.0, offset: 0.0}          # scale [-] -10..10, offset [per rad or -] -10..10
    CD: {scale: 1.0, offset: 0.0}
    Cm: {scale: 1.0, offset: 0.0}
    CL_de: {scale: 1.0, offset: 0.0}
    CD_de: {scale: 1.0, offset: 0.0}
    Cm_de: {scale: 1.0, offset: 0.0}
    CL_q: {scale: 1.0, offset: 0.0}
    Cm_q: {scale: 1.0, offset: 0.0}
    Cm_alphadot: {scale: 1.0, offset: 0.0}
    Cy_beta: {scale: 1.0, offset: 0.0}
    Cy_da: {scale: 1.0, offset: 0.0}
    Cy_dr: {scale: 1.0, offset: 0.0}
    Cy_p: {scale: 1.0, offset: 0.0}
    Cy_r: {scale: 1.0, offset: 0.0}
    Cl_beta: {scale: 1.0, offset: 0.0}
    Cl_da: {scale: 1.0, offset: 0.0}
    Cl_dr: {scale: 1.0, offset: 0.0}
    Cl_p: {scale: 1.0, offset: 0.0}
    Cl_r: {scale: 1.0, offset: 0.0}
    Cn_beta: {scale: 1.0, offset: 0.0}
    Cn_da: {scale: 1.0, offset: 0.0}
    Cn_dr: {scale: 1.0, offset: 0.0}
    Cn_p: {scale: 1.0, offset: 0.0}
    Cn_r: {scale: 1.0, offset: 0.0}
  mass_scale: 1.0              # [-] 0.5..2, real mass / model mass
  inertia_scale: {xx: 1.0, yy: 1.0, zz: 1.0}   # [-] 0.5..2 per principal moment
  ixz_offset_kgm2: 0.0         # [kg m^2] added to the product of inertia Ixz (AERO.md 2: 0 +- 300)
  cg_offset_m: {dx: 0.0, dz: 0.0}  # [m] +-1, added to the vehicle file's cg_offset_m (A-49:
                               #   moment-reference point relative to the flight CG, body axes;
                               #   a CG 3 cm aft of the model's is dx: 0.03)
  actuators:                   # real servos = scale * the actuators section (the model), 0.1..10
    omega_scale: 1.0           #   natural frequency (second order)
    zeta_scale: 1.0            #   damping (second order)
    time_constant_scale: 1.0   #   T_a (first order)
    rate_limit_scale: 1.0      #   rate limit
    travel_scale: 1.0          #   travel of each surface (the command limit stays the model's)

recording:                     # the MCAP bag of every run (read by the recorder)
  compression: zstd            # zstd | lz4 | none
  chunk_size_bytes: 1048576    # [B] MCAP chunk size
