"""Tables render with every paper row and place our numbers beside the paper's."""

import math

import numpy as np
import pytest

from ultra_lite.experiments.tables import METRICS, paper_rows, plot_table2_costs, render_table, table2_costs


def _res(method, seed, v):
    return {"method": method, "seed": seed, "metrics": {"success_all": v, "spl_all": v / 2, "success_l5": v / 3, "spl_l5": v / 4}}


@pytest.mark.parametrize("table", ["table1", "table2"])
def test_every_paper_row_is_rendered(table):
    md, csv_text = render_table(table, [_res("ULTRA", 0, 30.0), _res("ULTRA", 1, 34.0)])
    for method in paper_rows(table):
        assert f"| {method} |" in md
        assert csv_text.count(f"{method},") >= 1
    assert md.count("not run") == 4 * (len(paper_rows(table)) - 1)


def test_ultra_row_has_mean_ci_and_paper_number():
    md, csv_text = render_table("table1", [_res("ULTRA", 0, 30.0), _res("ULTRA", 1, 34.0)])
    line = next(line for line in md.splitlines() if line.startswith("| ULTRA |"))
    # mean 32, sd 2.828, n 2 -> half width 12.706 * 2.828 / 1.414 = 25.41
    assert "32.00 ± 25.41 | 27.74" in line
    assert "ULTRA,2,32.0000,25.4120,27.74" in csv_text


def test_unknown_table_is_an_error():
    with pytest.raises(ValueError, match="table='table3'"):
        render_table("table3", [])


# Table 2's costs: paired seeds, so the figure follows the results it is given.


def _results(costs: dict) -> list[dict]:
    """ULTRA at 10 on every metric, each row below it by ``costs[row] + noise`` at three seeds."""
    out = []
    for seed, noise in enumerate((-0.5, 0.0, 0.5)):
        out.append({"method": "ULTRA", "seed": seed, "metrics": dict.fromkeys(METRICS, 10.0)})
        for row, c in costs.items():
            out.append({"method": row, "seed": seed, "metrics": dict.fromkeys(METRICS, 10.0 - c - noise)})
    return out


def test_table2_costs_are_paired_differences_with_intervals():
    costs = table2_costs(_results({"ULTRA - meta-RL update": 2.0}) + [
        {"method": "ULTRA - meta-RL update", "seed": 7, "metrics": dict.fromkeys(METRICS, 0.0)}])  # unpaired: ignored
    m, h, n = costs["ULTRA - meta-RL update"]["spl_all"]
    assert n == 3 and m == pytest.approx(2.0) and h == pytest.approx(4.303 * 0.5 / math.sqrt(3), rel=1e-3)
    assert set(costs) == {"ULTRA - meta-RL update"}


def test_the_table2_figure_redraws_from_the_results_it_reads():
    rows = [n for n in paper_rows("table2") if n != "ULTRA"]
    fig = plot_table2_costs(results=_results(dict.fromkeys(rows, 3.0)))
    ours = [p for p in fig.axes[0].patches if p.get_gid() == "our_cost"]
    assert len(ours) == len(rows) and all(p.get_width() == pytest.approx(3.0) for p in ours)
    empty = plot_table2_costs(results=[])
    assert all(np.isnan(p.get_width()) for p in empty.axes[0].patches if p.get_gid() == "our_cost")
    assert "no committed results" in empty._suptitle.get_text()
