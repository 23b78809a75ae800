"""Compiled (numba) kernels of the guidance: the bank series (C-2-b), the population glide, the
fitness (C-3) and the GA's offspring and selection arithmetic (genetic.py draws the random
numbers, in the order of its numpy form, so the streams are those of the seed).

`integrate_population` integrates every individual of a GA population to the terminal altitude
with the point-mass equations (C-1, signs corrected, docs/DESIGN.md section 7), the same
algorithm as point_mass.PointMassModel's numpy integrator (its cross-check reference): fixed-step
RK4, the first step in geometric sub-steps resolving the bank transient, the alpha-schedule band
switch split at its Hermite-located crossing, the terminal crossing on the cubic Hermite
interpolant of the last step. The physics enters only through tables that point_mass.py samples
from the plant's single sources (us1976, AeroDatabase.trimmed_lift_drag, the wind callable).
All functions are compiled with cache=True (on-disk cache, compiled once per machine).
"""
import contextlib
import math

import numba
import numpy as np
from numba import njit, prange

# columns of the altitude table (rows on a uniform altitude grid)
AIR_QSM, AIR_INV_SOUND, WIND_N, WIND_E, SHEAR_N, SHEAR_E = range(6)
AIR_COLUMNS = 6
_H = 3   # altitude index of the state (point_mass.STATE_NAMES)
# |error| exp(-t / lag) < 2^-60 once t >= lag (ln|error| + _SETTLED_LOG): the transient then
# leaves any bank of magnitude >= _SETTLED_BANK unchanged in floating point (_bank)
_SETTLED_LOG = 60.0 * math.log(2.0) + 1.0
_SETTLED_BANK = 2.0 ** -6


def table_blob(altitude_rows, mach, cell_index, lift, drag):
    """The kernel's tables as one float array (altitude rows (K, 6), Mach breakpoints (M,),
    breakpoint index of each Mach cell (C,), CL (2, M), CD (2, M), in that order) and the
    offsets of its parts (Mach, index, CL, CD): one array, so that a derivative call costs one
    reference count instead of one per table."""
    parts = (np.ravel(altitude_rows), mach, np.asarray(cell_index, dtype=float),
             np.ravel(lift), np.ravel(drag))
    offsets = np.cumsum([p.size for p in parts])[:-1]
    return np.concatenate(parts), tuple(int(o) for o in offsets)


@njit(cache=True)
def series_value(genes, cos_1, sin_1, bank_limit):
    """Bank [rad] of (C-2-b) for one individual's genes (a0, a1..az, b1..bz, omega) given
    cos/sin of omega t (a0max = amax = bmax = 1)."""
    z = (genes.shape[0] - 2) // 2
    cos_n, sin_n = cos_1, sin_1
    series = 0.0
    for n in range(1, z + 1):
        if n > 1:   # cos/sin of n omega t by the angle-addition recurrence
            cos_n, sin_n = cos_n * cos_1 - sin_n * sin_1, sin_n * cos_1 + cos_n * sin_1
        series += genes[n] * cos_n + genes[z + n] * sin_n
    return bank_limit / (z + 1) * (genes[0] + series / math.sqrt(2.0))   # (C-2-b)


@njit(cache=True)
def series_values(genes, times, bank_limit):
    """Bank [rad] (T, N) of (C-2-b) for genes (N, n_genes) at per-individual times (T, N) [s]."""
    out = np.empty(times.shape)
    for k in range(times.shape[0]):
        for i in range(genes.shape[0]):
            phase = genes[i, -1] * times[k, i]
            out[k, i] = series_value(genes[i], math.cos(phase), math.sin(phase), bank_limit)
    return out


