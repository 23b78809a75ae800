"""Aerodynamic database on (alpha, Mach) grids: thesis (A-46), table A-2.

A database directory holds one CSV file per coefficient, named `<coefficient>.csv` after the
fields of `AeroCoefficients`; '#' lines are metadata, the first other line is the header
`alpha_deg,M<mach>,...`, then one row per angle of attack [deg]. All files of a database share the
same breakpoints. Values are interpolated linearly in alpha and Mach and clamped at the grid edges
(no extrapolation); `clamp_counts` counts the evaluations that were clamped. A single Mach column
makes the database Mach-independent.

A directory may also hold `database.yaml` (the generic-vehicle form, e.g. the NESC sphere and
brick): `constant: {name: value, ...}` gives coefficients constant in alpha and Mach (the other
coefficients are CSV files; every one of the 24 must be given exactly once) and
`rate_reference: {lateral: b/2V | b/V, longitudinal: c/2V | c/V}` the non-dimensional rates its
damping derivatives refer to (converted on load to the internal b/2V, c/2V; default b/2V, c/2V).
A database of constants only is Mach-independent on alpha breakpoints -180..180 deg.

Names (all per rad; rate derivatives per rad of the non-dimensional rates b P/2V, cbar Q/2V,
b R/2V, cbar alphadot/2V; delta_a in the thesis convention (5.4-1), delta_a = (eR - eL)/2):
static CL, CD, Cm; elevator CL_de, CD_de (of |delta_e|, A-47-b), Cm_de; pitch rate CL_q, Cm_q,
Cm_alphadot; side force Cy_beta, Cy_da, Cy_dr, Cy_p, Cy_r; roll Cl_*; yaw Cn_* (same suffixes).
"""
import dataclasses
import pathlib

import numpy as np
import yaml
from numba import njit
from numpy.polynomial import polynomial as npoly

DATA_DIR = pathlib.Path(__file__).resolve().parent / "data"
DEFAULT_DIRECTORY = DATA_DIR / "aero" / "wires015"
CHAPTER4_FILE = DATA_DIR / "chapter4.yaml"


@dataclasses.dataclass(frozen=True, slots=True)
class AeroCoefficients:
    """Every coefficient and derivative of table A-2 at one (alpha, Mach), per rad."""
    CL: float
    CD: float
    Cm: float
    CL_de: float
    CD_de: float
    Cm_de: float
    CL_q: float
    Cm_q: float
    Cm_alphadot: float
    Cy_beta: float
    Cy_da: float
    Cy_dr: float
    Cy_p: float
    Cy_r: float
    Cl_beta: float
    Cl_da: float
    Cl_dr: float
    Cl_p: float
    Cl_r: float
    Cn_beta: float
    Cn_da: float
    Cn_dr: float
    Cn_p: float
    Cn_r: float


COEFFICIENT_NAMES = tuple(field.name for field in dataclasses.fields(AeroCoefficients))
_CL, _CD = COEFFICIENT_NAMES.index("CL"), COEFFICIENT_NAMES.index("CD")
_TRIM_ROWS = [COEFFICIENT_NAMES.index(name) for name in ("CL", "CD", "Cm", "CL_de", "CD_de", "Cm_de")]


MANIFEST = "database.yaml"
FORCE_AXES = ("stability", "wind")    # lift/drag in stability axes + body side force (A-45) | wind axes
RATE_REFERENCES = {"lateral": {"b/2V": 1.0, "b/V": 2.0}, "longitudinal": {"c/2V": 1.0, "c/V": 2.0}}
RATE_DERIVATIVES = {"lateral": ("Cy_p", "Cy_r", "Cl_p", "Cl_r", "Cn_p", "Cn_r"),
                    "longitudinal": ("CL_q", "Cm_q", "Cm_alphadot")}
CLAMP_KEYS = ("alpha_low", "alpha_high", "mach_low", "mach_high")   # order of the kernels' counts


@njit(cache=True, inline='always')
def _cell(grid, x, clamps, low):
    """(cell index, fraction, 1 if clamped else 0) of x on the breakpoints `grid`; clamps[low]
    (below) or clamps[low + 1] (above) counts a clamp."""
    last = grid.shape[0] - 1
    if x <= grid[0]:
        if x < grid[0]:
            clamps[low] += 1
            return 0, 0.0, 1
        return 0, 0.0, 0
    if x >= grid[last]:
        if x > grid[last]:
            clamps[low + 1] += 1
            return last - 1, 1.0, 1
        return last - 1, 1.0, 0
    i = np.searchsorted(grid, x, side="right") - 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i]), 0


