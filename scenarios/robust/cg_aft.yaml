# Issue 15 robustness: the real CG lies 3 cm aft of the model's (truth.cg_offset_m.dx, the A-49
# convention): less static margin and a different trim than the flight software believes.
# INDI replaces the controller's moment model by the measured angular acceleration; the
# guidance's polar estimate takes up the trim's lift and drag.
extends: ../robust_flight_software.yaml

truth:
  cg_offset_m: {dx: 0.03, dz: 0.0}   # [m]