@njit(cache=True)
def _bank(genes, cos_1, sin_1, t, bank_limit, error, lag, settled):
    """(cos, sin) of the bank of one individual at time t (cos/sin of omega t given), with the
    first-order transient error exp(-t/lag), skipped where it cannot change the sum: past 746
    lags (exp underflows to 0) or past `settled` (_SETTLED_LOG) for |bank| >= _SETTLED_BANK
    (the term is then below half an ulp of the bank)."""
    value = series_value(genes, cos_1, sin_1, bank_limit)
    if error != 0.0 and t < 746.0 * lag and (t < settled or abs(value) < _SETTLED_BANK):
        value += error * math.exp(-t / lag)
    return math.cos(value), math.sin(value)


@njit(cache=True)
def _bank_at(genes, t, bank_limit, error, lag, settled):
    """(cos, sin) of the bank of one individual at any time t."""
    phase = genes[-1] * t
    return _bank(genes, math.cos(phase), math.sin(phase), t, bank_limit, error, lag, settled)


@njit(cache=True, inline="always")   # inlined: a call per evaluation costs as much as its work
def _derivative(y, cos_bank, sin_bank, band, tables):
    """d/dt of the state y (6-tuple), (C-1) corrected, with the steady wind and its shear, as a
    6-tuple (the state lives in registers: no work arrays, no reference counts).

    tables: (g, first altitude, 1 / altitude step, altitude rows K, Mach breakpoints M, first
    Mach, 1 / Mach cell, Mach cells C, has_wind, wind_shear, constant wind bias north, east,
    down, offsets of the Mach breakpoints, cell index, CL (2, M) and CD (2, M) of the (low,
    high) alpha band in the blob, blob (table_blob: the altitude rows (K, 6) first))."""
    gravity, h_first, h_scale, rows, m_count, m_first, m_scale, cells, has_wind, shear, \
        bias_n, bias_e, bias_d, o_mach, o_index, o_lift, o_drag, blob = tables
    speed, altitude = y[0], y[_H]
    inv_speed = 1.0 / speed
    sin_g, cos_g = math.sin(y[1]), math.cos(y[1])
    sin_c, cos_c = math.sin(y[2]), math.cos(y[2])
    # uniform altitude grid: linear interpolation, held constant beyond the ends (as np.interp)
    x = (altitude - h_first) * h_scale
    last = rows - 1
    if x <= 0.0:
        j, frac = 0, 0.0
    elif x >= last:
        j, frac = last - 1, 1.0
    else:
        j = min(int(x), last - 1)
        frac = x - j
    row, nxt = j * AIR_COLUMNS, (j + 1) * AIR_COLUMNS      # altitude rows j and j + 1
    qsm = blob[row + AIR_QSM] + frac * (blob[nxt + AIR_QSM] - blob[row + AIR_QSM])  # q S / (m V^2)
    mach = speed * (blob[row + AIR_INV_SOUND]
                    + frac * (blob[nxt + AIR_INV_SOUND] - blob[row + AIR_INV_SOUND]))
    # CL, CD at the band's alpha: linear in Mach between the database breakpoints, clamped
    m_last = m_count - 1
    lift, drag = o_lift + band * m_count, o_drag + band * m_count   # the band's CL, CD rows
    if mach <= blob[o_mach]:
        cl, cd = blob[lift], blob[drag]
    elif mach >= blob[o_mach + m_last]:
        cl, cd = blob[lift + m_last], blob[drag + m_last]
    else:   # cells hold at most one breakpoint: the cell's index is off by at most one
        m = int(blob[o_index + min(int((mach - m_first) * m_scale), cells - 1)])
        if mach < blob[o_mach + m]:
            m -= 1
        elif mach >= blob[o_mach + m + 1]:
            m += 1
        w = (mach - blob[o_mach + m]) / (blob[o_mach + m + 1] - blob[o_mach + m])
        cl = blob[lift + m] + w * (blob[lift + m + 1] - blob[lift + m])
        cd = blob[drag + m] + w * (blob[drag + m + 1] - blob[drag + m])
    dynamic = qsm * speed * speed
    lift_m, drag_m = cl * dynamic, cd * dynamic                                # L/m, D/m
    horizontal = speed * cos_g
    inv_horizontal = 1.0 / horizontal
    d_speed = -gravity * sin_g - drag_m                                        # (C-1-a) corrected
    d_gamma = (lift_m * cos_bank - gravity * cos_g) * inv_speed               # (C-1-b) corrected
    d_chi = lift_m * sin_bank * inv_horizontal                                 # (C-1-c)
    d_h = speed * sin_g - bias_d                                               # (C-1-d) + bias
    d_north = horizontal * cos_c + bias_n                                      # (C-1-e) + wind
    d_east = horizontal * sin_c + bias_e                                       # (C-1-f) + wind
    if has_wind:
        d_north += blob[row + WIND_N] + frac * (blob[nxt + WIND_N] - blob[row + WIND_N])
        d_east += blob[row + WIND_E] + frac * (blob[nxt + WIND_E] - blob[row + WIND_E])
        if shear:
            # -dW/dt = -(dW/dh) h_dot on the wind axes: along-track and cross-track parts
            rate_n = (blob[row + SHEAR_N] + frac * (blob[nxt + SHEAR_N] - blob[row + SHEAR_N])) * d_h
            rate_e = (blob[row + SHEAR_E] + frac * (blob[nxt + SHEAR_E] - blob[row + SHEAR_E])) * d_h
            along = rate_n * cos_c + rate_e * sin_c
            cross = rate_e * cos_c - rate_n * sin_c
            d_speed -= along * cos_g
            d_gamma += along * sin_g * inv_speed
            d_chi -= cross * inv_horizontal
    return d_speed, d_gamma, d_chi, d_h, d_north, d_east


