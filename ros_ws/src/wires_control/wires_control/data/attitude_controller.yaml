# Defaults of the three-axis HDI attitude controller (wires_control.hdi), thesis section 5.2.
surface_limit_deg: 20.0          # command limit of each elevon and the rudder [deg] (table 5.4-1, 5.4-1)
max_condition_number: 1.0e4      # of L_G L_f h (5.2-14); above it the law is damped least squares
inversion_neglect: [CL_de, CD_de, CL_q]   # terms the inversion model drops (section 5.2)
authority_error_deg: null        # PD only: control-power-aware bandwidth, the attitude error
                                 # [deg] that may ask the surfaces' full acceleration range
                                 # (wires_control.hdi AttitudeController.frequency_limit); null = off
roll_reserve_deg: 0.0            # differential elevon kept from the pitch command where an elevon
                                 # would pass the limit [deg] (wires_control.hdi.limit_surfaces);
                                 # 0 = pitch priority (thesis 5.4-1)
pseudo_input:
  law: pd                        # pd (5.2-19) or pid (appendix D, anti-windup)
  omega_hz: [1.0, 1.0, 1.0]      # attitude natural frequency alpha, beta, bank [Hz] (table 5.4-1)
  zeta: [0.7071068, 0.7071068, 0.7071068]   # damping 1/sqrt(2) (table 5.4-1)
  pole_ratio: 0.161              # PID only: T = 0.161 omega (appendix D, table D-3)
  integrator_limit_deg_s: 5.0    # PID only: integrator clamp [deg s]
  feedback_omega_hz: null        # PD only: model following (wires_control.pseudo_inputs): the
                                 # command response from the reference model at omega_hz, the
                                 # PD feedback on its error at this frequency [Hz]; null = off
  feedback_zeta: 0.7071068       # damping of that feedback
