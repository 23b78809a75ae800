# Thesis chapter-4 (longitudinal) constants: tables 4.4-2, 4.4-3, 4.4-4.
# Shared by wires_plant.longitudinal (chapter-4 model), wires_plant.trim (chapter-4 trim) and
# wires_plant.aero_database.AeroDatabase.chapter4().
# Polynomials: ASCENDING powers of alpha in DEGREES (c0 + c1 a + c2 a^2), as table 4.4-4 prints them.
vehicle:                    # table 4.4-2
  body_length_m: 4.0
  mean_chord_m: 1.072
  wing_area_m2: 2.68
  mass_kg: 672.0
  inertia_yy_kgm2: 1138.0   # chapter 4 uses 1138, chapter 5 uses 3247.54
environment:                # table 4.4-3 (held constant in chapter 4)
  altitude_m: 5000.0
  gravity_mps2: 9.806
  density_kgm3: 0.736
aerodynamics:               # table 4.4-4 (HIMES database, Mach 0.7, alpha 0-20 deg least-squares fit)
  CL_poly_deg: [-0.0293, 0.0537]              # CL = 0.0537 a - 0.0293
  CD_poly_deg: [0.0747, 0.0002, 0.0008]       # CD = 0.0008 a^2 + 0.0002 a + 0.0747 (garbled in the thesis; REFERENCE.md B.1)
  Cm0_poly_deg: [0.0419, -0.0097]             # Cm0 = -0.0097 a + 0.0419
  Cm_delta_e_per_deg: -0.00876                # [1/deg]
  Cm_q: -6.85                                 # [1/rad of cbar Q / 2V] (REFERENCE.md B.1)
  Cm_alpha_dot: -0.0844                       # [1/rad of cbar alpha_dot / 2V]
  table_alpha_range_deg: [-10.0, 30.0]        # AeroDatabase.chapter4(): sampling range (fit data: 0-20 deg)
  table_alpha_step_deg: 0.05                  # sampling step (linear-interpolation error of CD < 5e-7)