@njit(cache=True)
def _slope(y, cos_bank, sin_bank, band, tables):
    """_derivative as a call, for the rare sites (each inlined copy costs compile time)."""
    return _derivative(y, cos_bank, sin_bank, band, tables)


@njit(cache=True, inline="always")
def _along(y, a, k):
    """y + a k for 6-tuples."""
    return (y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3], y[4] + a * k[4],
            y[5] + a * k[5])


@njit(cache=True, inline="always")   # inlined: a call per step costs as much as its work
def _rk4(y, k1, step, bank_mid, bank_end, band, tables):
    """One classical RK4 step from y (slope k1), 6-tuples; banks as (cos, sin)."""
    half = 0.5 * step
    k2 = _derivative(_along(y, half, k1), bank_mid[0], bank_mid[1], band, tables)
    k3 = _derivative(_along(y, half, k2), bank_mid[0], bank_mid[1], band, tables)
    k4 = _derivative(_along(y, step, k3), bank_end[0], bank_end[1], band, tables)
    return _rk4_sum(y, k1, k2, k3, k4, step)


@njit(cache=True, inline="always")
def _rk4_sum(y, k1, k2, k3, k4, step):
    """The RK4 update y + step/6 (k1 + 2 (k2 + k3) + k4) for 6-tuples."""
    sixth = step / 6.0
    return (y[0] + sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
            y[1] + sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
            y[2] + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
            y[3] + sixth * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
            y[4] + sixth * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
            y[5] + sixth * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]))


@njit(cache=True)
def _rk4_call(y, k1, step, bank_mid, bank_end, band, tables):
    """_rk4 for the alpha switch, once per glide: its stages are _slope's calls, as _rk4
    inlined here (three more copies of _derivative) cost about 7 s of cold compile."""
    half = 0.5 * step
    k2 = _slope(_along(y, half, k1), bank_mid[0], bank_mid[1], band, tables)
    k3 = _slope(_along(y, half, k2), bank_mid[0], bank_mid[1], band, tables)
    k4 = _slope(_along(y, step, k3), bank_end[0], bank_end[1], band, tables)
    return _rk4_sum(y, k1, k2, k3, k4, step)


