# Issue 15 robustness: the default flight in a sustained downdraft of 3 m/s from 100 s
# (MIL-F-8785C 1-cosine gust along down, rising over 300 m and staying). The guidance learns
# the wind; the downdraft is unforeseen, so the plan keeps an energy reserve until late.
extends: ../robust_flight_software.yaml
environment:
  gusts: [{start_s: 100.0, amplitude_mps: 3.0, length_m: 300.0, axis: down}]
