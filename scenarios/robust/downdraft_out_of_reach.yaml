# Issue 15 robustness: a sustained downdraft of 10 m/s from 60 s, which no plan can reach
# (analyze reach from the default flight's state at 60 s: the best program lands about 1.2 km
# off). The guidance flags the target out of reach and flies the nearest plan it finds.
extends: ../robust_flight_software.yaml
environment:
  gusts: [{start_s: 60.0, amplitude_mps: 10.0, length_m: 300.0, axis: down}]