@njit(cache=True)
def _hermite(theta, p0, m0, p1, m1):
    t2 = theta * theta
    t3 = t2 * theta
    return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + theta) * m0 + (3 * t2 - 2 * t3) * p1 + (t3 - t2) * m1


@njit(cache=True)
def _crossing(y0, f0, y1, f1, step, level):
    """theta in [0, 1] where the cubic Hermite interpolant of the step reaches altitude `level`
    (linear guess, 3 Newton iterations, as point_mass._hermite_crossing)."""
    h0, h1 = y0[_H], y1[_H]
    m0, m1 = step * f0[_H], step * f1[_H]
    theta = min(max((h0 - level) / max(h0 - h1, 1e-12), 0.0), 1.0)
    for _ in range(3):
        t2 = theta * theta
        value = _hermite(theta, h0, m0, h1, m1)
        slope = (6 * t2 - 6 * theta) * h0 + (3 * t2 - 4 * theta + 1) * m0 \
            + (6 * theta - 6 * t2) * h1 + (3 * t2 - 2 * theta) * m1
        theta = min(max(theta - (value - level) / (slope if slope < 0.0 else -1e-12), 0.0), 1.0)
    return theta


@njit(cache=True)
def _finite(y):
    for value in y:
        if not math.isfinite(value):
            return False
    return True


@njit(cache=True)
def _glide(i, initial, g, error, bank_limit, lag, transient, sub_bounds, step, n_steps,
           terminal, switch_altitude, tables, record, landing_time, landing_state, path_length,
           landed, valid, states, rows):
    """Integrate individual i (genes g (n_genes,)) and write its column of the outputs."""
    half = 0.5 * step
    settled = lag * (math.log(abs(error)) + _SETTLED_LOG) if error != 0.0 else 0.0
    # cos/sin of omega t on the half-step grid by rotation (one half step per rotation)
    cos_h, sin_h = math.cos(g[-1] * half), math.sin(g[-1] * half)
    cos_t, sin_t = 1.0, 0.0
    y = (initial[0], initial[1], initial[2], initial[3], initial[4], initial[5])
    band = 1 if y[_H] >= switch_altitude else 0
    bank_end = _bank(g, 1.0, 0.0, 0.0, bank_limit, error, lag, settled)
    k1 = _slope(y, bank_end[0], bank_end[1], band, tables)
    if record:
        for s in range(6):
            states[0, s, i] = y[s]
    path = 0.0
    done = False
    k = 0
    for k in range(n_steps):
        t = k * step
        cos_t, sin_t = cos_t * cos_h - sin_t * sin_h, sin_t * cos_h + cos_t * sin_h
        bank_mid = _bank(g, cos_t, sin_t, t + half, bank_limit, error, lag, settled)
        cos_t, sin_t = cos_t * cos_h - sin_t * sin_h, sin_t * cos_h + cos_t * sin_h
        bank_end = _bank(g, cos_t, sin_t, t + step, bank_limit, error, lag, settled)
        # the step: RK4 of the whole step, or of the geometric sub-steps through the exponential
        # transient (the first step), then the slope at its end: one call site each of the
        # inlined _rk4 and _derivative (numba's IR inlining compiles every copy anew)
        sub_stepped = k == 0 and transient
        count = sub_bounds.shape[0] - 1 if sub_stepped else 1
        y_new, k1_new, new_band = y, k1, band
        for sub in range(count):
            last = sub + 1 == count
            if sub_stepped:
                a, b = sub_bounds[sub], sub_bounds[sub + 1]
                h, at_end = b - a, _bank_at(g, b, bank_limit, error, lag, settled)
                mid = _bank_at(g, 0.5 * (a + b), bank_limit, error, lag, settled)
                end = bank_end if last else at_end   # the last slope at the grid's bank
            else:
                h, mid, at_end, end = step, bank_mid, bank_end, bank_end
            y_new = _rk4(y_new, k1_new, h, mid, at_end, band, tables)
            if last:
                new_band = 1 if y_new[_H] >= switch_altitude else 0
            k1_new = _derivative(y_new, end[0], end[1], new_band, tables)
        if new_band != band:   # alpha switch inside the step: split it at the crossing
            first = _crossing(y, k1, y_new, k1_new, step, switch_altitude) * step
            at_first = _bank_at(g, t + first, bank_limit, error, lag, settled)
            y_mid = _rk4_call(y, k1, first, _bank_at(g, t + 0.5 * first, bank_limit, error, lag,
                                                     settled), at_first, band, tables)
            f_mid = _slope(y_mid, at_first[0], at_first[1], new_band, tables)
            at_end = _bank_at(g, t + step, bank_limit, error, lag, settled)
            y_new = _rk4_call(y_mid, f_mid, step - first,
                              _bank_at(g, t + first + 0.5 * (step - first), bank_limit, error,
                                       lag, settled), at_end, new_band, tables)
            k1_new = _slope(y_new, at_end[0], at_end[1], new_band, tables)
        band = new_band
        increment = math.sqrt((y_new[3] - y[3]) ** 2 + (y_new[4] - y[4]) ** 2 + (y_new[5] - y[5]) ** 2)
        path += increment
        if y_new[_H] <= terminal:   # landing: Hermite crossing of the terminal altitude
            theta = _crossing(y, k1, y_new, k1_new, step, terminal)
            for s in range(6):
                landing_state[s, i] = _hermite(theta, y[s], step * k1[s], y_new[s], step * k1_new[s])
            landing_state[_H, i] = terminal
            landing_time[i] = t + theta * step
            path_length[i] = path - increment + math.sqrt(
                (landing_state[3, i] - y[3]) ** 2 + (landing_state[4, i] - y[4]) ** 2
                + (landing_state[5, i] - y[5]) ** 2)
            landed[i] = True
            valid[i] = _finite(landing_state[:, i])
            done = True
        else:
            y, k1 = y_new, k1_new
        if record:
            for s in range(6):
                states[k + 1, s, i] = landing_state[s, i] if done else y[s]
        rows[i] = k + 2
        if done or not _finite(y):   # landed, or diverged (invalid: stop this individual)
            break
    if not done:
        landing_time[i] = (k + 1) * step
        for s in range(6):
            landing_state[s, i] = y[s]
        path_length[i] = path
        valid[i] = _finite(y)