@njit(cache=True, inline='always')
def interpolate_coefficients(alpha_grid, mach_grid, by_cell, alpha, mach, out, clamps):
    """All coefficients at (alpha [rad], Mach) into out (COEFFICIENT_NAMES order): linear in
    alpha and Mach, clamped at the edges; clamps[4] (CLAMP_KEYS order) counts the clamps, the
    number of this call's clamps is returned. by_cell[alpha, mach, coefficient]; the compiled
    single source of the table look-up."""
    i, fa, clamped = _cell(alpha_grid, alpha, clamps, 0)
    if mach_grid.shape[0] == 1:
        for k in range(out.shape[0]):
            row0, row1 = by_cell[i, 0, k], by_cell[i + 1, 0, k]
            out[k] = row0 + fa * (row1 - row0)
        return clamped
    j, fm, mach_clamped = _cell(mach_grid, mach, clamps, 2)
    for k in range(out.shape[0]):
        row0 = by_cell[i, j, k] + fm * (by_cell[i, j + 1, k] - by_cell[i, j, k])
        row1 = by_cell[i + 1, j, k] + fm * (by_cell[i + 1, j + 1, k] - by_cell[i + 1, j, k])
        out[k] = row0 + fa * (row1 - row0)
    return clamped + mach_clamped


def _read_table(path):
    """(alpha_deg, mach, values[alpha, mach]) of one CSV file."""
    lines = [line.strip() for line in path.read_text().splitlines()]
    lines = [line for line in lines if line and not line.startswith("#")]
    header = lines[0].split(",")
    if header[0] != "alpha_deg" or not all(h.startswith("M") for h in header[1:]):
        raise ValueError(f"{path}: header must be 'alpha_deg,M<mach>,...'")
    mach = np.array([float(h[1:]) for h in header[1:]])
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    if rows.ndim != 2 or rows.shape[1] != len(mach) + 1:
        raise ValueError(f"{path}: every row needs alpha_deg and {len(mach)} values")
    if not np.all(np.isfinite(rows)):
        raise ValueError(f"{path}: non-finite value")
    return rows[:, 0], mach, rows[:, 1:]


def _read_manifest(directory):
    """({coefficient: constant}, {coefficient: factor to the b/2V, c/2V convention}, wind force
    axes) of a database directory's database.yaml (none: no constants, factors 1, A-45 axes)."""
    path = directory / MANIFEST
    if not path.is_file():
        return {}, {}, False
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict) or set(data) - {"constant", "rate_reference", "force_axes"}:
        raise ValueError(f"{path}: a mapping of 'constant', 'rate_reference' and 'force_axes' only")
    axes = data.get("force_axes", "stability")
    if axes not in FORCE_AXES:
        raise ValueError(f"{path}: force_axes: {axes!r} not one of {list(FORCE_AXES)}")
    constants = data.get("constant") or {}
    if not isinstance(constants, dict):
        raise ValueError(f"{path}: constant must map coefficient names to numbers")
    for name, value in constants.items():
        if name not in COEFFICIENT_NAMES:
            raise ValueError(f"{path}: constant.{name}: unknown coefficient")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise ValueError(f"{path}: constant.{name}: {value!r} is not a finite number")
    reference = data.get("rate_reference") or {}
    factors = {}
    for axis, value in reference.items():
        if axis not in RATE_REFERENCES or value not in RATE_REFERENCES[axis]:
            raise ValueError(f"{path}: rate_reference.{axis}: {value!r} not one of "
                             f"{[f'{a}: {v}' for a in RATE_REFERENCES for v in RATE_REFERENCES[a]]}")
        factors.update({name: RATE_REFERENCES[axis][value] for name in RATE_DERIVATIVES[axis]})
    return {name: float(value) for name, value in constants.items()}, factors, axes == "wind"


def _check_grid(name, grid, minimum):
    if grid.ndim != 1 or grid.size < minimum or np.any(np.diff(grid) <= 0):
        raise ValueError(f"{name} breakpoints must be >= {minimum} strictly increasing values")


