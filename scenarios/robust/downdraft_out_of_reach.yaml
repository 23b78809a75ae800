# Robust flight software (issue 15): a sustained downdraft of 10 m/s from 60 s, which no plan
# can reach (analyze reach from the default flight's state at 60 s: the best program lands
# about 1.2 km off). The guidance flags the target out of reach and flies its best reach.
extends: ../return_flight.yaml
environment:
  gusts: [{start_s: 60.0, amplitude_mps: 10.0, length_m: 300.0, axis: down}]
guidance:
  wind_estimate: {enabled: true}
  energy_reserve_m: 500.0       # [m] as downdraft.yaml: the same flight software
  best_reach: true