@contextlib.contextmanager
def kernel_threads(count: int):
    """Run the calling thread's parallel kernels on `count` threads (at most numba's pool).

    numba's thread count is per calling thread, so a planning thread does not change the others'.
    """
    previous = numba.get_num_threads()
    numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


@njit(cache=True, parallel=True)   # individuals in parallel: each writes only its own column
def integrate_population(initial, initial_bank, genes, bank_limit, lag, sub_bounds, step, n_steps,
                         terminal, switch_altitude, tables, record):
    """Glide of every individual (genes (N, n_genes)) from the state `initial` (6,).

    lag > 0: bank transient from initial_bank (first step in the sub-steps `sub_bounds`).
    Returns (landing_time (N,), landing_state (6, N), path_length (N,), landed (N,), valid (N,),
    recorded states (T, 6, N) or (0, 6, N), recorded row count per individual (N,)).
    """
    n = genes.shape[0]
    errors = np.zeros(n)
    if lag > 0.0:
        for i in range(n):
            errors[i] = initial_bank - series_value(genes[i], 1.0, 0.0, bank_limit)
    transient = lag > 0.0 and np.any(errors != 0.0)
    landing_time = np.empty(n)
    landing_state = np.empty((6, n))
    path_length = np.empty(n)
    landed = np.zeros(n, dtype=np.bool_)
    valid = np.ones(n, dtype=np.bool_)
    states = np.empty((n_steps + 1 if record else 0, 6, n))
    rows = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        # the index as int64, as the function's typing sees it: the parallel loop's own is
        # unsigned, and _glide (most of the kernel's cold compile) was compiled for both
        _glide(np.int64(i), initial, genes[i], errors[i], bank_limit, lag, transient,
               sub_bounds, step, n_steps, terminal, switch_altitude, tables, record,
               landing_time, landing_state, path_length, landed, valid, states, rows)
    return landing_time, landing_state, path_length, landed, valid, states, rows