class AeroDatabase:
    """Interpolating coefficient tables; build with `load` or `chapter4`."""

    def __init__(self, alpha_rad, mach, values, name="custom", wind_axes=False):
        """values[coefficient, alpha, mach] in the order of COEFFICIENT_NAMES; wind_axes: drag,
        side force and lift along the wind axes (else A-45, wires_plant.aerodynamics)."""
        self.alpha_rad = np.ascontiguousarray(alpha_rad, dtype=float)
        self.mach = np.ascontiguousarray(mach, dtype=float)
        _check_grid("alpha", self.alpha_rad, 2)
        _check_grid("mach", self.mach, 1)
        self.values = np.asarray(values, dtype=float)
        expected = (len(COEFFICIENT_NAMES), self.alpha_rad.size, self.mach.size)
        if self.values.shape != expected:
            raise ValueError(f"values must have shape {expected}, got {self.values.shape}")
        self.name = name
        self.wind_axes = bool(wind_axes)
        self.clamp_counts = {"alpha_low": 0, "alpha_high": 0, "mach_low": 0, "mach_high": 0}
        # scalar fast path (compiled): values as [alpha, mach, coefficient] rows
        self._by_cell = np.ascontiguousarray(np.moveaxis(self.values, 0, -1))
        self._clamps = np.zeros(len(CLAMP_KEYS), dtype=np.int64)
        self._lift_drag = self.values[[_CL, _CD]]
        self._trim = self.values[_TRIM_ROWS]

    @classmethod
    def load(cls, directory=None):
        """Database from a directory of CSV files and/or a database.yaml of constants (None:
        the shipped WIRES#015 database)."""
        directory = pathlib.Path(directory) if directory is not None else DEFAULT_DIRECTORY
        if not directory.is_dir():
            raise ValueError(f"aero database {directory}: not a directory")
        constants, factors, wind_axes = _read_manifest(directory)
        tables = {}
        alpha_deg = mach = first = None
        for name in COEFFICIENT_NAMES:
            path = directory / f"{name}.csv"
            if name in constants:
                if path.is_file():
                    raise ValueError(f"aero database {directory}: {name} is both a constant of "
                                     f"{MANIFEST} and {name}.csv")
                continue
            if not path.is_file():
                raise ValueError(f"aero database {directory}: missing {name}.csv")
            a, m, v = _read_table(path)
            if alpha_deg is None:
                alpha_deg, mach, first = a, m, name
            elif not (np.array_equal(a, alpha_deg) and np.array_equal(m, mach)):
                raise ValueError(f"{path}: breakpoints differ from {first}.csv")
            tables[name] = v
        if alpha_deg is None:                               # constants only
            alpha_deg, mach = np.array([-180.0, 180.0]), np.array([0.0])
        shape = (alpha_deg.size, mach.size)
        values = np.array([tables[name] if name in tables else np.full(shape, constants[name])
                           for name in COEFFICIENT_NAMES])
        for i, name in enumerate(COEFFICIENT_NAMES):
            values[i] *= factors.get(name, 1.0)
        return cls(np.radians(alpha_deg), mach, values, name=directory.name, wind_axes=wind_axes)

    @classmethod
    def chapter4(cls, path=None):
        """Mach-independent thesis table 4.4-4 fit (chapter-4 analysis), sampled finely in alpha.

        Only the longitudinal coefficients of table 4.4-4 are non-zero: CL_de, CD_de, CL_q and
        all lateral-directional derivatives are zero (the chapter-4 model has none).
        """
        config = yaml.safe_load(pathlib.Path(path or CHAPTER4_FILE).read_text())["aerodynamics"]
        low, high = config["table_alpha_range_deg"]
        step = config["table_alpha_step_deg"]
        alpha_deg = np.linspace(low, high, int(round((high - low) / step)) + 1)
        values = np.zeros((len(COEFFICIENT_NAMES), alpha_deg.size, 1))
        columns = {
            "CL": npoly.polyval(alpha_deg, config["CL_poly_deg"]),
            "CD": npoly.polyval(alpha_deg, config["CD_poly_deg"]),
            "Cm": npoly.polyval(alpha_deg, config["Cm0_poly_deg"]),
            "Cm_de": config["Cm_delta_e_per_deg"] * np.degrees(1.0),
            "Cm_q": config["Cm_q"],
            "Cm_alphadot": config["Cm_alpha_dot"],
        }
        for name, column in columns.items():
            values[COEFFICIENT_NAMES.index(name), :, 0] = column
        return cls(np.radians(alpha_deg), [0.7], values, name="chapter4")

    def dispersed(self, scales: dict, offsets: dict) -> "AeroDatabase":
        """The database with coefficient k = scales[k] * k + offsets[k] (names of
        COEFFICIENT_NAMES; missing names stay as they are): the truth a plant flies when it
        differs from the flight software's model (scenario section `truth.aero`)."""
        unknown = sorted((set(scales) | set(offsets)) - set(COEFFICIENT_NAMES))
        if unknown:
            raise ValueError(f"unknown aero coefficients {unknown}")
        values, changed = self.values.copy(), False
        for k, name in enumerate(COEFFICIENT_NAMES):
            scale, offset = float(scales.get(name, 1.0)), float(offsets.get(name, 0.0))
            if scale != 1.0 or offset != 0.0:
                values[k] = scale * values[k] + offset
                changed = True
        if not changed:
            return self
        return AeroDatabase(self.alpha_rad, self.mach, values, name=f"{self.name} (dispersed)",
                            wind_axes=self.wind_axes)

    def _weights(self, grid, x, low_key, high_key):
        """Cell index and fraction of x on grid, clamped; counts clamps."""
        if grid.size == 1:
            return np.zeros(np.shape(x), dtype=int), np.zeros(np.shape(x))
        below, above = x < grid[0], x > grid[-1]
        n_below, n_above = int(np.count_nonzero(below)), int(np.count_nonzero(above))
        if n_below or n_above:
            self.clamp_counts[low_key] += n_below
            self.clamp_counts[high_key] += n_above
            x = np.clip(x, grid[0], grid[-1])
        index = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
        fraction = (x - grid[index]) / (grid[index + 1] - grid[index])
        return index, fraction

    def _check_inputs(self, alpha_rad, mach):
        alpha = np.asarray(alpha_rad, dtype=float)
        mach = np.asarray(mach, dtype=float)
        if not np.all(np.isfinite(alpha)):
            raise ValueError("alpha_rad must be finite")
        if not (np.all(np.isfinite(mach)) and np.all(mach >= 0.0)):
            raise ValueError("mach must be finite and >= 0")
        return alpha, mach

    def coefficients(self, alpha_rad, mach):
        """AeroCoefficients at a scalar (alpha [rad], Mach)."""
        alpha, mach = self._check_inputs(alpha_rad, mach)
        if alpha.ndim or mach.ndim:
            raise ValueError("coefficients takes scalar alpha_rad and mach (use lift_drag for arrays)")
        return AeroCoefficients(*self.coefficient_vector(float(alpha), float(mach)).tolist())

    @property
    def kernel_tables(self):
        """(alpha breakpoints [rad], Mach breakpoints, values[alpha, mach, coefficient]) for the
        compiled models (interpolate_coefficients)."""
        return self.alpha_rad, self.mach, self._by_cell

    def add_clamps(self, clamps):
        """Add a compiled model's clamp counts (CLAMP_KEYS order) to clamp_counts and zero them."""
        for key, count in zip(CLAMP_KEYS, clamps.tolist()):
            self.clamp_counts[key] += count
        clamps[:] = 0

    def coefficient_vector(self, alpha_rad, mach):
        """All coefficients at a float (alpha [rad], Mach) as an array in COEFFICIENT_NAMES order.

        Fast path for the integrators (inputs are not validated)."""
        out = np.empty(len(COEFFICIENT_NAMES))
        clamps = self._clamps
        if interpolate_coefficients(self.alpha_rad, self.mach, self._by_cell, float(alpha_rad),
                                    float(mach), out, clamps):
            self.add_clamps(clamps)
        return out

    def _interpolate(self, table, alpha_rad, mach):
        """Rows of `table[row, alpha, mach]` at broadcastable alpha [rad] and Mach arrays."""
        alpha, mach = self._check_inputs(alpha_rad, mach)
        alpha, mach = np.broadcast_arrays(alpha, mach)
        i, fa = self._weights(self.alpha_rad, alpha, "alpha_low", "alpha_high")
        j, fm = self._weights(self.mach, mach, "mach_low", "mach_high")
        if self.mach.size == 1:
            return (1.0 - fa) * table[:, i, 0] + fa * table[:, i + 1, 0]
        return ((1.0 - fa) * ((1.0 - fm) * table[:, i, j] + fm * table[:, i, j + 1])
                + fa * ((1.0 - fm) * table[:, i + 1, j] + fm * table[:, i + 1, j + 1]))

    def lift_drag(self, alpha_rad, mach):
        """(CL, CD) static coefficients, vectorised over broadcastable alpha [rad] and Mach arrays."""
        result = self._interpolate(self._lift_drag, alpha_rad, mach)
        if result.ndim == 1:
            return float(result[0]), float(result[1])
        return result[0], result[1]

    def trimmed_lift_drag(self, alpha_rad, mach):
        """(CL, CD) in steady flight with the elevator that zeroes the pitching moment.

        delta_e = -Cm / Cm_de (Q = alpha_dot = 0, (A-47-e)); CL + CL_de delta_e (A-47-a) and
        CD + CD_de |delta_e| (A-47-b, A-48). The point-mass guidance model flies this polar: the
        elevon's lift and drag at trim change the glide ratio by tens of percent at high alpha.
        """
        cl, cd, cm, cl_de, cd_de, cm_de = self._interpolate(self._trim, alpha_rad, mach)
        delta_e = -cm / cm_de
        cl, cd = cl + cl_de * delta_e, cd + cd_de * np.abs(delta_e)
        if np.ndim(cl) == 0:
            return float(cl), float(cd)
        return cl, cd
