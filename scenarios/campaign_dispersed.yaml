# Dispersion campaign: the default flight, flown by the robust flight software
# (robust_flight_software.yaml: return_flight.yaml with issue 15's options), with the real
# vehicle, its servos, its release state and the atmosphere dispersed about the model the
# flight software flies.
# The controller's inversion model and the guidance's point-mass model stay nominal: every
# vehicle and servo difference goes through the scenario's `truth` section.
# Run: ./scripts/campaign scenarios/campaign_dispersed.yaml [--runs N]
# normal = truncated at its clip (here +-3 sigma unless said), mean = the base value.
# Sources of the spreads:
#   [issue]  issue 12's campaign definition: aero +-10 % 1 sigma on the main coefficients,
#            mass +-3 %, inertia +-5 %, CG +-2 cm (taken as 1 sigma)
#   [AERO]   shared/aero/AERO.md: section 3 uncertainty column (CY_beta +-30 %, Cl_beta +-40 %,
#            Cn_beta +-50 %, Cl_p +-25 %, Cl_da +-35 %, Cn_dr +-40 % ... read as ~3-sigma bands,
#            i.e. 8-17 % 1 sigma: the issue's 10 % is their middle); section 2 (Ixz unknown,
#            "0 +- 300 kg m^2"); section 5.3 (MIL-F-8785C fig. 7 light / moderate turbulence);
#            section 7 (EMA servo class: bandwidth 5-10 Hz, zeta 0.7)
#   [judg]   engineering judgment where no source gives a number (release state, wind scale)
description: >-
  Default return flight, robust flight software, with the truth dispersed: aero +-10 % (1 sigma) on the main
  coefficients, mass, inertia, Ixz and CG, servo frequency and damping, release state, wind
  from any direction with a dispersed speed, light to moderate turbulence.
scenario: robust_flight_software.yaml   # the flight software under test (the thesis's:
                                         #   return_flight.yaml)
set:
  environment.turbulence.enabled: true
seed: 20261218
runs: 200
run_timeout_s: 900.0          # [s] wall; a default flight takes 45-90 s on 2 cores
dispersions:
  # --- aerodynamics: truth = scale * model [issue], [AERO] 3
  truth.aero.CL.scale:      {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.CD.scale:      {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cm.scale:      {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cm_de.scale:   {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cm_q.scale:    {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cy_beta.scale: {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cl_beta.scale: {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cl_p.scale:    {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cl_da.scale:   {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cn_beta.scale: {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cn_r.scale:    {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.aero.Cn_dr.scale:   {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  # --- mass properties [issue]; Ixz [AERO] 2 (0 +- 300 kg m^2 taken as the 3-sigma band)
  truth.mass_scale:         {dist: normal, sigma: 0.03, clip: [0.91, 1.09]}
  truth.inertia_scale.xx:   {dist: normal, sigma: 0.05, clip: [0.85, 1.15]}
  truth.inertia_scale.yy:   {dist: normal, sigma: 0.05, clip: [0.85, 1.15]}
  truth.inertia_scale.zz:   {dist: normal, sigma: 0.05, clip: [0.85, 1.15]}
  truth.ixz_offset_kgm2:    {dist: normal, sigma: 100.0, clip: [-300.0, 300.0]}
  truth.cg_offset_m.dx:     {dist: normal, sigma: 0.02, clip: [-0.06, 0.06]}    # [m]
  truth.cg_offset_m.dz:     {dist: normal, sigma: 0.02, clip: [-0.06, 0.06]}    # [m]
  # --- servos: real = scale * model [AERO] 7 (EMA bandwidth and damping; 10 % 1 sigma [judg]).
  # The model has no rate limit (1000 deg/s, as the thesis), so the rate limit and the travel
  # stay nominal here: a real 60 deg/s servo (AERO 7) is its own study
  # (truth.actuators.rate_limit_scale: 0.06).
  truth.actuators.omega_scale: {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  truth.actuators.zeta_scale:  {dist: normal, sigma: 0.10, clip: [0.70, 1.30]}
  # --- release state about table 5.4-1 [judg]: the thesis gives no separation dispersions
  plant.initial.altitude_m:     {dist: normal, sigma: 100.0, clip: [19700.0, 20300.0]}  # [m]
  plant.initial.airspeed_mps:   {dist: normal, sigma: 2.0, clip: [74.0, 86.0]}          # [m/s]
  plant.initial.alpha_deg:      {dist: normal, sigma: 0.5, clip: [3.5, 6.5]}            # [deg]
  plant.initial.beta_deg:       {dist: normal, sigma: 0.5, clip: [-1.5, 1.5]}           # [deg]
  plant.initial.roll_deg:       {dist: normal, sigma: 1.0, clip: [-3.0, 3.0]}           # [deg]
  plant.initial.yaw_deg:        {dist: normal, sigma: 2.0, clip: [-96.0, -84.0]}        # [deg]
  plant.initial.latitude_deg:   {dist: normal, sigma: 0.0009, clip: [35.3447722, 35.3501722]}    # ~100 m 1 sigma
  plant.initial.longitude_deg:  {dist: normal, sigma: 0.0011, clip: [-117.8124944, -117.8058944]} # ~100 m 1 sigma
  # --- steady wind: any direction [issue]; speed about the moderate profile (AERO 5.2) +-30 %
  # 1 sigma [judg]. The guidance knows the day's steady wind (guidance.wind_model null: a
  # sounding before release); the turbulence it does not.
  environment.wind.direction_from_deg: {dist: uniform, low: 0.0, high: 360.0}
  environment.wind.scale:              {dist: normal, sigma: 0.30, clip: [0.10, 1.90]}
  # --- turbulence: light to moderate, MIL-F-8785C fig. 7 ([AERO] 5.3: light = 1e-2, moderate
  # = 1e-3 probability of exceedance); moderate one run in four [judg]; its own seed per run
  environment.turbulence.intensity: {dist: choice, values: [light, moderate], weights: [3, 1]}
  environment.turbulence.seed:      {dist: uniform, low: 0, high: 4294967295}
criteria:                          # issue 15's acceptance
  miss_distance_m: 500.0           # [m] the guidance's own reach tolerance (reach_tolerance_m)
  final_heading_error_deg: 5.0     # [deg] guidance.heading_tolerance_deg
  max_load_factor: 3.0             # [-] the default flight peaks at 1.63 g
  no_divergence: true
