"""`./scripts/bench fly`: the figures issue 14 names, from runs of the same steps side by side."""
import json

import pytest

from wires_bringup import bench


def test_bench_fly_reports_the_glue_ratio_of_each_layout(capfd):
    assert bench.main(["fly", "--json", "--duration-s", "1.0", "--repeats", "1"]) == 0
    result = json.loads(capfd.readouterr().out)
    assert result["steps"] == 100 and result["repeats"] == 1
    assert result["bare"]["terminated_reason"] == "duration"
    for label in ("in_process", "processes"):
        figures = result[label]
        assert figures["steps"] == figures["floor"]["steps"] == 100
        assert figures["bare_us"] == result["bare"]["step_us"]
        assert figures["floor_us"] == figures["floor"]["step_us"]
        assert figures["glue_ratio_runs"] == [figures["glue_ratio"]]
        assert figures["glue_ratio"] == pytest.approx(
            (figures["graph_us"] - figures["bare_us"]) / figures["floor_us"])
    assert result["in_process"]["pattern"]["deliveries_per_step"] == pytest.approx(7.2)
    assert result["processes"]["pattern"]["deliveries_per_step"] == pytest.approx(14.4005)
