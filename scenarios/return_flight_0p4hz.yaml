# Return flight, attitude natural frequency 0.4 Hz (thesis table 5.4-2, frequency ratio 10).
extends: return_flight.yaml
control:
  omega_hz: 0.4                 # [Hz]
