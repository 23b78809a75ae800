"""US76 atmosphere against the check table of shared/aero/AERO.md section 5.1 (to the printed digits)."""
import numpy as np
import pytest

from wires_plant.atmosphere import clamp_altitude, us1976

# Z_km, T_K, p_Pa, rho_kgm3, a_mps as printed in AERO.md 5.1 (strings: the printed digits set the tolerance)
TABLE = """
0,288.15,101325,1.2250,340.3
1,281.65,89876,1.1117,336.4
2,275.15,79501,1.0066,332.5
3,268.66,70121,0.90925,328.6
4,262.17,61660,0.81935,324.6
5,255.68,54048,0.73643,320.5
6,249.19,47218,0.66011,316.5
8,236.22,35652,0.52579,308.1
10,223.25,26500,0.41351,299.5
11,216.77,22700,0.36480,295.2
12,216.65,19399,0.31194,295.1
16,216.65,10353,0.16647,295.1
20,216.65,5529.3,0.088910,295.1
25,221.55,2549.2,0.040084,298.4
30,226.51,1197.0,0.018410,301.7
40,250.35,287.14,0.0039957,317.2
50,270.65,79.779,0.0010269,329.8
60,247.02,21.959,3.0968e-4,315.1
70,219.58,5.2209,8.2829e-5,297.1
80,198.64,1.0525,1.8458e-5,282.5
86,186.95,0.37338,6.9578e-6,274.1
"""
ROWS = [line.split(",") for line in TABLE.split()]


def half_last_digit(printed):
    """Half a unit of the last printed digit (the rounding tolerance of the table)."""
    mantissa, _, exponent = printed.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


@pytest.mark.parametrize("row", ROWS, ids=[r[0] for r in ROWS])
def test_check_table_to_printed_digits(row):
    atm = us1976(float(row[0]) * 1000.0)
    for value, printed in zip(atm, row[1:]):
        assert abs(value - float(printed)) <= half_last_digit(printed) * 1.0001, (row[0], printed, value)


def test_vectorised_matches_scalar_and_types():
    z = np.array([0.0, 5000.0, 33000.0, 86000.0])
    arrays = us1976(z)
    assert all(isinstance(a, np.ndarray) and a.shape == z.shape for a in arrays)
    for i, zi in enumerate(z):
        for scalar in (us1976(float(zi)), us1976(zi)):     # float fast path and numpy-scalar path
            assert all(isinstance(v, float) for v in scalar)
            np.testing.assert_allclose([a[i] for a in arrays], scalar, rtol=1e-13)


def test_continuous_at_layer_bases():
    # geometric altitudes of the geopotential layer bases 11, 20, 32, 47, 51, 71 km
    r0 = 6356766.0
    for h in (11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0):
        z = r0 * h / (r0 - h)
        below, above = us1976(z - 1e-6), us1976(z + 1e-6)
        np.testing.assert_allclose(below, above, rtol=2e-6)  # base pressures are tabulated to 7 digits


@pytest.mark.parametrize("bad", [-5001.0, 86001.0, float("nan")])
def test_out_of_range_raises(bad):
    with pytest.raises(ValueError, match="altitude_m"):
        us1976(bad)


def test_clamp_flags():
    assert clamp_altitude(90000.0) == (86000.0, True)
    assert clamp_altitude(1000.0) == (1000.0, False)
