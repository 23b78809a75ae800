"""Elevon mixing, thesis (5.4-1): eL = de - da, eR = de + da (docs/DESIGN.md section 2).

Wire order: elevon_left, elevon_right, rudder [rad]; elevons trailing-edge down positive,
rudder trailing-edge left positive.
"""
import numpy as np


def mix_values(delta_a, delta_e, delta_r):
    """(eL, eR, rudder) from (delta_a, delta_e, delta_r): the one formula (5.4-1), also compiled
    (numba) by the controller's step."""
    return delta_e - delta_a, delta_e + delta_a, delta_r


def unmix_values(left, right, rudder):
    """(delta_a, delta_e, delta_r) from (eL, eR, rudder): the one inverse, also compiled."""
    return 0.5 * (right - left), 0.5 * (left + right), rudder


def mix(delta_a, delta_e, delta_r):
    """Physical surfaces [eL, eR, rudder] from (delta_a, delta_e, delta_r)."""   # (5.4-1)
    return np.array(mix_values(delta_a, delta_e, delta_r), dtype=float)


def unmix(surfaces):
    """(delta_a, delta_e, delta_r) from physical surfaces [eL, eR, rudder]."""
    left, right, rudder = (float(v) for v in surfaces)
    return unmix_values(left, right, rudder)
