"""`./scripts/bench fly`: the figures issue 14 names, from runs of the same steps side by side."""
import json

import pytest

from wires_bringup import bench


def _figures(step_us, step_cpu_us=None):
    return {"step_us": step_us, "step_cpu_us": step_cpu_us, "steps": 100}


def test_a_layout_reports_its_median_round_whole():
    """Three rounds (bare, graph, floor): the reported figures are one round's, the round of
    the median glue_ratio, so that its formula holds for them; every round's ratio is listed."""
    rounds = [(_figures(200.0, 200.0), _figures(500.0, 480.0), _figures(100.0, 100.0)),  # 3.0
              (_figures(210.0, 205.0), _figures(400.0, 400.0), _figures(95.0, 95.0)),    # 2.0
              (_figures(190.0, 190.0), _figures(420.0, 410.0), _figures(92.0, 92.0))]    # 2.5
    figures = bench.layout_figures(rounds, {"deliveries_per_step": 7.2})
    assert figures["glue_ratio_runs"] == pytest.approx([3.0, 2.0, 2.5])
    assert figures["round"] == 2 and figures["glue_ratio"] == pytest.approx(2.5)
    assert (figures["graph_us"], figures["bare_us"], figures["floor_us"]) == (420.0, 190.0, 92.0)
    assert figures["floor"] is rounds[2][2] and figures["pattern"] == {"deliveries_per_step": 7.2}
    assert figures["glue_ratio_cpu"] == pytest.approx((410.0 - 190.0) / 92.0)
    # an even count reports the lower middle; without CPU times (processes) no glue_ratio_cpu
    two = bench.layout_figures([(_figures(200.0), _figures(500.0), _figures(100.0)),
                                (_figures(200.0), _figures(400.0), _figures(100.0))], {})
    assert two["round"] == 1 and two["glue_ratio"] == 2.0 and "glue_ratio_cpu" not in two


@pytest.mark.serial                    # node processes
def test_bench_fly_reports_the_glue_ratio_of_each_layout(capfd):
    assert bench.main(["fly", "--json", "--duration-s", "1.0", "--repeats", "1"]) == 0
    result = json.loads(capfd.readouterr().out)
    assert result["steps"] == 100 and result["repeats"] == 1
    assert result["bare"]["terminated_reason"] == "duration"
    for label in ("in_process", "processes"):
        figures = result[label]
        assert figures["terminated_reason"] == figures["floor"]["terminated_reason"] == "duration"
        assert figures["steps"] == figures["floor"]["steps"] == 100
        assert figures["bare_us"] == result["bare"]["step_us"]
        assert figures["floor_us"] == figures["floor"]["step_us"]
        assert figures["glue_ratio_runs"] == [figures["glue_ratio"]] and figures["round"] == 0
        assert figures["glue_ratio"] == pytest.approx(
            (figures["graph_us"] - figures["bare_us"]) / figures["floor_us"])
    assert "glue_ratio_cpu" in result["in_process"] and "glue_ratio_cpu" not in result["processes"]
    assert result["in_process"]["pattern"]["deliveries_per_step"] == pytest.approx(7.2)
    assert result["processes"]["pattern"]["deliveries_per_step"] == pytest.approx(14.4005)
