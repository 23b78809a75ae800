"""Rotations, quaternions, ZYX Euler angles and WGS84 geodesy (thesis A-1..A-13).

Conventions (docs/DESIGN.md section 2): quaternions are scalar first [w, x, y, z] and rotate body
vectors into NED, v_ned = R(q) v_body, i.e. R(q) = (B_H R)^T of (A-6). Frame-rotation matrices of
(A-1) map a vector's components into the rotated frame.
"""
import math
import threading

import numpy as np

from wires_plant.earth import WGS84_A, WGS84_E2, EarthModel, ned_rows   # data/earth.yaml
from wires_plant.exact_math import hypot

_WGS84 = EarthModel.load("wgs84")


# flat (row-major 3 x 3) indices of the cos, cos, sin, -sin entries of the frame rotations
# about x, y, z (A-1-a..c); the third diagonal entry is 1, the others 0
ROTATION_ENTRIES = {"x": np.array([4, 8, 5, 7]), "y": np.array([0, 8, 6, 2]),
                    "z": np.array([0, 4, 1, 3])}
_IDENTITY = np.eye(3)


def _rotation(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    matrix = _IDENTITY.copy()
    matrix.reshape(-1)[ROTATION_ENTRIES[axis]] = c, c, s, -s
    return matrix


def rot_x(angle):
    """Frame rotation about x (A-1-a): [[1, 0, 0], [0, c, s], [0, -s, c]]."""
    return _rotation("x", angle)


def rot_y(angle):
    """Frame rotation about y (A-1-b): [[c, 0, -s], [0, 1, 0], [s, 0, c]]."""
    return _rotation("y", angle)


def rot_z(angle):
    """Frame rotation about z (A-1-c): [[c, s, 0], [-s, c, 0], [0, 0, 1]]."""
    return _rotation("z", angle)


def dcm_ned_to_body(roll, pitch, yaw):
    """B_H R = R_x(roll) R_y(pitch) R_z(yaw) (A-6): v_body = B_H R v_ned."""
    return rot_x(roll) @ rot_y(pitch) @ rot_z(yaw)


def dcm_body_to_wind(alpha, beta):
    """W_B R = R_z(beta) R_y(-alpha) (A-13): v_wind = W_B R v_body."""
    return rot_z(beta) @ rot_y(-alpha)


def quat_multiply(p, q):
    """Hamilton product p * q (scalar first)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])


def quat_normalize(q):
    """Unit quaternion with a non-negative scalar part."""
    q = np.asarray(q, dtype=float)
    norm = math.sqrt(float(q @ q))
    if not (math.isfinite(norm) and norm > 0.0):
        raise ValueError("quaternion must be finite and non-zero")
    return q / norm if q[0] >= 0.0 else -q / norm


def quat_to_dcm_rows(q):
    """R(q) body -> NED as a tuple of row tuples (plain floats, for the integrators)."""
    w, x, y, z = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
            (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
            (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)))


def quat_to_dcm(q):
    """R(q): body -> NED (v_ned = R v_body), = (B_H R)^T of (A-6)."""
    return np.array(quat_to_dcm_rows(q))


def quat_from_euler(roll, pitch, yaw):
    """Quaternion of ZYX Euler angles (yaw, then pitch, then roll), body -> NED."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array([cr * cp * cy + sr * sp * sy,
                     sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy])


def quat_from_dcm_rows(m):
    """Unit quaternion (scalar first, non-negative scalar part) of a rotation given as row
    tuples, R mapping body vectors into the reference frame (the inverse of quat_to_dcm_rows):
    Shepperd's method, the largest of w, x, y, z computed from the diagonal."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    trace = m00 + m11 + m22
    if trace >= m00 and trace >= m11 and trace >= m22:
        w = 0.5 * math.sqrt(1.0 + trace)
        f = 0.25 / w
        q = (w, (m21 - m12) * f, (m02 - m20) * f, (m10 - m01) * f)
    elif m00 >= m11 and m00 >= m22:
        x = 0.5 * math.sqrt(1.0 + 2.0 * m00 - trace)
        f = 0.25 / x
        q = ((m21 - m12) * f, x, (m01 + m10) * f, (m02 + m20) * f)
    elif m11 >= m22:
        y = 0.5 * math.sqrt(1.0 + 2.0 * m11 - trace)
        f = 0.25 / y
        q = ((m02 - m20) * f, (m01 + m10) * f, y, (m12 + m21) * f)
    else:
        z = 0.5 * math.sqrt(1.0 + 2.0 * m22 - trace)
        f = 0.25 / z
        q = ((m10 - m01) * f, (m02 + m20) * f, (m12 + m21) * f, z)
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    sign = 1.0 if q[0] >= 0.0 else -1.0
    return (sign * q[0] / norm, sign * q[1] / norm, sign * q[2] / norm, sign * q[3] / norm)


def quat_from_dcm(matrix):
    """quat_from_dcm_rows of a 3x3 array, as an array."""
    m = np.asarray(matrix, dtype=float)
    return np.array(quat_from_dcm_rows(tuple(tuple(row) for row in m.tolist())))


def quat_to_euler(q):
    """(roll, pitch, yaw) ZYX Euler angles of a unit quaternion; pitch clipped to [-pi/2, pi/2]."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_rate(q, rates_body):
    """q_dot = q * [0, omega] / 2 for body rates omega = (P, Q, R), as a tuple of floats."""
    w, x, y, z = q
    p, r_q, r = rates_body
    return (0.5 * (-x * p - y * r_q - z * r), 0.5 * (w * p + y * r - z * r_q),
            0.5 * (w * r_q - x * r + z * p), 0.5 * (w * r + x * r_q - y * p))


