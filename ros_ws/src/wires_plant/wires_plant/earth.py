"""Earth models of `plant.earth` (data/earth.yaml): the WGS-84 ellipsoid with J2 gravitation and
a round Earth with point-mass gravitation, rotating or not; geodesy on them.

The compiled kernels take an EarthModel's `kernel_parameters` (indices A, E2, GM, J2, OMEGA):
geodetic <-> ECEF (Earth-centred, Earth-fixed) positions, the local NED axes of a point, and
the gravitation (mass attraction only; the centripetal term of the rotating frame is added by
the equations of motion).
"""
import dataclasses
import math
import pathlib

import numpy as np
import yaml
from numba import njit

DATA_FILE = pathlib.Path(__file__).resolve().parent / "data" / "earth.yaml"
EARTH_MODELS = ("flat", "wgs84", "sphere")
A, E2, GM, J2, OMEGA = range(5)          # indices of EarthModel.kernel_parameters


@dataclasses.dataclass(frozen=True)
class EarthModel:
    """A round Earth: ellipsoid (a, f), gravitational parameter, J2, rotation rate [rad/s]."""
    name: str
    equatorial_radius_m: float
    flattening: float
    gm_m3ps2: float
    j2: float
    rotation_radps: float

    def __post_init__(self):
        a, f = self.equatorial_radius_m, self.flattening
        if not (math.isfinite(a) and a > 0.0 and 0.0 <= f < 1.0):
            raise ValueError(f"earth {self.name}: radius must be > 0 and flattening in [0, 1)")
        if not (math.isfinite(self.gm_m3ps2) and self.gm_m3ps2 > 0.0):
            raise ValueError(f"earth {self.name}: gm_m3ps2 must be > 0")
        if not (math.isfinite(self.j2) and math.isfinite(self.rotation_radps)):
            raise ValueError(f"earth {self.name}: j2 and rotation_radps must be finite")
        e2 = eccentricity_squared(a, f)
        parameters = np.array([a, e2, self.gm_m3ps2, self.j2, self.rotation_radps])
        parameters.setflags(write=False)
        object.__setattr__(self, "kernel_parameters", parameters)

    @property
    def polar_radius_m(self):
        return self.equatorial_radius_m * (1.0 - self.flattening)

    @property
    def eccentricity_squared(self):
        return float(self.kernel_parameters[E2])

    @classmethod
    def load(cls, name="wgs84", rotating=True, path=None):
        """Model `name` of the data file (wgs84 or sphere); rotating=False sets the rate to 0."""
        models = yaml.safe_load(pathlib.Path(path or DATA_FILE).read_text())
        if name not in models:
            raise ValueError(f"earth: unknown model {name!r}; one of {sorted(models)}")
        m = models[name]
        try:
            return cls(name=name, equatorial_radius_m=float(m["equatorial_radius_m"]),
                       flattening=1.0 / float(m["inverse_flattening"]),
                       gm_m3ps2=float(m["gm_m3ps2"]), j2=float(m["j2"]),
                       rotation_radps=float(m["rotation_radps"]) if rotating else 0.0)
        except KeyError as error:
            raise ValueError(f"earth {name}: lacks field {error.args[0]}") from None

    def ecef(self, latitude, longitude, height):
        """ECEF position [m] of geodetic coordinates [rad, rad, m]."""
        return np.array(ecef_of_geodetic(latitude, longitude, height, self.kernel_parameters))

    def geodetic(self, position_ecef):
        """(latitude, longitude, height) [rad, rad, m] of an ECEF position [m]."""
        x, y, z = (float(v) for v in position_ecef)
        return geodetic_of_ecef(x, y, z, self.kernel_parameters)

    def gravitation(self, position_ecef):
        """Gravitational acceleration [m/s^2] in ECEF axes at an ECEF position."""
        x, y, z = (float(v) for v in position_ecef)
        return np.array(gravitation(x, y, z, self.kernel_parameters))


def eccentricity_squared(a, f):
    """e^2 = (a^2 - b^2) / a^2, b = a (1 - f) (thesis A-3-c)."""
    b = a * (1.0 - f)
    return (a**2 - b**2) / a**2


_WGS84 = yaml.safe_load(DATA_FILE.read_text())["wgs84"]
WGS84_A = float(_WGS84["equatorial_radius_m"])                 # table A-1
WGS84_F = 1.0 / float(_WGS84["inverse_flattening"])
WGS84_E2 = eccentricity_squared(WGS84_A, WGS84_F)


@njit(cache=True)
def ecef_of_geodetic(latitude, longitude, height, earth):
    """ECEF position (x, y, z) [m] of geodetic latitude, longitude [rad] and height [m]."""
    a, e2 = earth[A], earth[E2]
    sl, cl = math.sin(latitude), math.cos(latitude)
    n = a / math.sqrt(1.0 - e2 * sl * sl)                    # prime-vertical radius
    return ((n + height) * cl * math.cos(longitude), (n + height) * cl * math.sin(longitude),
            (n * (1.0 - e2) + height) * sl)


@njit(cache=True, inline='always')
def geodetic_of_ecef(x, y, z, earth):
    """(latitude, longitude, height) of an ECEF position: Bowring's formula (thesis A-2, A-3)
    refined by one fixed-point step on the latitude (error below 1e-12 rad up to 100 km);
    the height as p cos(lat) + z sin(lat) - a^2/N, regular at the poles. f = 0 gives the
    geocentric latitude and the radial height of the sphere exactly."""
    a, e2 = earth[A], earth[E2]
    b = a * math.sqrt(1.0 - e2)
    ep2 = e2 / (1.0 - e2)
    p = math.hypot(x, y)                                                     # (A-3-a)
    theta = math.atan2(z * a, p * b)                                         # (A-3-b)
    latitude = math.atan2(z + ep2 * b * math.sin(theta) ** 3,
                          p - e2 * a * math.cos(theta) ** 3)                 # (A-2-a)
    sl = math.sin(latitude)
    n = a / math.sqrt(1.0 - e2 * sl * sl)
    latitude = math.atan2(z + e2 * n * sl, p)                                # refinement
    sl, cl = math.sin(latitude), math.cos(latitude)
    n = a / math.sqrt(1.0 - e2 * sl * sl)
    height = p * cl + z * sl - n * (1.0 - e2 * sl * sl)
    return latitude, math.atan2(y, x), height                                # (A-2-b)


@njit(cache=True, inline='always')
def ned_rows(latitude, longitude):
    """Rows of H_G R (A-4-b): v_ned = H_G R v_ecef, as a tuple of row tuples."""
    sl, cl = math.sin(latitude), math.cos(latitude)
    so, co = math.sin(longitude), math.cos(longitude)
    return ((-sl * co, -sl * so, cl), (-so, co, 0.0), (-cl * co, -cl * so, -sl))


@njit(cache=True, inline='always')
def gravitation(x, y, z, earth):
    """Gravitational acceleration in ECEF axes with the J2 zonal term (NASA/TM-2015-218675,
    the NESC check cases' model): g = -GM r / |r|^3 [1 + 1.5 J2 (a/|r|)^2 (1 - 5 z^2/|r|^2)]
    for x, y and (3 - 5 z^2/|r|^2) for z."""
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = earth[GM] / (r2 * r)
    j = 1.5 * earth[J2] * earth[A] * earth[A] / r2
    zz = 5.0 * z * z / r2
    equatorial = -k * (1.0 + j * (1.0 - zz))
    return equatorial * x, equatorial * y, -k * (1.0 + j * (3.0 - zz)) * z
