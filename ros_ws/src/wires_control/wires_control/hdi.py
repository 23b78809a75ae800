"""Hierarchical dynamic inversion (HDI) of the 3-input/3-output attitude loop, thesis section 5.2.

Layer 1 is the airframe x1 = [Vc, alpha, beta, P, Q, R, Phi, Theta] (5.2-1), its outputs
y1 = h1(x1) = [alpha, beta, Phi] (5.2-1-b) have relative degree 2 in y2 = [delta_a, delta_e,
delta_r] once the inversion model neglects the surfaces' lift and drag (5.2-6). The law is
    y2_com = [L_G L_f h]^-1 (v - L_f^2 h)                                            (5.2-16)
with v from the pseudo-inputs (5.2-19). The Lie derivatives are not re-derived here: they are
computed from the one airframe model (wires_plant.airframe) by central differences, so the law
follows the model exactly; tests compare them with the thesis's closed forms (5.2-14). The
controller evaluates them with a compiled (numba) kernel on airframe.airframe_rates: the same
12 model evaluations and differences as relative_degree_two_terms (tested equal to 1e-9).

The generic function `relative_degree_two_terms` works for any state model x_dot = f(x) + G(x) u
and any outputs that are states of relative degree 2; the chapter-4 single-input law is its
special case (one output, one input).
"""
from dataclasses import dataclass, field
from importlib import resources
import math

import numpy as np
import yaml
from numba import njit, types

from wires_plant.aero_database import AeroDatabase
from wires_plant.airframe import AirframeOptions, airframe_rates
from wires_plant.surfaces import mix_values, unmix, unmix_values
from wires_plant.vehicle import VehicleParameters
from wires_control.pseudo_inputs import ModelFollowingPseudoInput, PDPseudoInput, PIDPseudoInput