def euler_rates(roll, pitch, rates_body):
    """(roll_dot, pitch_dot, yaw_dot) from body rates (A-58-c)."""
    p, q, r = rates_body
    sr, cr = math.sin(roll), math.cos(roll)
    tp = math.tan(pitch)
    return (p + (q * sr + r * cr) * tp, q * cr - r * sr, (q * sr + r * cr) / math.cos(pitch))


def air_angles(velocity_air_body):
    """(airspeed, alpha, beta) of the air-relative body velocity (A-9, A-10)."""
    u, v, w = velocity_air_body
    airspeed = math.sqrt(u * u + v * v + w * w)
    if airspeed <= 0.0:
        raise ValueError("air-relative velocity must be non-zero")
    return airspeed, math.atan2(w, u), math.asin(v / airspeed)


def velocity_from_air_angles(airspeed, alpha, beta):
    """Body-axis velocity [U, V, W] of (airspeed, alpha, beta) (A-65)."""
    cb = math.cos(beta)
    return np.array([airspeed * math.cos(alpha) * cb, airspeed * math.sin(beta),
                     airspeed * math.sin(alpha) * cb])


def flight_path_and_course(velocity_ned):
    """(flight-path angle, climb positive; course from north, east positive) (A-7, A-8).

    (A-7-b) as printed lacks the minus sign of the NED down component; (A-7-a)'s arccos loses the
    sign of the course: atan2 is used."""
    vn, ve, vd = velocity_ned
    return math.atan2(-vd, hypot(vn, ve)), math.atan2(ve, vn)


def local_north_east(latitude, longitude, origin_latitude, origin_longitude):
    """(north, east) [m] of a point from an origin over the ellipsoid's local radii at the
    origin, height 0: the inverse of geodetic_rates there (map_ned of a target given in WGS84)."""
    lat_rate = geodetic_rates(origin_latitude, 0.0, (1.0, 0.0, 0.0))[0]
    lon_rate = geodetic_rates(origin_latitude, 0.0, (0.0, 1.0, 0.0))[1]
    return (latitude - origin_latitude) / lat_rate, (longitude - origin_longitude) / lon_rate


class _RollWork(threading.local):
    """roll_for_velocity_bank's per-thread arrays: the factors rot_x(bank), rot_z(beta),
    rot_y(flight_path), rot_y(-alpha) (views of one array, their constant entries set once)
    and the products ned -> wind, body -> wind (its transpose a view) and ned -> body."""
    # the factors' cos, cos, sin, -sin entries in the flat array
    ENTRIES = np.concatenate([9 * k + ROTATION_ENTRIES[axis] for k, axis in enumerate("xzyy")])

    def __init__(self):
        factors = np.tile(_IDENTITY, (4, 1, 1))
        self.flat = factors.reshape(-1)
        self.bank, self.sideslip, self.path, self.attack = factors
        self.ned_to_wind, self.body_to_wind, self.ned_to_body = np.empty((3, 3, 3))
        self.wind_to_body = self.body_to_wind.T


_ROLL_WORK = _RollWork()


def roll_for_velocity_bank(alpha, beta, flight_path, bank):
    """ZYX Euler roll of the body whose air-relative velocity has flight-path angle, course 0
    and velocity bank angle `bank` (mu, the bank of the point-mass model, about the velocity),
    at angle of attack alpha and sideslip beta: body <- wind (A-13) after NED -> wind.

    rot_x(bank) rot_y(flight_path), dcm_body_to_wind(alpha, beta) and the transpose's product
    with the first, by np.dot into per-thread arrays: the same BLAS products of the same 3 x 3
    layouts as the `@` of freshly built matrices, bit for bit."""
    work = _ROLL_WORK
    cb, sb = math.cos(bank), math.sin(bank)
    cz, sz = math.cos(beta), math.sin(beta)
    cf, sf = math.cos(flight_path), math.sin(flight_path)
    minus_alpha = -alpha
    ca, sa = math.cos(minus_alpha), math.sin(minus_alpha)
    work.flat[_RollWork.ENTRIES] = (cb, cb, sb, -sb, cz, cz, sz, -sz,
                                    cf, cf, sf, -sf, ca, ca, sa, -sa)
    np.dot(work.bank, work.path, out=work.ned_to_wind)
    np.dot(work.sideslip, work.attack, out=work.body_to_wind)
    np.dot(work.wind_to_body, work.ned_to_wind, out=work.ned_to_body)
    return math.atan2(work.ned_to_body[1, 2], work.ned_to_body[2, 2])


def geodetic_to_ecef(latitude, longitude, height):
    """ECEF position [m] of WGS84 geodetic coordinates."""
    return _WGS84.ecef(latitude, longitude, height)


def ecef_to_geodetic(position_ecef):
    """(latitude, longitude, height) of a WGS84 ECEF position (A-2, A-3; wires_plant.earth)."""
    return _WGS84.geodetic(position_ecef)


def dcm_ecef_to_ned(latitude, longitude):
    """H_G R (A-4-b): v_ned = H_G R v_ecef."""
    return np.array(ned_rows(latitude, longitude))


def geodetic_rates(latitude, height, velocity_ned):
    """(latitude_dot, longitude_dot, height_dot) of a ground velocity NED over the WGS84 ellipsoid."""
    sl = math.sin(latitude)
    den = 1.0 - WGS84_E2 * sl * sl
    prime_vertical = WGS84_A / math.sqrt(den)
    meridian = WGS84_A * (1.0 - WGS84_E2) / (den * math.sqrt(den))
    vn, ve, vd = velocity_ned
    return (vn / (meridian + height), ve / ((prime_vertical + height) * math.cos(latitude)), -vd)
