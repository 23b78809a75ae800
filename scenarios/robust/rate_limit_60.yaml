# Issue 15 robustness: the default flight (table 5.4-1) on a physical electromechanical servo,
# second order as table 5.4-2 with a rate limit of 60 deg/s (shared/aero AERO.md 7).
# The thesis law (PD on the state at 1 Hz) falls into the rate-limit limit cycle at release and
# never leaves it (pre-flight check: describing-function gain margin -3 dB; surfaces at their
# limits 93 % of the time). The robust flight software follows the commands through the 1 Hz
# reference model (4.3-7) and holds the servos by a 0.6 Hz feedback (margin 8.9 dB), INDI on top.
extends: ../robust_flight_software.yaml

actuators:
  rate_limit_dps: 60.0         # [deg/s] AERO.md 7