@njit(cache=True)
def wrap(angle):
    """Angle wrapped to [-pi, pi): (angle + pi) mod 2 pi - pi (the remainder of numpy and Python,
    with the sign of the divisor)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def fitness_terms(landing_state, path_length, target_north, target_east, target_heading,
                  straight, degrees, band, band_weight):
    """(P_range, P_dis, P_azi) (N,) of (C-3-b..d) (genetic.fitness_terms); band > 0 [rad]: the
    heading error inside it counts band_weight times, beyond it in full."""
    n = landing_state.shape[1]
    p_range, p_dis, p_azi = np.empty(n), np.empty(n), np.empty(n)
    if degrees:
        band = band * (180.0 / math.pi)
    for i in range(n):
        p_range[i] = math.hypot(landing_state[4, i] - target_north, landing_state[5, i] - target_east)
        p_dis[i] = path_length[i] / straight
        error = wrap(landing_state[2, i] - target_heading)
        if degrees:
            error = error * (180.0 / math.pi)
        if band > 0.0:
            inside, beyond = min(abs(error), band), max(abs(error) - band, 0.0)
            p_azi[i] = (band_weight * inside * inside + beyond * beyond) / (2.0 * math.pi)
        else:
            p_azi[i] = error * error / (2.0 * math.pi)
    return p_range, p_dis, p_azi


@njit(cache=True)
def fitness_value(p_range, p_dis, p_azi, landed, valid, w_range, w_dis, w_azi, penalty):
    """(C-3-a) weighted sum, + penalty when not landed, inf when invalid (genetic.fitness_value)."""
    n = p_range.shape[0]
    value = np.empty(n)
    for i in range(n):
        v = w_range * p_range[i] + w_dis * p_dis[i] + w_azi * p_azi[i]
        v = v + (0.0 if landed[i] else penalty)
        value[i] = v if valid[i] and math.isfinite(v) else np.inf
    return value


@njit(cache=True)
def offspring(parents, order, blend, mutated, fresh, alpha, lower, upper):
    """Children of one generation (genetic._offspring): BLX-alpha children of the pairs
    (order[0::2], order[1::2]) from the uniform draws blend (2, pairs, genes), the first
    len(parents) of them kept, clipped to [lower, upper]; rows `mutated` then redrawn
    uniformly from `fresh`. Elementwise as numpy's minimum, maximum and clip."""
    n, genes = parents.shape
    pairs = blend.shape[1]
    children = np.empty((n, genes))
    for c in range(2):
        for p in range(pairs):
            row = c * pairs + p
            if row >= n:
                break
            for j in range(genes):
                f, s = parents[order[2 * p], j], parents[order[2 * p + 1], j]
                low = f if f <= s else s
                high = f if f >= s else s
                spread = alpha * (high - low)
                low, high = low - spread, high + spread
                x = low + blend[c, p, j] * (high - low)
                x = x if x > lower[j] else lower[j]
                children[row, j] = x if x < upper[j] else upper[j]
    for k in range(mutated.shape[0]):
        for j in range(genes):
            children[mutated[k], j] = lower[j] + fresh[k, j] * (upper[j] - lower[j])
    return children


@njit(cache=True)
def select(genes, values, children, child_values):
    """SGA survivors: the len(genes) best of parents then children, stable in that order."""
    n = genes.shape[0]
    pool = np.concatenate((genes, children))
    pool_values = np.concatenate((values, child_values))
    keep = np.argsort(pool_values, kind="mergesort")[:n]
    return pool[keep], pool_values[keep]
