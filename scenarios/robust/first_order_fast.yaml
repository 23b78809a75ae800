# Issue 15 robustness: a fast first-order servo (TM-600 2.4), T_a = 0.05 s (bandwidth 3.2 Hz),
# rate limit 60 deg/s (shared/aero AERO.md 7).
# Its linear ATF under the 1 Hz law is well damped (0.56), but the rate limit leaves a gain
# margin of 3.8 dB (pre-flight check) and the thesis law limit-cycles. The robust flight
# software's 0.6 Hz feedback has a margin of 19.6 dB.
extends: ../robust_flight_software.yaml

actuators:
  model: first_order
  time_constant_s: 0.05        # [s] T_a
  rate_limit_dps: 60.0         # [deg/s]
