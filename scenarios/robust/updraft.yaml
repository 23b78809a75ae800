# Issue 15 robustness: the default flight in a sustained updraft of 10 m/s from 60 s
# (MIL-F-8785C 1-cosine gust along down with a negative amplitude, rising over 300 m and
# staying). The guidance learns the wind and burns the energy it brings.
extends: ../robust_flight_software.yaml
environment:
  gusts: [{start_s: 60.0, amplitude_mps: -10.0, length_m: 300.0, axis: down}]
