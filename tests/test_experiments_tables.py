"""Tables render with every paper row and place our numbers beside the paper's."""

import pytest

from ultra_lite.experiments.tables import paper_rows, render_table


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
