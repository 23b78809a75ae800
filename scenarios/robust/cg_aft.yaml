# Issue 15 robustness: the real CG lies 3 cm aft of the model's (truth.cg_offset_m.dx, the A-49
# convention): less static margin and a different trim than the flight software believes.
# INDI replaces the controller's moment model by the measured angular acceleration.
extends: ../return_flight.yaml

truth:
  cg_offset_m: {dx: 0.03, dz: 0.0}   # [m]

control:
  law: indi

guidance:
  polar_estimate: {enabled: true}   # the guidance learns the lift and drag the truth has
