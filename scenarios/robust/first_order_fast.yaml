# Issue 15 robustness: a fast first-order servo (TM-600 2.4), T_a = 0.05 s (bandwidth 3.2 Hz),
# rate limit 60 deg/s (shared/aero AERO.md 7).
# Its linear ATF under the 1 Hz law is well damped (0.56), but the rate limit leaves a gain
# margin of 3.8 dB (pre-flight check) and the thesis law limit-cycles. As rate_limit_60: the
# 1 Hz reference model, a 0.6 Hz feedback (margin 19.6 dB), INDI.
extends: ../return_flight.yaml

actuators:
  model: first_order
  time_constant_s: 0.05        # [s] T_a
  rate_limit_dps: 60.0         # [deg/s]

control:
  law: indi
  feedback_omega_hz: 0.6       # [Hz]
