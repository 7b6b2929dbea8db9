"""The mpf benchmark on a tiny configuration and its CLI errors."""

import pytest

from drake_push.bench.mpf import BenchConfig, run_benchmark
from drake_push.cli import main


def test_benchmark_json_shape(tmp_path):
    from drake_push.bench.mpf import plot

    cfg = BenchConfig(runs=2, particles=30, patches=(2, 4), rates=(10.0, 25.0), default_patches=4,
                      distance=0.01)
    out = run_benchmark(cfg)
    plot(out, tmp_path / "fig" / "mpf.png")
    assert (tmp_path / "fig" / "mpf.png").stat().st_size > 10_000
    assert set(out) >= {"rmse_vs_time", "rmse_vs_resolution", "rmse_vs_rate", "max_update_hz", "goals"}
    assert [r["patches"] for r in out["rmse_vs_resolution"]] == [2, 4]
    assert [r["hz"] for r in out["rmse_vs_rate"]] == [10.0, 25.0]
    for row in out["rmse_vs_resolution"] + out["rmse_vs_rate"]:
        assert row["runs"] == 2
        assert 0 < row["pf_rmse"] < 0.1 and 0 < row["mpf_rmse"] < 0.1
    t = out["rmse_vs_time"]
    assert len(t["t"]) == len(t["pf_rmse"]) == len(t["mpf_ci95"]) == round(0.01 / 0.05 * 25) + 1
    assert out["max_update_hz"]["pf"] > 0 and out["max_update_hz"]["mpf"] > 0


@pytest.mark.parametrize("argv", [["bench", "mpf", "--runs", "1"], ["bench", "mpf", "--particles", "3"],
                                  ["bench", "mpf", "--contact-distance", "0"],
                                  ["bench", "mpf", "--sensor-error", "0.7"]])
def test_bad_options_are_input_errors(argv, capsys):
    assert main(argv) == 2
    assert "drake-push: error:" in capsys.readouterr().err


def test_pf_growth_is_paired_over_runs():
    from drake_push.bench.mpf import _pf_growth

    cfg = BenchConfig(runs=3, patches=(2, 4, 8), default_patches=4)
    rmse = {2: [0.010, 0.012, 0.011], 4: [0.005, 0.006, 0.004], 8: [0.010, 0.011, 0.009]}
    rows = [{"patches": k, "hz": cfg.default_rate, "run": i, "pf_rmse": v}
            for k, vs in rmse.items() for i, v in enumerate(vs)]
    g = _pf_growth(rows, cfg)
    assert g["from_patches"] == 4 and g["finest_patches"] == 8 and g["pf_best_patches"] == 4
    assert g["pf_growth"] == pytest.approx(0.005)
    assert g["pf_growth_ci95"] == pytest.approx(0.0, abs=1e-12)  # the same +5 mm in every run
