"""Aerodynamic database: shipped WIRES#015 tables, interpolation, clamping, chapter-4 fit."""
import shutil

import numpy as np
import pytest

from wires_plant.aero_database import COEFFICIENT_NAMES, DEFAULT_DIRECTORY, AeroDatabase

RAD = np.radians(1.0)


def thesis_fit(alpha_deg):
    """Thesis table 4.4-4 (CD corrected per REFERENCE.md B.1)."""
    a = np.asarray(alpha_deg, dtype=float)
    return 0.0537 * a - 0.0293, 0.0008 * a**2 + 0.0002 * a + 0.0747, -0.0097 * a + 0.0419


@pytest.fixture(scope="module")
def db():
    return AeroDatabase.load()


def test_mach07_column_reproduces_thesis_fit(db):
    for alpha_deg in (-4, 0, 2, 4, 6, 8, 10, 12, 15):
        c = db.coefficients(alpha_deg * RAD, 0.7)
        cl, cd, cm = thesis_fit(alpha_deg)
        assert (c.CL, c.CD, c.Cm) == pytest.approx((cl, cd, cm), abs=1e-4)
        assert c.Cm_de == pytest.approx(-0.00876 / RAD, rel=1e-3)
        assert (c.Cm_q, c.Cm_alphadot) == (-6.85, -0.0844)


def test_elevon_sign_convention_is_the_thesis_mixing(db):
    # positive delta_a = (eR - eL)/2 lowers the right elevon: roll left (Cl < 0), AERO.md 3 prints +0.220
    c = db.coefficients(4 * RAD, 0.7)
    assert c.Cl_da == pytest.approx(-0.2199, abs=1e-4)
    assert c.Cn_da == pytest.approx(-0.0092, abs=1e-4)
    assert c.Cl_p < 0 and c.Cn_r < 0 and c.Cn_beta > 0 and c.Cm_de < 0 and c.Cy_dr > 0


def test_bilinear_interpolation_between_breakpoints(db):
    lo = db.coefficient_vector(4 * RAD, 0.8)
    hi = db.coefficient_vector(6 * RAD, 0.9)
    corners = [db.coefficient_vector(a * RAD, m) for a in (4, 6) for m in (0.8, 0.9)]
    mid = db.coefficient_vector(5 * RAD, 0.85)
    np.testing.assert_allclose(mid, np.mean(corners, axis=0), atol=1e-12)
    assert lo.shape == hi.shape == (len(COEFFICIENT_NAMES),)


def test_clamping_counts_and_holds_edge_values(db):
    before = dict(db.clamp_counts)
    edge = db.coefficient_vector(25 * RAD, 2.0)
    np.testing.assert_array_equal(db.coefficient_vector(40 * RAD, 3.0), edge)
    db.coefficients(-10 * RAD, 0.1)
    assert db.clamp_counts["alpha_high"] == before["alpha_high"] + 1
    assert db.clamp_counts["mach_high"] == before["mach_high"] + 1
    assert db.clamp_counts["alpha_low"] == before["alpha_low"] + 1
    assert db.clamp_counts["mach_low"] == before["mach_low"] + 1


def test_lift_drag_vectorised_matches_coefficients(db):
    rng = np.random.default_rng(1)
    alpha = rng.uniform(-6, 28, 50) * RAD
    mach = rng.uniform(0.2, 2.2, 50)
    cl, cd = db.lift_drag(alpha, mach)
    assert cl.shape == cd.shape == (50,)
    for k in range(50):
        c = db.coefficients(alpha[k], mach[k])
        assert (cl[k], cd[k]) == pytest.approx((c.CL, c.CD), abs=1e-12)
    assert isinstance(db.lift_drag(0.1, 0.7)[0], float)


@pytest.mark.parametrize("which", ["wires015", "chapter4"])
def test_compiled_lookup_matches_the_vectorised_interpolation(db, which):
    """coefficient_vector (compiled interpolate_coefficients) = the numpy interpolation of every
    table to 1e-12, inside and beyond the grid (also with a single Mach column); clamps counted."""
    base = db if which == "wires015" else AeroDatabase.chapter4()
    rng = np.random.default_rng(3)
    alpha = rng.uniform(-15, 45, 40) * RAD
    mach = rng.uniform(0.0, 3.5, 40)
    expected = base._interpolate(base.values, alpha, mach)          # [coefficient, point]
    before = dict(base.clamp_counts)
    compiled = np.array([base.coefficient_vector(a, m) for a, m in zip(alpha, mach)]).T
    scale = np.max(np.abs(expected), axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(compiled - expected) / scale) < 1e-12
    low, high = base.alpha_rad[[0, -1]]
    assert base.clamp_counts["alpha_low"] - before["alpha_low"] == np.count_nonzero(alpha < low)
    assert base.clamp_counts["alpha_high"] - before["alpha_high"] == np.count_nonzero(alpha > high)
    if base.mach.size > 1:
        assert (base.clamp_counts["mach_high"] - before["mach_high"]
                == np.count_nonzero(mach > base.mach[-1]))


def test_chapter4_database_is_the_exact_fit_at_every_mach():
    ch4 = AeroDatabase.chapter4()
    for alpha_deg in (0.0, 3.3, 5.0, 12.0, 17.77):
        for mach in (0.3, 0.7, 1.5):
            c = ch4.coefficients(alpha_deg * RAD, mach)
            assert (c.CL, c.CD, c.Cm) == pytest.approx(thesis_fit(alpha_deg), abs=1e-6)
            assert c.CL_de == c.CD_de == c.CL_q == c.Cl_p == 0.0


def test_bad_database_and_inputs(db, tmp_path):
    shutil.copytree(DEFAULT_DIRECTORY, tmp_path / "db")
    (tmp_path / "db" / "Cn_r.csv").unlink()
    with pytest.raises(ValueError, match="Cn_r"):
        AeroDatabase.load(tmp_path / "db")
    shutil.copy(DEFAULT_DIRECTORY / "Cn_r.csv", tmp_path / "db" / "Cn_r.csv")
    text = (tmp_path / "db" / "Cl_p.csv").read_text().replace("\n25,", "\n26,")
    (tmp_path / "db" / "Cl_p.csv").write_text(text)
    with pytest.raises(ValueError, match="breakpoints"):
        AeroDatabase.load(tmp_path / "db")
    with pytest.raises(ValueError, match="mach"):
        db.coefficients(0.1, -0.5)
    with pytest.raises(ValueError, match="alpha_rad"):
        db.lift_drag(np.array([0.1, np.nan]), 0.7)
