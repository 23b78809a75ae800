# The robust flight software (issue 15): the default flight (return_flight.yaml, table 5.4-1)
# with every robustness option of the controller and the guidance on, one configuration for
# all of scenarios/robust/ and for campaign_dispersed.yaml. Each option is off in the default
# scenario, so the thesis's results stay reproducible bit for bit; README "Robustness scenarios"
# tables this configuration against the thesis's on every scenario.
extends: return_flight.yaml

actuators:
  initial_deflection: trim     # servos start at the moment trim of the release state
control:
  law: indi                    # incremental NDI: measured angular acceleration and surface
                               #   positions (Sieberling, Chu and Mulder 2010)
  feedback_omega_hz: 0.6       # [Hz] model following: 1 Hz reference model (4.3-7), 0.6 Hz
                               #   feedback, the 6 dB margin with a 60 deg/s servo (pre-flight)
  authority_error_deg: null    # the control-power-aware bandwidth that ends the release's
                               #   bang (6 deg: 84 % -> 2-5 % of the first 15 s at the limit)
                               #   slows alpha above 12 km for the whole flight and costs miss
                               #   (default flight 114 -> 271 m; docs/DESIGN.md Start-up): off
  roll_reserve_deg: 2.5        # [deg] an elevon held at its stop for pitch still rolls: a truth
                               #   that can hardly trim 20 deg otherwise loses roll, and the
                               #   sideslip limit-cycles with the rudder at its stops (campaign
                               #   run 81, 20-50 s: beta RMS 7.9 -> 0.04 deg); 5 deg kept
                               #   rate_limit_60's release limit cycle 10 s longer
guidance:
  alpha_schedule:
    range_alpha_deg: 9.0       # [deg] out of reach at 12 deg: the low band at 9 deg, near the
                               #   trimmed polar's best glide ratio (2.46 against 2.25 at Mach
                               #   0.3, +9 %; the best, 2.51, at 8 deg), kept from then on
  bank_rate_limit_dps: 10.0    # [deg/s] a re-plan's new bank is rolled into at 10 deg/s, not
                               #   stepped to: a 30 deg step in moderate turbulence saturates the
                               #   rudder and the sideslip limit-cycles (campaign run 63 with the
                               #   roll reserve alone: load factor 4.5 at 1.4 km; 20 deg/s: 1.9
                               #   and 367 m; 10 deg/s: 1.8 and 98 m; in the campaign: 2.12, 98 m)
  target: {heading_reference: ground}   # aim at the ground course at landing, which the
                               #   campaign's criterion measures (a 5 m/s crosswind crabs 3.4 deg)
  wind_estimate: {enabled: true}    # learns the wind: odometry ground velocity - air data
  polar_estimate:              # learns the lift and drag per mass: accelerometers
    enabled: true
    reference: measured        # against the alpha flown: an elevon that cannot trim 20 deg
                               #   reads as the trim's loss, not as a better polar carried
                               #   into the 8 deg band (campaign runs 36, 50: 570 m, 1.8 km
                               #   short against the command; polar_estimate.py)
    restart: true              # each alpha band learned afresh (not carried over by tau)
    min_dynamic_pressure_pa: 1500.0  # [Pa] the pull-up's pitch transient is over (about 16 s;
                               #   at 1-1.5 kPa single samples read the lift 10-20 % off)
    warm_up_s: 1.0             # [s] a band's first second reads the transient of its switch
    prior: {lift: 0.9, drag: 1.1}   # the release's plan flies a glide ratio 18 % short (1.4 sigma
                               #   of the campaign's CL, CD spreads): the first 16 s are flown
                               #   towards the target, not on a loop the vehicle may not afford
  replan_min_interval_s: 2.0   # [s] early re-plans at most every 2 s (a GA re-plan takes
                               #   0.2-0.4 s; run 81 re-planned 22 times in 0.7 s, each plan
                               #   with another bank)
  energy_reserve_m: 500.0      # [m] arrives this high over the target, burned off below 10 km
                               #   (absorbs an unforeseen sustained sink: downdraft.yaml)
  best_reach: true             # out of reach: re-planned without the heading term
  heading_band: {band_deg: 2.5, weight: 0.05}   # the GA trades heading within 2.5 deg for miss
                               #   (2.5 deg costs 50 m, not 1 km); a 4 deg band plans
                               #   landings near 4 deg and the flight adds 1-2 deg (5.6, 7.6)
  node_fallback:               # a GA plan off target is re-planned as a node program,
    enabled: true              #   which can bank at the limit and roll out (planner.py)
    nearest: true              # out of reach, flown when it lands nearer on the heading: the
                               #   nearest approach, from which a better glide can still reach
