"""Vehicle mass, inertia and reference geometry (thesis tables 4.4-2, 5.4-2), validated on load."""
import dataclasses
import math
import pathlib

import numpy as np
import yaml
from numba import njit

DATA_DIR = pathlib.Path(__file__).resolve().parent / "data"
DEFAULT_FILE = DATA_DIR / "vehicle_wires015.yaml"
CHAPTER4_FILE = DATA_DIR / "chapter4.yaml"

# indices of VehicleParameters.kernel_geometry, the compiled models' vehicle array
AREA, SPAN, CHORD, MASS, CG_DX, CG_DZ = range(6)


@njit(cache=True, inline='always')
def angular_acceleration_kernel(inertia, inverse, p, q, r, moment_l, moment_m, moment_n):
    """omega_dot = I^-1 (G - omega x I omega), (A-39-b) / (A-75-a), full inertia tensor."""
    hx = inertia[0, 0] * p + inertia[0, 1] * q + inertia[0, 2] * r
    hy = inertia[1, 0] * p + inertia[1, 1] * q + inertia[1, 2] * r
    hz = inertia[2, 0] * p + inertia[2, 1] * q + inertia[2, 2] * r
    gx = moment_l - (q * hz - r * hy)
    gy = moment_m - (r * hx - p * hz)
    gz = moment_n - (p * hy - q * hx)
    return (inverse[0, 0] * gx + inverse[0, 1] * gy + inverse[0, 2] * gz,
            inverse[1, 0] * gx + inverse[1, 1] * gy + inverse[1, 2] * gz,
            inverse[2, 0] * gx + inverse[2, 1] * gy + inverse[2, 2] * gz)


def _positive(name, value):
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


@dataclasses.dataclass(frozen=True)
class VehicleParameters:
    """SI units, body axes about the flight CG.

    cg_offset_m = (dx, dz) of (A-49): position of the database moment-reference point relative to
    the flight CG in body axes (dx > 0: reference ahead of the CG; lift then pitches nose up).
    """
    mass_kg: float
    inertia_kgm2: np.ndarray          # 3x3, [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]
    wing_area_m2: float
    span_m: float
    mean_chord_m: float
    body_length_m: float
    cg_offset_m: tuple = (0.0, 0.0)

    def __post_init__(self):
        for name in ("mass_kg", "wing_area_m2", "span_m", "mean_chord_m", "body_length_m"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        inertia = np.array(self.inertia_kgm2, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError("inertia_kgm2 must be a finite 3x3 matrix")
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * np.abs(inertia).max()):
            raise ValueError("inertia_kgm2 must be symmetric")
        eigen = np.linalg.eigvalsh(inertia)
        if eigen[0] <= 0.0:   # (no triangle-inequality check: chapter 4's Iyy = 1138 violates it)
            raise ValueError("inertia_kgm2 must be positive definite")
        inertia.setflags(write=False)
        object.__setattr__(self, "inertia_kgm2", inertia)
        # arrays of the compiled models (not dataclass fields)
        inverse = np.linalg.inv(inertia)
        inverse.setflags(write=False)
        object.__setattr__(self, "inertia_inverse", inverse)
        offset = tuple(float(v) for v in self.cg_offset_m)
        if len(offset) != 2 or not all(math.isfinite(v) for v in offset):
            raise ValueError("cg_offset_m must be two finite numbers (dx, dz) [m]")
        if max(abs(v) for v in offset) > self.body_length_m:
            raise ValueError("cg_offset_m must be within +-body_length_m")
        object.__setattr__(self, "cg_offset_m", offset)
        geometry = np.array([self.wing_area_m2, self.span_m, self.mean_chord_m, self.mass_kg,
                             *offset])                       # AREA, SPAN, CHORD, MASS, CG_DX, CG_DZ
        geometry.setflags(write=False)
        object.__setattr__(self, "kernel_geometry", geometry)

    def angular_acceleration(self, rates, moment):
        """omega_dot = I^-1 (G - omega x I omega), (A-39-b) / (A-75-a), full inertia tensor."""
        return angular_acceleration_kernel(self.inertia_kgm2, self.inertia_inverse,
                                           *(float(v) for v in rates), *(float(v) for v in moment))

    def dispersed(self, mass_scale=1.0, inertia_scale=(1.0, 1.0, 1.0), ixz_offset_kgm2=0.0,
                  cg_offset_m=(0.0, 0.0)) -> "VehicleParameters":
        """The vehicle with its mass and principal moments scaled, Ixz and the CG offset (A-49)
        shifted: the truth a plant flies when it differs from the flight software's model
        (scenario section `truth`). Neutral arguments return the same values bit for bit."""
        inertia = np.array(self.inertia_kgm2)
        for i, scale in enumerate(inertia_scale):
            inertia[i, i] *= float(scale)
        inertia[0, 2] -= float(ixz_offset_kgm2)                     # I = [[Ixx, 0, -Ixz], ...]
        inertia[2, 0] -= float(ixz_offset_kgm2)
        offset = tuple(base + float(shift) for base, shift in zip(self.cg_offset_m, cg_offset_m))
        return dataclasses.replace(self, mass_kg=self.mass_kg * float(mass_scale),
                                   inertia_kgm2=inertia, cg_offset_m=offset)

    @classmethod
    def load(cls, path=None):
        """Parameters from a YAML file (None: data/vehicle_wires015.yaml): mass_kg,
        inertia_kgm2 {ixx, iyy, izz, optional products ixy, ixz, iyz = integral of x y dm ...},
        wing_area_m2, span_m, mean_chord_m (the references of the coefficients), body_length_m,
        optional cg_offset_m."""
        data = yaml.safe_load(pathlib.Path(path or DEFAULT_FILE).read_text())
        if not isinstance(data, dict):
            raise ValueError("vehicle file must hold a mapping")
        try:
            moments = data["inertia_kgm2"]
            ixx, iyy, izz = (float(moments[k]) for k in ("ixx", "iyy", "izz"))
            ixy, ixz, iyz = (float(moments.get(k, 0.0)) for k in ("ixy", "ixz", "iyz"))
            inertia = [[ixx, -ixy, -ixz], [-ixy, iyy, -iyz], [-ixz, -iyz, izz]]
            return cls(
                mass_kg=data["mass_kg"], inertia_kgm2=inertia, wing_area_m2=data["wing_area_m2"],
                span_m=data["span_m"], mean_chord_m=data["mean_chord_m"],
                body_length_m=data["body_length_m"], cg_offset_m=data.get("cg_offset_m", (0.0, 0.0)))
        except KeyError as error:
            raise ValueError(f"vehicle file lacks field {error.args[0]}") from None
        except (TypeError, AttributeError) as error:
            raise ValueError(f"vehicle file malformed: {error}") from None

    @classmethod
    def chapter4(cls, path=None):
        """Chapter-4 vehicle: mass, S, cbar, l_b and Iyy = 1138 of table 4.4-2 (`data/chapter4.yaml`);
        Ixx, Izz, b (unused by the longitudinal analysis) from the WIRES#015 file."""
        base = cls.load()
        data = yaml.safe_load(pathlib.Path(path or CHAPTER4_FILE).read_text())["vehicle"]
        inertia = np.array(base.inertia_kgm2)
        inertia[1, 1] = _positive("inertia_yy_kgm2", data["inertia_yy_kgm2"])
        return cls(mass_kg=data["mass_kg"], inertia_kgm2=inertia, wing_area_m2=data["wing_area_m2"],
                   span_m=base.span_m, mean_chord_m=data["mean_chord_m"],
                   body_length_m=data["body_length_m"], cg_offset_m=(0.0, 0.0))
