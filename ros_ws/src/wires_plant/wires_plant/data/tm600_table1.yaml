# NAL TM-600 table 1 (numerical example: small aircraft), stability axes, SI units.
# Derivatives are dimensional (per unit of w [m/s], q [rad/s], delta_e [rad]).
flight:
  airspeed_mps: 40.0          # U0 [m/s]
gust_1cos:                    # TM-600 (2.6), MIL-F-8785C low-altitude model (TM-600 ref. 2)
  amplitude_mps: 3.7          # V_m [m/s]
  length_m: 55.0              # d_m [m]
dryden:                       # TM-600 (2.10)
  scale_length_m: 50.0        # L [m]
  sigma_mps: 2.0              # sigma_wg [m/s]
derivatives:
  Z_w: -1.1                   # [1/s]
  Z_delta_e: -4.2             # [m/s^2 per rad]
  M_w: -0.18                  # [1/(m s)]
  M_w_dot: -0.01              # [1/m]  (table 1 prints the unit of M_w; M_w_dot multiplies w_dot [m/s^2])
  M_q: -0.73                  # [1/s]
  M_delta_e: -4.6             # [1/s^2 per rad]