OUTPUT_INDICES = (1, 2, 6)          # y1 = [alpha, beta, Phi] in x1 (5.2-1-b)
_OUTPUT_INDEX = np.array(OUTPUT_INDICES)
# State scale of x1 for the difference steps: [m/s, rad, rad, rad/s x3, rad x2]
STATE_SCALE = np.array([100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
DIFFERENCE_STEP = 1.0e-5            # scaled step of the central differences (~eps^(1/3))
_mix_values = njit(cache=True)(mix_values)         # compiled from the one formula (5.4-1)
_unmix_values = njit(cache=True)(unmix_values)


@dataclass(frozen=True)
class InversionTerms:
    """Lie derivatives of y = x[output_indices] at one state (relative degree 2)."""
    y: np.ndarray              # h(x)
    y_dot: np.ndarray          # L_f h (5.2-7..9)
    drift: np.ndarray          # L_f^2 h (5.2-17, 5.2-18)
    decoupling: np.ndarray     # L_G L_f h (5.2-11, 5.2-12, 5.2-14)
    feedthrough: np.ndarray    # L_G h, zero for relative degree 2 (5.2-6)
    state_rate: np.ndarray = None    # f(x): x_dot at u = 0 (5.2-1-a)
    input_matrix: np.ndarray = None  # G(x), output rows included (before the feedthrough is
                                     # neglected): the body-rate rows are the moment model


def relative_degree_two_terms(derivative, x, n_inputs, output_indices=OUTPUT_INDICES,
                              state_scale=STATE_SCALE, step=DIFFERENCE_STEP,
                              neglect_feedthrough=True):
    """L_f h, L_f^2 h and L_G L_f h of the outputs y = x[output_indices] of x_dot = derivative(x, u).

    The model must be affine in u (x_dot = f(x) + G(x) u, (5.2-1-a)), so G's columns are exact
    differences f(x, e_i) - f(x, 0). y_dot is evaluated at u = 0; the second derivatives are
    central directional differences of y_dot along f and along each column of G, the step scaled
    by `state_scale` (a perturbation of `step` in scaled units, truncation error ~step^2).
    A direct effect of u on the output rates (L_G h != 0, e.g. the side force of the rudder in
    beta_dot) is returned as `feedthrough`; with neglect_feedthrough it is dropped from the model
    (y_dot at u = 0 and G's output rows zeroed), which is the thesis's assumption (5.2-6).
    """
    x = np.asarray(x, dtype=float)
    index = np.asarray(output_indices)
    zero = np.zeros(n_inputs)
    f0 = np.asarray(derivative(x, zero), dtype=float)
    g = np.empty((x.size, n_inputs))
    for i in range(n_inputs):
        unit = zero.copy()
        unit[i] = 1.0
        g[:, i] = np.asarray(derivative(x, unit), dtype=float) - f0

    def output_rate_along(direction):
        scaled_norm = float(np.linalg.norm(direction / state_scale))
        if scaled_norm == 0.0:
            return np.zeros(index.size)
        tau = step / scaled_norm
        plus = np.asarray(derivative(x + tau * direction, zero), dtype=float)[index]
        minus = np.asarray(derivative(x - tau * direction, zero), dtype=float)[index]
        return (plus - minus) / (2.0 * tau)

    feedthrough = g[index].copy()
    input_matrix = g.copy()
    if neglect_feedthrough:
        g[index] = 0.0
    drift = output_rate_along(f0)
    decoupling = np.column_stack([output_rate_along(g[:, i]) for i in range(n_inputs)])
    terms = InversionTerms(y=x[index].copy(), y_dot=f0[index].copy(), drift=drift,
                           decoupling=decoupling, feedthrough=feedthrough, state_rate=f0,
                           input_matrix=input_matrix)
    if not all(np.all(np.isfinite(a)) for a in (terms.y_dot, drift, decoupling)):
        raise ValueError(f"x1: the inversion model is not finite at this state ({x.tolist()})")
    return terms


@njit(cache=True)
def _airframe_terms_kernel(x, density, speed_of_sound, gravity, geometry, inertia, inverse,
                           alpha_grid, mach_grid, by_cell, use_cl_de, use_cd_de, use_cl_q,
                           state_scale, step, y_dot, drift, decoupling, feedthrough, f0, g,
                           clamps):
    """relative_degree_two_terms of the airframe model (airframe_rates) with the outputs
    OUTPUT_INDICES and the feedthrough neglected, compiled: the same evaluations and central
    differences (test_hdi checks kernel == Python to 1e-9); f0 and g receive f(x) and G(x)
    (output rows kept). Returns the number of table clamps, -1 if the terms are not finite."""
    n, m = x.shape[0], 3
    rate, point = np.empty(n), np.empty(n)
    g_model = np.empty((n, m))

    def rates(state, da, de, dr, out):
        return airframe_rates(state, da, de, dr, density, speed_of_sound, gravity, geometry,
                              inertia, inverse, alpha_grid, mach_grid, by_cell, use_cl_de,
                              use_cd_de, use_cl_q, out, clamps)

    clamped = rates(x, 0.0, 0.0, 0.0, f0)
    for i in range(m):
        clamped += rates(x, 1.0 if i == 0 else 0.0, 1.0 if i == 1 else 0.0,
                         1.0 if i == 2 else 0.0, rate)
        for k in range(n):
            g[k, i] = rate[k] - f0[k]
    g_model[:, :] = g
    for j in range(3):
        feedthrough[j, :] = g[OUTPUT_INDICES[j], :]
        g_model[OUTPUT_INDICES[j], :] = 0.0             # feedthrough neglected (5.2-6)
    for column in range(m + 1):                         # along f, then along each column of G
        direction = f0 if column == 0 else g_model[:, column - 1]
        norm = 0.0
        for k in range(n):
            norm += (direction[k] / state_scale[k]) ** 2
        norm = math.sqrt(norm)
        target = drift if column == 0 else decoupling[:, column - 1]
        if norm == 0.0:
            target[:] = 0.0
            continue
        tau = step / norm
        for k in range(n):
            point[k] = x[k] + tau * direction[k]
        clamped += rates(point, 0.0, 0.0, 0.0, rate)
        for j in range(3):
            target[j] = rate[OUTPUT_INDICES[j]]
        for k in range(n):
            point[k] = x[k] - tau * direction[k]
        clamped += rates(point, 0.0, 0.0, 0.0, rate)
        for j in range(3):
            target[j] = (target[j] - rate[OUTPUT_INDICES[j]]) / (2.0 * tau)
    for j in range(3):
        y_dot[j] = f0[OUTPUT_INDICES[j]]
    for value in (y_dot, drift, decoupling.ravel()):
        for item in value:
            if not math.isfinite(item):
                return -1
    return clamped


@njit(cache=True)
def _solve_guarded_kernel(matrix, rhs, max_condition_number, out):
    """Compiled solve_guarded: out = x; returns (condition_number, fallback_used)."""
    u, sigma, vt = np.linalg.svd(matrix)
    sigma_max = sigma[0]
    condition = math.inf if sigma[-1] == 0.0 else sigma_max / sigma[-1]
    if condition <= max_condition_number:
        out[:] = np.linalg.solve(matrix, rhs)
        return condition, False
    damping = sigma_max / max_condition_number
    projected = u.T @ rhs
    for i in range(sigma.shape[0]):
        den = sigma[i] ** 2 + damping ** 2
        projected[i] *= sigma[i] / den if den > 0.0 else 0.0
    out[:] = vt.T @ projected
    return condition, True


# The prepared state of a step (ControllerLoop.prepare, AttitudeController.step): one float array,
# these offsets: x1 [8], y [3], y_dot [3], drift [3], decoupling [3x3], feedthrough [3x3],
# state_rate [8], input_matrix [8x3], the air point (density, speed_of_sound, gravity)
X1, Y, Y_DOT, DRIFT, DECOUPLING, FEEDTHROUGH, STATE_RATE, INPUT_MATRIX, AIR_POINT, STATE_SIZE = (
    0, 8, 11, 14, 17, 26, 35, 43, 67, 70)
# the step's outputs (_step_kernel): one float array, these offsets
SURFACES, RAW, Y2_COMMAND, CORRECTION, V, CONDITION, FALLBACK, STEP_SIZE = (
    0, 3, 6, 9, 12, 15, 16, 17)
PD_LAW, MODEL_FOLLOWING_LAW = 0, 1          # the pseudo-inputs _step_kernel computes
_RATE_ROWS = 3                              # P, Q, R in x1: rows 3..5 of the input matrix


@njit(cache=True)
def _step_kernel(state, command, law, kp, kd, feedback_kp, feedback_kd, reference, has_reference,
                 product, gammas, new_reference, max_condition_number, indi, accel,
                 indi_condition_number, servo_position, limit, roll_reserve, out, saturated):
    """AttitudeController.compute's law on a prepared state, compiled: the checks of compute
    (returns 1 if one fails, out then not filled), the PD (4.2-23) or model-following
    pseudo-input at the held reference ([r, r_dot] per axis; the measured output and rate when
    has_reference is false; with one, the reference's advance's elementwise part, new_reference =
    product + gammas y_com, ModelFollowingPseudoInput.transition_products' product and Gammas),
    the guarded solve (5.2-16), INDI's correction (indi:
    IncrementalCorrection.correction with the measured accel and the servo model's position) and
    limit_surfaces: the same operations in the same order as the numpy code, element by element
    (out: STEP_SIZE floats at the offsets above; saturated: bool [3])."""
    for i in range(8):
        if not math.isfinite(state[X1 + i]):
            return 1
    for i in range(3):
        if not math.isfinite(command[i]):
            return 1
    density, speed_of_sound, gravity = state[AIR_POINT], state[AIR_POINT + 1], state[AIR_POINT + 2]
    if not (state[X1] > 0.0 and density >= 0.0 and speed_of_sound > 0.0
            and math.isfinite(gravity) and math.isfinite(density) and math.isfinite(speed_of_sound)):
        return 1
    if indi:
        for i in range(3):
            if not math.isfinite(accel[i]):
                return 1
    rhs = np.empty(3)
    if has_reference:
        for i in range(3):
            for j in range(2):
                new_reference[i, j] = product[i, j] + gammas[i, j] * command[i]
    for i in range(3):
        y, y_dot = state[Y + i], state[Y_DOT + i]
        if law == PD_LAW:
            v = -kp[i] * (y - command[i]) - kd[i] * y_dot
        else:
            r = reference[i, 0] if has_reference else y
            r_dot = reference[i, 1] if has_reference else y_dot
            r_ddot = kp[i] * (command[i] - r) - kd[i] * r_dot
            v = r_ddot + (-feedback_kp[i] * (y - r) - feedback_kd[i] * (y_dot - r_dot))
        out[V + i] = v
        rhs[i] = v - state[DRIFT + i]
    y2 = np.empty(3)
    condition, fallback = _solve_guarded_kernel(
        state[DECOUPLING:DECOUPLING + 9].reshape((3, 3)), rhs, max_condition_number, y2)
    out[CONDITION] = condition
    out[FALLBACK] = 1.0 if fallback else 0.0
    if indi:
        rows = INPUT_MATRIX + 3 * _RATE_ROWS
        for i in range(3):
            rhs[i] = accel[i] - state[STATE_RATE + _RATE_ROWS + i]
        implied = np.empty(3)
        _solve_guarded_kernel(state[rows:rows + 9].reshape((3, 3)), rhs, indi_condition_number,
                              implied)
        deflection = _unmix_values(servo_position[0], servo_position[1], servo_position[2])
        for i in range(3):
            out[CORRECTION + i] = deflection[i] - implied[i]
            y2[i] = y2[i] + out[CORRECTION + i]
    else:
        for i in range(3):
            out[CORRECTION + i] = 0.0
    for i in range(3):
        out[Y2_COMMAND + i] = y2[i]
    _limit_surfaces_kernel(y2[0], y2[1], y2[2], limit, roll_reserve, out[SURFACES:SURFACES + 3],
                           out[RAW:RAW + 3], saturated)
    return 0


_VECTOR = types.float64[::1]
_MATRIX = types.float64[:, ::1]
_STEP_TYPES = (_VECTOR, _VECTOR, types.int64, _VECTOR, _VECTOR, _VECTOR, _VECTOR, _MATRIX,
               types.boolean, _MATRIX, _MATRIX, _MATRIX, types.float64, types.boolean, _VECTOR,
               types.float64, _VECTOR, types.float64, types.float64, _VECTOR, types.boolean[::1])
_NO_VECTOR = np.zeros(3)
_NO_REFERENCE = np.zeros((3, 2))


def _step_entry(*arguments):
    """_step_kernel by the machine code of _STEP_TYPES (compiled or loaded from the cache at the
    first call), without numba's type dispatch per call; it does not check the types:
    AttitudeController.step passes only arrays it made or checked."""
    global _step_entry
    _step_entry = _step_kernel.compile(_STEP_TYPES)
    return _step_entry(*arguments)


def solve_guarded(matrix, rhs, max_condition_number):
    """x with matrix @ x = rhs; damped least squares where cond(matrix) > max_condition_number.

    Returns (x, condition_number, fallback_used). The fallback keeps the singular directions
    whose singular value is above sigma_max / max_condition_number nearly exact and shrinks the
    others smoothly (Tikhonov damping lambda = sigma_max / max_condition_number); a zero matrix
    gives x = 0.
    """
    matrix = np.ascontiguousarray(matrix, dtype=float)
    rhs = np.ascontiguousarray(rhs, dtype=float)
    out = np.empty(matrix.shape[1])
    condition, fallback = _solve_guarded_kernel(matrix, rhs, float(max_condition_number), out)
    return out, float(condition), bool(fallback)


@njit(cache=True)
def _limit_surfaces_kernel(delta_a, delta_e, delta_r, limit, roll_reserve, limited, raw, saturated):
    """limit_surfaces into limited, raw (float [3]) and saturated (bool [3]): min and max as
    Python's builtins (the first argument kept on a tie), the final clip as numpy's."""
    raw[0], raw[1], raw[2] = _mix_values(delta_a, delta_e, delta_r)
    reserve = abs(delta_a)
    if roll_reserve < reserve:
        reserve = roll_reserve
    pitch_room = limit - reserve
    if -pitch_room > delta_e:
        delta_e = -pitch_room
    if pitch_room < delta_e:
        delta_e = pitch_room
    aileron_room = limit - abs(delta_e)
    if -aileron_room > delta_a:
        delta_a = -aileron_room
    if aileron_room < delta_a:
        delta_a = aileron_room
    if -limit > delta_r:
        delta_r = -limit
    if limit < delta_r:
        delta_r = limit
    limited[0], limited[1], limited[2] = _mix_values(delta_a, delta_e, delta_r)
    for i in range(3):
        # np.minimum(np.maximum(value, -limit), limit): NaN kept, rounding only otherwise
        value = limited[i]
        if not (value >= -limit or value != value):
            value = -limit
        if not (value <= limit or value != value):
            value = limit
        limited[i] = value
        saturated[i] = abs(raw[i]) > limit


def limit_surfaces(delta_ade, limit, roll_reserve=0.0):
    """Physical surface commands [eL, eR, rudder] within +-limit, pitch priority.

    Policy: the symmetric elevon (delta_e) is clipped first; the differential part (delta_a) gets
    what remains, |delta_a| <= limit - |delta_e|, so no elevon exceeds the limit (5.4-1) and the
    pitch command survives; the rudder is clipped on its own. roll_reserve [rad] > 0 keeps up to
    that much differential from the pitch command: delta_e is clipped at limit - min(|delta_a|,
    roll_reserve) first, so an elevon held at its stop for pitch (a high alpha the elevons can
    hardly trim) still rolls the vehicle, and the roll and sideslip loops are not opened while
    the pitch loses a little of its trim (0: the thesis's policy). Returns (limited [3], raw [3],
    saturated [3] bool: the raw physical command of that surface was beyond the limit).
    Compiled (_limit_surfaces_kernel), as in the controller's step.
    """
    delta_a, delta_e, delta_r = map(float, delta_ade)
    limited, raw, saturated = np.empty(3), np.empty(3), np.empty(3, dtype=np.bool_)
    _limit_surfaces_kernel(delta_a, delta_e, delta_r, float(limit), float(roll_reserve), limited,
                           raw, saturated)
    return limited, raw, saturated


@dataclass(frozen=True)
class AttitudeControllerConfig:
    """Settings of the attitude controller (SI inside; the YAML file uses degrees and Hz)."""
    surface_limit: float                    # command limit of each physical surface [rad] (5.4-1)
    max_condition_number: float             # of L_G L_f h before the damped fallback
    inversion_neglect: frozenset            # airframe terms the inversion model drops (5.2)
    pseudo_input_law: str                   # "pd" (5.2-19) or "pid" (appendix D)
    omega: np.ndarray = field(repr=False)   # attitude natural frequency per axis [rad/s]
    zeta: np.ndarray = field(repr=False)    # damping per axis [-]
    pid_pole_ratio: float = 0.161           # T / omega (appendix D)
    integrator_limit: float = math.inf      # PID integrator clamp [rad s]
    feedback_omega: np.ndarray = field(default=None, repr=False)   # PD only: model following,
    feedback_zeta: np.ndarray = field(default=None, repr=False)    # feedback per axis; None: off
    authority_error: float = None           # PD only: control-power-aware bandwidth, the error
                                            # [rad] that may ask the surfaces' full range; None: off
    roll_reserve: float = 0.0               # differential elevon kept from pitch [rad]
                                            # (limit_surfaces); 0: pitch priority (5.4-1)

    @classmethod
    def from_mapping(cls, mapping=None):
        """From a mapping in the layout of `data/attitude_controller.yaml` (missing keys: defaults)."""
        defaults = yaml.safe_load(
            resources.files("wires_control").joinpath("data/attitude_controller.yaml").read_text())
        merged = {**defaults, **(mapping or {})}
        pseudo = {**defaults["pseudo_input"], **merged.get("pseudo_input", {})}
        for given, allowed, where in ((merged, defaults, ""), (pseudo, defaults["pseudo_input"],
                                                               "pseudo_input.")):
            unknown = set(given) - set(allowed)
            if unknown:
                raise ValueError(f"attitude controller config: unknown keys {where}{sorted(unknown)}, "
                                 f"allowed {sorted(allowed)}")
        limit_deg = float(merged["surface_limit_deg"])
        if not 0.0 < limit_deg <= 90.0:
            raise ValueError(f"surface_limit_deg must be in (0, 90], got {limit_deg}")
        max_cond = float(merged["max_condition_number"])
        if not max_cond > 1.0:
            raise ValueError(f"max_condition_number must be > 1, got {max_cond}")
        law = str(pseudo["law"]).lower()
        if law not in ("pd", "pid"):
            raise ValueError(f"pseudo_input.law must be 'pd' or 'pid', got {pseudo['law']!r}")
        omega = 2.0 * math.pi * np.broadcast_to(np.asarray(pseudo["omega_hz"], float), (3,)).copy()
        zeta = np.broadcast_to(np.asarray(pseudo["zeta"], float), (3,)).copy()
        if not (np.all(np.isfinite(omega)) and np.all(omega > 0) and np.all(zeta > 0)):
            raise ValueError("pseudo_input.omega_hz and zeta must be > 0 (one value or one per "
                             f"axis alpha, beta, bank), got {pseudo['omega_hz']}, {pseudo['zeta']}")
        integrator_limit = float(pseudo["integrator_limit_deg_s"])
        if not integrator_limit > 0.0:
            raise ValueError(f"pseudo_input.integrator_limit_deg_s must be > 0, got {integrator_limit}")
        feedback_omega = feedback_zeta = None
        if pseudo["feedback_omega_hz"] is not None:
            if law != "pd":
                raise ValueError("pseudo_input.feedback_omega_hz (model following) needs law 'pd'")
            feedback_omega = 2.0 * math.pi * np.broadcast_to(
                np.asarray(pseudo["feedback_omega_hz"], float), (3,)).copy()
            feedback_zeta = np.broadcast_to(np.asarray(pseudo["feedback_zeta"], float), (3,)).copy()
            if not (np.all(np.isfinite(feedback_omega)) and np.all(feedback_omega > 0)
                    and np.all(feedback_zeta > 0)):
                raise ValueError("pseudo_input.feedback_omega_hz and feedback_zeta must be > 0, got "
                                 f"{pseudo['feedback_omega_hz']}, {pseudo['feedback_zeta']}")
        authority_error = merged["authority_error_deg"]
        if authority_error is not None:
            if law != "pd":
                raise ValueError("authority_error_deg (control-power-aware bandwidth) needs "
                                 "pseudo_input.law 'pd'")
            if not 0.0 < float(authority_error) <= 90.0:
                raise ValueError(f"authority_error_deg must be in (0, 90], got {authority_error}")
            authority_error = math.radians(float(authority_error))
        roll_reserve = float(merged["roll_reserve_deg"])
        if not 0.0 <= roll_reserve < limit_deg:
            raise ValueError(f"roll_reserve_deg must be in [0, surface_limit_deg), got {roll_reserve}")
        return cls(surface_limit=math.radians(limit_deg), max_condition_number=max_cond,
                   inversion_neglect=frozenset(merged["inversion_neglect"]),
                   pseudo_input_law=law, omega=omega, zeta=zeta,
                   pid_pole_ratio=float(pseudo["pole_ratio"]),
                   integrator_limit=math.radians(integrator_limit),
                   feedback_omega=feedback_omega, feedback_zeta=feedback_zeta,
                   authority_error=authority_error, roll_reserve=math.radians(roll_reserve))

    def make_pseudo_input(self):
        """The pseudo-input law of the three axes (alpha, beta, bank)."""
        if self.pseudo_input_law == "pd" and self.feedback_omega is not None:
            return ModelFollowingPseudoInput(self.omega, self.zeta, self.feedback_omega,
                                             self.feedback_zeta)
        if self.pseudo_input_law == "pd":
            return PDPseudoInput(self.omega, self.zeta)
        return PIDPseudoInput(self.omega, self.zeta, pole_ratio=self.pid_pole_ratio,
                              integrator_limit=self.integrator_limit)


class AttitudeController:
    """Three-axis HDI attitude controller: command (alpha, beta, bank) -> physical surface commands.

    `bank` is the roll Euler angle Phi, the thesis's third output (5.2-1-b). With `incremental`
    (a wires_control.incremental.IncrementalCorrection) the law is INDI: compute needs the
    measured angular acceleration.
    """

    def __init__(self, config=None, vehicle=None, db=None, incremental=None):
        if not isinstance(config, AttitudeControllerConfig):
            config = AttitudeControllerConfig.from_mapping(config)
        self.config = config
        self.vehicle = VehicleParameters.load() if vehicle is None else vehicle
        self.db = AeroDatabase.load() if db is None else db
        self.options = AirframeOptions(neglect=config.inversion_neglect)
        self.pseudo_input = config.make_pseudo_input()
        self.incremental = incremental
        self._flags = self.options.flags
        self._step_law = self._compiled_law()
        self.reset()

    def _compiled_law(self):
        """(law, K_P, K_D, feedback K_P, K_D, max condition number, surface limit, roll
        reserve) of the pseudo-input _step_kernel computes (PD, model following; not with the
        frequency limit), None for the others (PID): `step` then takes compute's path."""
        p = self.pseudo_input
        if self.config.authority_error is not None:
            return None
        if type(p) is PDPseudoInput:
            gains = (PD_LAW, p.kp, p.kd, p.kp, p.kd)
        elif type(p) is ModelFollowingPseudoInput:
            gains = (MODEL_FOLLOWING_LAW, p.kp, p.kd, p.feedback.kp, p.feedback.kd)
        else:
            return None
        if not all(g.shape == (3,) and g.dtype == np.float64 for g in gains[1:]):
            return None
        config = self.config
        return (gains[0], *(np.ascontiguousarray(g) for g in gains[1:]),
                config.max_condition_number, config.surface_limit, config.roll_reserve)

    def reset(self):
        """Forget the pseudo-input state (PID integrator, reference model) and the servo model."""
        self.pseudo_input.reset()
        if self.incremental is not None:
            self.incremental.reset()

    def inversion_terms(self, x1, air):
        """Lie derivatives of y1 at x1 under the inversion model (5.2-7, 5.2-14, 5.2-18): those of
        relative_degree_two_terms on airframe_derivative, computed by the compiled kernel."""
        x1 = np.ascontiguousarray(x1, dtype=float)
        y_dot, drift = np.empty(3), np.empty(3)
        decoupling, feedthrough = np.empty((3, 3)), np.empty((3, 3))
        state_rate, input_matrix = np.empty(x1.size), np.empty((x1.size, 3))
        vehicle, db = self.vehicle, self.db
        clamps = db._clamps
        status = _airframe_terms_kernel(
            x1, float(air.density), float(air.speed_of_sound), float(air.gravity),
            vehicle.kernel_geometry, vehicle.inertia_kgm2, vehicle.inertia_inverse,
            *db.kernel_tables, *self._flags, STATE_SCALE, DIFFERENCE_STEP, y_dot, drift,
            decoupling, feedthrough, state_rate, input_matrix, clamps)
        if status:
            db.add_clamps(clamps)
        if status < 0:
            raise ValueError(f"x1: the inversion model is not finite at this state ({x1.tolist()})")
        return InversionTerms(y=x1[_OUTPUT_INDEX], y_dot=y_dot, drift=drift,
                              decoupling=decoupling, feedthrough=feedthrough,
                              state_rate=state_rate, input_matrix=input_matrix)

    def terms_arguments(self):
        """The model's arguments of _airframe_terms_kernel after the air point: vehicle, tables,
        flags, state scale and difference step (for a compiled caller)."""
        vehicle = self.vehicle
        return (vehicle.kernel_geometry, vehicle.inertia_kgm2, vehicle.inertia_inverse,
                *self.db.kernel_tables, *self._flags, STATE_SCALE, DIFFERENCE_STEP)

    @staticmethod
    def state_terms(state):
        """InversionTerms of a prepared state (views of its array, layout at STATE_SIZE)."""
        return InversionTerms(
            y=state[Y:Y + 3], y_dot=state[Y_DOT:Y_DOT + 3], drift=state[DRIFT:DRIFT + 3],
            decoupling=state[DECOUPLING:DECOUPLING + 9].reshape(3, 3),
            feedthrough=state[FEEDTHROUGH:FEEDTHROUGH + 9].reshape(3, 3),
            state_rate=state[STATE_RATE:STATE_RATE + 8],
            input_matrix=state[INPUT_MATRIX:INPUT_MATRIX + 24].reshape(8, 3))

    def step(self, state, command, dt, angular_accel=None):
        """compute on a prepared state (a float array of STATE_SIZE: x1, the inversion terms and
        the air point at the offsets X1 ... AIR_POINT) with the PD or model-following
        pseudo-input, in one compiled call (_step_kernel): (surfaces, diagnostics) with the
        diagnostics ControllerLoop reads (condition_number, fallback_used, saturated,
        surface_command_raw, incremental_correction, y2_command, v; not v_achieved, which
        only the PID's back-calculation needs). None when compute must take the step instead:
        another pseudo-input, inputs it would reject (it raises then), with nothing advanced."""
        compiled = self._step_law
        if compiled is None or type(command) is not np.ndarray or command.shape != (3,) \
                or command.dtype != np.float64 or not (math.isfinite(dt) and dt > 0.0):
            return None
        law, kp, kd, feedback_kp, feedback_kd, max_condition, limit, roll_reserve = compiled
        incremental = self.incremental
        if incremental is None:
            accel = position = _NO_VECTOR
            indi_condition = 0.0
        else:
            if angular_accel is None:
                return None
            accel = np.ascontiguousarray(angular_accel, dtype=float)
            position = np.ascontiguousarray(incremental.servos.state.position, dtype=float)
            if accel.shape != (3,) or position.shape != (3,):
                return None
            indi_condition = incremental.max_condition_number
        pseudo = self.pseudo_input
        # the reference model at its nominal frequency (the frequency limit never comes here)
        has_reference = law == MODEL_FOLLOWING_LAW and pseudo.reference is not None
        if has_reference:
            reference = pseudo.reference_rows()
            product, gammas = pseudo.transition_products(dt)
            new_reference = np.empty(reference.shape)
            if product.shape != reference.shape or not product.flags.c_contiguous:
                return None                 # not the layout the machine code was compiled for
        else:
            reference = product = gammas = new_reference = _NO_REFERENCE
        out, saturated = np.empty(STEP_SIZE), np.empty(3, dtype=np.bool_)
        if _step_entry(state, np.ascontiguousarray(command), law, kp, kd, feedback_kp,
                       feedback_kd, reference, has_reference, product, gammas, new_reference,
                       max_condition, incremental is not None, accel, indi_condition, position,
                       limit, roll_reserve, out, saturated):
            return None
        surfaces = out[SURFACES:SURFACES + 3]
        if has_reference:
            pseudo.set_reference_rows(new_reference)
        elif law == MODEL_FOLLOWING_LAW:
            pseudo.reference = (state[Y:Y + 3].copy(), state[Y_DOT:Y_DOT + 3].copy())
            pseudo.advance(dt, command)
        if incremental is not None:
            incremental.advance(dt, surfaces)
        diagnostics = {
            "condition_number": float(out[CONDITION]),
            "fallback_used": bool(out[FALLBACK]),
            "saturated": saturated,
            "v": out[V:V + 3],
            "y2_command": out[Y2_COMMAND:Y2_COMMAND + 3],
            "incremental_correction": out[CORRECTION:CORRECTION + 3],
            "surface_command_raw": out[RAW:RAW + 3],
        }
        return surfaces, diagnostics

    def law(self, x1, air, command, integral=None, terms=None):
        """Unlimited y2_com = [da, de, dr] of (5.2-16); the pseudo-input at the current (or the
        given) PID integrator state, which is not advanced; `terms`: inversion_terms(x1, air)
        when already computed. Returns (y2_com, terms, v, condition_number, fallback_used)."""
        if terms is None:
            terms = self.inversion_terms(x1, air)
        if isinstance(self.pseudo_input, PIDPseudoInput):
            v = self.pseudo_input.compute(terms.y, terms.y_dot, command, integral=integral)
        elif self.config.authority_error is not None:
            v = self.pseudo_input.compute(terms.y, terms.y_dot, command,
                                          omega_max=self.frequency_limit(terms))
        else:
            v = self.pseudo_input.compute(terms.y, terms.y_dot, command)
        y2_com, condition, fallback = solve_guarded(
            terms.decoupling, v - terms.drift, self.config.max_condition_number)
        return y2_com, terms, v, condition, fallback

    def frequency_limit(self, terms):
        """omega_max per output (alpha, beta, bank) [rad/s]: the control-power-aware bandwidth.

        The surfaces' full range gives each output an acceleration span of
        A = limit * sum_j |(L_G L_f h)_ij| about the drift (5.2-15, the box |delta_a|,
        |delta_e|, |delta_r| <= limit). The pseudo-input runs at no more than
        omega_max = sqrt(A / e), e = authority_error: an attitude error e asks for no more than
        the whole span, so at a low dynamic pressure (the release) the law does not saturate
        on every small error and bang between the stops."""
        span = self.config.surface_limit * np.abs(terms.decoupling).sum(axis=1)
        return np.sqrt(span / self.config.authority_error)

    def compute(self, x1, air, command, dt, terms=None, angular_accel=None):
        """One control step: (surface command [eL, eR, rudder] rad, diagnostics dict); `terms`:
        inversion_terms(x1, air) when already computed (they depend on the state only);
        `angular_accel`: the measured body angular acceleration [rad/s^2] (INDI only)."""
        x1 = _checked_vector("x1", x1, 8)
        command = _checked_vector("command (alpha, beta, bank)", command, 3)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0 s, got {dt}")
        if not x1[0] > 0.0:
            raise ValueError(f"x1[0] (airspeed) must be > 0 m/s, got {x1[0]}")
        if not (air.density >= 0.0 and air.speed_of_sound > 0.0 and math.isfinite(air.gravity)
                and math.isfinite(air.density) and math.isfinite(air.speed_of_sound)):
            raise ValueError(f"air must have density >= 0, speed_of_sound > 0, finite gravity, got {air}")
        if self.incremental is not None and angular_accel is None:
            raise ValueError("angular_accel: INDI needs the measured angular acceleration")
        y2_com, terms, v, condition, fallback = self.law(x1, air, command, terms=terms)
        correction = np.zeros(3)
        if self.incremental is not None:
            correction = self.incremental.correction(terms, angular_accel)
            y2_com = y2_com + correction
        surfaces, raw, saturated = limit_surfaces(y2_com, self.config.surface_limit,
                                                  self.config.roll_reserve)
        v_achieved = terms.drift + terms.decoupling @ (np.asarray(unmix(surfaces)) - correction)
        if isinstance(self.pseudo_input, PIDPseudoInput):
            self.pseudo_input.advance(dt, terms.y, command, v, v_achieved)
        elif isinstance(self.pseudo_input, ModelFollowingPseudoInput):
            self.pseudo_input.advance(dt, command)
        if self.incremental is not None:
            self.incremental.advance(dt, surfaces)
        diagnostics = {
            "condition_number": condition,
            "fallback_used": fallback,
            "saturated": saturated,
            "v": v,
            "v_achieved": v_achieved,
            "y2_command": y2_com,            # unlimited [da, de, dr] (5.2-16), INDI included
            "incremental_correction": correction,   # INDI's [da, de, dr] (zero for HDI)
            "surface_command_raw": raw,      # mixed, before limits [eL, eR, rudder]
            "drift": terms.drift,
            "decoupling": terms.decoupling,
            "y_dot": terms.y_dot,
        }
        return surfaces, diagnostics


def _checked_vector(name, value, size):
    array = np.asarray(value, dtype=float)
    if array.shape != (size,) or not np.isfinite(array).all():
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return array
