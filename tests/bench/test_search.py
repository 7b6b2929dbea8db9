"""``drake-push bench search`` on a handful of coarse scenes: JSON keys and the figure."""

import json

from drake_push.cli import main

ALGORITHM_KEYS = {"expected_time_mean", "expected_time_ci95", "plan_s_mean"}
ROW_KEYS = {"n", "scenes", "algorithms", "greedy_optimal_fraction", "greedy_worst_ratio",
            "cc_optimal_fraction", "largest_component_mean"}


def test_bench_search_json_and_plot(capsys, tmp_path):
    png = tmp_path / "fig.png"
    code = main(["bench", "search", "--json", "--scenes", "2", "--resolution", "0.05",
                 "-o", str(png)])
    out, _ = capsys.readouterr()
    assert code == 0
    result = json.loads(out)
    assert [r["n"] for r in result["per_n"]] == [4, 6, 8, 10, 12]
    for row in result["per_n"]:
        assert set(row) >= ROW_KEYS and row["scenes"] == 2
        assert set(row["algorithms"]) == {"random", "greedy", "astar", "cc"}
        for stats in row["algorithms"].values():
            assert set(stats) >= ALGORITHM_KEYS
        assert row["cc_optimal_fraction"] == 1.0
        assert row["greedy_worst_ratio"] >= 1.0 - 1e-9
        assert 1 <= row["largest_component_mean"] <= row["n"]
    assert result["shelf40"]["objects"] == 40 and result["shelf40"]["cc_plan_s"] < 1.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bench_search_bad_resolution(capsys):
    assert main(["bench", "search", "--resolution", "0"]) == 2
    assert "resolution" in capsys.readouterr().err
