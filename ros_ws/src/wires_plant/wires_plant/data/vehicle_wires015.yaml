# WIRES#015 gliding-phase vehicle (thesis tables 4.4-2 and 5.4-2; docs/DESIGN.md section 9).
mass_kg: 672.0              # glide mass
inertia_kgm2:               # body axes about the CG; Ixz unknown (AERO.md 2: disperse 0 +- 300)
  ixx: 109.62
  iyy: 3247.54
  izz: 3247.54
  ixz: 0.0
wing_area_m2: 2.68          # S
span_m: 2.88                # b
mean_chord_m: 1.072         # cbar
body_length_m: 4.0          # l_b
cg_offset_m: [0.0, 0.0]     # (dx, dz) [m]: database moment-reference point relative to the flight CG, body axes (A-49)
