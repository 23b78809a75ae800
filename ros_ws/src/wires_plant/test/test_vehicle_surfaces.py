"""Vehicle parameter file validation and elevon mixing (5.4-1)."""
import numpy as np
import pytest
import yaml

from wires_plant.surfaces import mix, unmix
from wires_plant.vehicle import DEFAULT_FILE, VehicleParameters


def test_default_vehicle_matches_design_section_9():
    v = VehicleParameters.load()
    assert (v.mass_kg, v.wing_area_m2, v.span_m, v.mean_chord_m, v.body_length_m) == (672.0, 2.68, 2.88, 1.072, 4.0)
    np.testing.assert_array_equal(np.diag(v.inertia_kgm2), [109.62, 3247.54, 3247.54])
    assert v.cg_offset_m == (0.0, 0.0)


@pytest.mark.parametrize("field, value", [
    ("mass_kg", -1.0), ("wing_area_m2", 0.0), ("span_m", float("nan")), ("mean_chord_m", "x"),
    ("body_length_m", -4.0), ("cg_offset_m", [0.0]), ("cg_offset_m", [10.0, 0.0])])
def test_bad_field_names_the_field(tmp_path, field, value):
    data = yaml.safe_load(DEFAULT_FILE.read_text())
    data[field] = value
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match=field if field != "mean_chord_m" else "mean_chord_m|could not convert"):
        VehicleParameters.load(path)


def test_bad_inertia_and_missing_field(tmp_path):
    data = yaml.safe_load(DEFAULT_FILE.read_text())
    data["inertia_kgm2"]["ixz"] = 5000.0      # not positive definite with Ixx = 109.62
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="inertia_kgm2"):
        VehicleParameters.load(path)
    del data["span_m"]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError, match="span_m"):
        VehicleParameters.load(path)


def test_mix_unmix_round_trip_and_sign():
    eL, eR, rudder = mix(0.1, -0.2, 0.05)
    assert (eL, eR, rudder) == pytest.approx((-0.3, -0.1, 0.05))    # eL = de - da, eR = de + da
    assert unmix([eL, eR, rudder]) == pytest.approx((0.1, -0.2, 0.05))
