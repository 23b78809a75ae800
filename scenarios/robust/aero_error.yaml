# Issue 15 robustness: the real vehicle's aerodynamics differ from the model the flight software
# flies (truth vs model): elevator power -15 %, aileron power -15 %, drag +10 %.
# The controller keeps the model; INDI replaces its moment model by the measured angular
# acceleration. The guidance learns the truth's lift and drag per mass from the accelerometers
# (polar estimate) and predicts with its model's trimmed polar scaled by them.
extends: ../robust_flight_software.yaml

truth:
  aero:
    Cm_de: {scale: 0.85, offset: 0.0}
    Cl_da: {scale: 0.85, offset: 0.0}
    CD: {scale: 1.10, offset: 0.0}
