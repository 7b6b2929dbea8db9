"""bench push-grasp's human output: the summary laid out as thesis Table 2.1."""

from drake_push.bench.push_grasp import THESIS, summarise, table_2_1


def _rows():
    rows = []
    for clutter, planned in (("none", (1, 2)), ("high", (0, 1))):
        for sigma in (1, 3):
            for planner, n in zip(("tsr", "pg"), planned, strict=True):
                for k in range(2):
                    rows.append({"clutter": clutter, "sigma": sigma, "planner": planner, "planned": k < n,
                                 "plan_s": 0.5 + k, "plan_cpu_s": 0.4, "executed_success_rate": 1.0})
    return rows


def test_grid_has_clutter_rows_and_sigma_columns_beside_the_thesis():
    text = table_2_1(summarise(_rows(), scenes=2))
    lines = text.splitlines()
    head = lines[1]
    assert "sigma1" in head and "sigma3" in head and "sigma2" not in head
    assert head.index("sigma1") < head.index("sigma3")
    by_row = {tuple(line.split()[:2]): line for line in lines[2:]}
    assert set(by_row) == {("none", "TSR"), ("none", "push-grasp"), ("high", "TSR"), ("high", "push-grasp")}
    # ours (planned/scenes), the thesis' count, our mean seconds, the thesis' mean seconds
    none_pg = by_row[("none", "push-grasp")]
    assert f"2/2 ({THESIS[('none', 1)][1]}/10), 1.00 ({THESIS[('none', 1)][3]:.2f})" in none_pg
    high_tsr = by_row[("high", "TSR")]
    assert f"0/2 ({THESIS[('high', 3)][0]}/10)" in high_tsr
    assert "medium" not in text
