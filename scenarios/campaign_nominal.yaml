# Dispersion campaign: the default flight (return_flight.yaml, thesis table 5.4-1) in a dispersed
# atmosphere. The vehicle, its servos and the flight software are nominal (truth = model); only
# the turbulence seed and the steady wind vary. Run: ./scripts/campaign scenarios/campaign_nominal.yaml
# Fields: wires_bringup/campaign/spec.py; distributions: wires_bringup/campaign/distributions.py
# (normal = truncated at its clip, mean = the base value unless given).
description: >-
  Default return flight, nominal vehicle; light Dryden turbulence with a dispersed seed and a
  dispersed steady wind about the forecast the guidance flies.
scenario: return_flight.yaml
set:
  environment.turbulence.enabled: true    # light, MIL-F-8785C fig. 7 (the base's intensity)
  guidance.wind_model:                    # the guidance flies the forecast (the nominal profile),
    profile: moderate                     #   the plant the dispersed wind below
    direction_from_deg: 270.0
    scale: 1.0
seed: 20261217
runs: 100
run_timeout_s: 900.0                      # [s] wall; a default flight takes 45-90 s on 2 cores
dispersions:
  # Dryden noise seed: every run its own realisation of the same light turbulence
  environment.turbulence.seed: {dist: uniform, low: 0, high: 4294967295}
  # Steady wind about the forecast (AERO.md 5.2 moderate mid-latitude westerlies, from 270 deg).
  # The spreads are judgment, not site climatology (none in the sources): a day's mean wind
  # direction about +-20 deg (1 sigma) and its speed about +-20 % (1 sigma) off a forecast profile.
  environment.wind.direction_from_deg: {dist: normal, sigma: 20.0, clip: [210.0, 330.0]}
  environment.wind.scale: {dist: normal, sigma: 0.20, clip: [0.40, 1.60]}
criteria:
  miss_distance_m: 500.0                  # [m] the guidance's own reach tolerance
                                          #   (guidance.reach_tolerance_m)
  final_heading_error_deg: 10.0           # [deg] twice guidance.heading_tolerance_deg
  max_load_factor: 2.5                    # [-] judgment: the default flight peaks at 1.63 g
  no_divergence: true
