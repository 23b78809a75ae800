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
guidance:
  wind_estimate: {enabled: true}    # learns the wind: odometry ground velocity - air data
  polar_estimate: {enabled: true}   # learns the lift and drag per mass: accelerometers
  energy_reserve_m: 500.0      # [m] arrives this high over the target, burned off below 10 km
                               #   (absorbs an unforeseen sustained sink: downdraft.yaml)
  best_reach: true             # out of reach: re-planned without the heading term
  heading_band: {band_deg: 2.5, weight: 0.05}   # the GA trades heading within 2.5 deg for miss
                               #   (2.5 deg costs 50 m, not 1 km); a 4 deg band plans
                               #   landings near 4 deg and the flight adds 1-2 deg (5.6, 7.6)
  node_fallback: {enabled: true}   # a GA plan off target is re-planned as a node program,
                               #   which can bank at the limit and roll out (planner.py)
