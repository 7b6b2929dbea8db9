"""``drake-push bench mpf``: the manifold particle filter against the conventional one
(after thesis Fig. 6.7).

The hand pushes a pop-tart box straight ahead for a few centimetres, touching
it from t = 0; the true box has its own limit surface c and friction mu_c,
drawn from the object's ranges, and the filters (500 particles) know only
the ranges. Many runs, each with a fresh true pose, parameters and prior:

(a) RMSE over time, PF vs MPF, at the default resolution and rate;
(b) mean RMSE against the sensor resolution (patches per sensor region);
(c) mean RMSE against the update rate, and the highest update rate each
    filter sustains.

Settings, the same for both filters (:class:`drake_push.estimation.trial.EstimationConfig`):
binary contact sensors that fire when the object is within 0.5 mm of a
patch, perfect by default (no false positives or negatives, the filters'
model knows it: a state explains a reading or has probability zero, the
sharpest contact manifold; ``--sensor-error`` sets both rates); process
noise of 1 mm and 0.02 rad per centimetre of push (the true box follows the
same quasi-static model, so only the unknown c and mu_c, drawn per particle,
and this small unmodelled error separate the two) and no roughening. The
prior at t = 0 is Gaussian with the thesis' sigma3 uncertainty (2 cm, 0.175
rad; ``--prior-level``), about a mean drawn around the truth; particles that
penetrate the hand are dropped.

A run's RMSE is the root mean square, over its updates, of the position
error of the filter's estimate (the weighted mean pose), m; ``*_rmse`` is its
mean over runs, with 95% t-intervals over runs. Both filters track the same
runs, so ``mpf_minus_pf`` (the mean per-run difference) has a paired
interval, tighter than the two separate ones. ``rmse_vs_time`` is the RMSE
over runs at each update. ``*_particle_rms`` is the other figure one could
quote, the particles' RMS position error (Belief.rmse, root mean square over
a run's updates like the RMSE), for comparison: it adds the cloud's spread to
the estimate's error, so a filter whose cloud has collapsed onto a few wrong
particles loses less on it than one whose cloud is as wide as its error.

The sustained rate (``max_update_hz``) is 1 / mean wall time of an update
after t = 0, timed in this process, one filter at a time, after the runs
(with the kernels compiled), so parallel runs do not share the cores it is
timed on; ``max_update_hz_cpu`` is the same from this process' CPU time,
which other work on a shared machine does not inflate, and
``timing_load_average`` the load it was timed under.
"""

from __future__ import annotations

import dataclasses as dc
import math
import os
from pathlib import Path

import numpy as np
from scipy.stats import t

from drake_push.core.uncertainty import sigma_level
from drake_push.estimation.observation import SensorNoise
from drake_push.estimation.trial import EstimationConfig, TrialConfig, build_models, run_trial
from drake_push.runner import run_cases
from drake_push.viz.figures import save_figure

FILTERS = ("pf", "mpf")


@dc.dataclass(frozen=True)
class BenchConfig:
    runs: int = 200
    particles: int = 500
    patches: tuple[int, ...] = (1, 2, 4, 8, 16, 32)
    rates: tuple[float, ...] = (10.0, 25.0, 50.0, 100.0)
    default_patches: int = 8
    default_rate: float = 25.0
    distance: float = 0.04  # m pushed
    speed: float = 0.05  # m/s
    contact_distance: float = 0.0005  # m: sharp sensors
    sensor_error: float = 0.0  # false-positive and false-negative rate per patch and reading
    prior_level: int = 3  # thesis uncertainty level of the belief at t = 0
    seed: int = 0

    @classmethod
    def quick(cls, seed: int = 0) -> BenchConfig:
        return cls(runs=2, particles=100, patches=(2, 8), rates=(10.0, 25.0), distance=0.02, seed=seed)


@dc.dataclass(frozen=True)
class Case:
    patches: int
    rate: float
    run: int
    config: BenchConfig


def _estimation_config(cfg: BenchConfig, patches: int):
    return EstimationConfig(patches=patches, contact_distance=cfg.contact_distance,
                            sensor_noise=SensorNoise(cfg.sensor_error, cfg.sensor_error))


def _trial_config(cfg: BenchConfig, rate: float):
    level = sigma_level(cfg.prior_level)
    return TrialConfig(rate_hz=rate, speed=cfg.speed, distance=cfg.distance, n_particles=cfg.particles,
                       prior_sigma=(level.sigma_xy, level.sigma_xy, level.sigma_theta))


def run_case(case: Case) -> dict:
    """One push trial; per filter the estimate's error series and its RMS, the particles' RMS
    error, update times and starvation."""
    cfg = case.config
    models = build_models(_estimation_config(cfg, case.patches))
    trial = _trial_config(cfg, case.rate)
    seed = cfg.seed * 100003 + case.run
    r = run_trial(models, trial, seed, FILTERS)
    return {"patches": case.patches, "hz": case.rate, "run": case.run, "times": r.times.tolist(),
            **{f"{f}_series": r.error[f].tolist() for f in FILTERS},
            **{f"{f}_rmse": float(np.sqrt(np.mean(r.error[f] ** 2))) for f in FILTERS},
            **{f"{f}_particle_rms": float(np.sqrt(np.mean(r.rmse[f] ** 2))) for f in FILTERS},
            **{f"{f}_update_s": r.update_s[f].tolist() for f in FILTERS},
            **{f"{f}_starved": float(r.starved[f].mean()) for f in FILTERS}}


def _ci95(values: np.ndarray) -> float:
    n = len(values)
    return float(t.ppf(0.975, n - 1) * np.std(values, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")


def _summary(rows: list[dict], key: str, value) -> dict:
    out = {key: value, "runs": len(rows)}
    for f in FILTERS:
        v = np.array([r[f"{f}_rmse"] for r in rows])
        out[f"{f}_rmse"] = float(v.mean())
        out[f"{f}_ci95"] = _ci95(v)
        out[f"{f}_median"] = float(np.median(v))
        out[f"{f}_p90"] = float(np.percentile(v, 90))  # the worst runs: a filter that loses track
        out[f"{f}_particle_rms"] = float(np.mean([r[f"{f}_particle_rms"] for r in rows]))
        out[f"{f}_starved"] = float(np.mean([r[f"{f}_starved"] for r in rows]))
    # Both filters see the same runs (truth, readings), so their difference has a paired interval.
    d = np.array([r["mpf_rmse"] - r["pf_rmse"] for r in rows])
    out["mpf_minus_pf"] = float(d.mean())
    out["mpf_minus_pf_ci95"] = _ci95(d)
    return out


def summarise(results: list[dict], cfg: BenchConfig, timing: dict | None = None) -> dict:
    """The JSON summary; ``timing``: mean seconds per update by filter (default: the runs' own)."""
    base = [r for r in results if r["patches"] == cfg.default_patches and r["hz"] == cfg.default_rate]
    # RMSE over runs at each update; its interval from the t-interval of the mean square.
    sq = {f: np.array([r[f"{f}_series"] for r in base]) ** 2 for f in FILTERS}
    rmse_t = {f: np.sqrt(sq[f].mean(axis=0)) for f in FILTERS}
    vs_time = {"t": base[0]["times"],
               **{f"{f}_rmse": rmse_t[f].tolist() for f in FILTERS},
               **{f"{f}_ci95": [_ci95(c) / (2 * max(m, 1e-12))
                                  for c, m in zip(sq[f].T, rmse_t[f], strict=True)] for f in FILTERS}}
    vs_res = [_summary([r for r in results if r["patches"] == k and r["hz"] == cfg.default_rate],
                       "patches", k) for k in cfg.patches]
    vs_rate = [_summary([r for r in results if r["patches"] == cfg.default_patches and r["hz"] == hz],
                        "hz", hz) for hz in cfg.rates]
    if timing is None:
        timing = {f: {"wall_s": float(np.mean([s for r in base for s in r[f"{f}_update_s"][1:]])),
                      "cpu_s": float("nan"), "load": float("nan")} for f in FILTERS}
    mean_s = {f: timing[f]["wall_s"] for f in FILTERS}
    max_hz = {f: 1.0 / mean_s[f] for f in FILTERS}
    growth = _pf_growth(results, cfg)
    mpf_res = [row["mpf_rmse"] for row in vs_res]
    goals = {
        "mpf_below_pf_every_resolution": all(r["mpf_rmse"] < r["pf_rmse"] for r in vs_res),
        "mpf_below_pf_every_rate": all(r["mpf_rmse"] < r["pf_rmse"] for r in vs_rate),
        # Coarse sensors tell both filters little, so the PF's error first falls; what the
        # thesis shows is starvation taking over: from the default resolution to the finest
        # it grows, by more than the paired 95% interval of the difference.
        "pf_rmse_grows_with_resolution": bool(growth["pf_growth"] - growth["pf_growth_ci95"] > 0),
        "mpf_rmse_falls_with_resolution": bool(mpf_res[-1] < mpf_res[0]),
        "mpf_at_least_1000_hz": bool(max_hz["mpf"] >= 1000.0 and cfg.particles >= 500),  # the goal: 500
    }
    return {"rmse_vs_time": vs_time, "rmse_vs_resolution": vs_res, "rmse_vs_rate": vs_rate,
            "max_update_hz": max_hz, "update_ms": {f: 1e3 * mean_s[f] for f in FILTERS},
            "max_update_hz_cpu": {f: 1.0 / timing[f]["cpu_s"] for f in FILTERS},
            "timing_load_average": {f: timing[f]["load"] for f in FILTERS},
            "pf_growth": growth, "goals": goals, "config": dc.asdict(cfg)}


def _pf_growth(results: list[dict], cfg: BenchConfig) -> dict:
    """The PF's RMSE at the finest resolution minus at the default one, with a paired 95%
    interval (every resolution runs the same seeds: the same true pushes and priors). The
    reference is fixed in advance, not the PF's best resolution in these runs, which would
    bias the difference upwards; that one is reported beside it."""
    by = {k: {r["run"]: r["pf_rmse"] for r in results if r["patches"] == k and r["hz"] == cfg.default_rate}
          for k in cfg.patches}
    ref, finest = cfg.default_patches, cfg.patches[-1]
    runs = sorted(set(by[ref]) & set(by[finest]))
    d = np.array([by[finest][i] - by[ref][i] for i in runs])
    best = min(cfg.patches, key=lambda k: float(np.mean(list(by[k].values()))))
    return {"from_patches": ref, "finest_patches": finest, "pf_growth": float(d.mean()),
            "pf_growth_ci95": _ci95(d), "pf_best_patches": best}


def run_benchmark(cfg: BenchConfig, workers: int = 1, dask_address: str | None = None) -> dict:
    cases = {(k, cfg.default_rate) for k in cfg.patches} | {(cfg.default_patches, hz) for hz in cfg.rates}
    todo = [Case(k, hz, i, cfg) for k, hz in sorted(cases) for i in range(cfg.runs)]
    results = run_cases(run_case, todo, workers=workers, dask_address=dask_address, desc="mpf runs")
    return summarise(results, cfg, time_updates(cfg))


def time_updates(cfg: BenchConfig, trials: int = 3) -> dict:
    """Per filter, the mean wall and CPU seconds per update (after t = 0) at the default
    set-up, timed in this process, one filter at a time, after a warm-up trial (compiles
    the kernels), and the 1-minute load average after it (other work on the machine slows
    the wall clock, not the CPU time)."""
    models = build_models(_estimation_config(cfg, cfg.default_patches))
    trial = _trial_config(cfg, cfg.default_rate)
    out = {}
    for f in FILTERS:
        run_trial(models, trial, cfg.seed * 100003 + 99991, (f,))
        seeds = [cfg.seed * 100003 + 99992 + i for i in range(trials)]
        runs = [run_trial(models, trial, s, (f,)) for s in seeds]
        out[f] = {"wall_s": float(np.mean(np.concatenate([r.update_s[f][1:] for r in runs]))),
                  "cpu_s": float(np.mean(np.concatenate([r.update_cpu_s[f][1:] for r in runs]))),
                  "load": float(os.getloadavg()[0])}
    return out


def plot(out: dict, path: str | Path) -> None:
    """Thesis Fig. 6.7 as one PNG: RMSE over time, against sensor resolution and against the
    update rate, PF and MPF, with 95% intervals."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn

    style = {"pf": ("tab:orange", "o", "particle filter"),
             "mpf": ("tab:blue", "s", "manifold particle filter")}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    t = np.asarray(out["rmse_vs_time"]["t"])
    for f, (colour, marker, label) in style.items():
        m = 1e3 * np.asarray(out["rmse_vs_time"][f"{f}_rmse"])
        ci = 1e3 * np.asarray(out["rmse_vs_time"][f"{f}_ci95"])
        axes[0].plot(t, m, color=colour, label=label)
        axes[0].fill_between(t, m - ci, m + ci, color=colour, alpha=0.2)
        for ax, key, col in ((axes[1], "rmse_vs_resolution", "patches"), (axes[2], "rmse_vs_rate", "hz")):
            rows = out[key]
            ax.errorbar([r[col] for r in rows], [1e3 * r[f"{f}_rmse"] for r in rows],
                        yerr=[1e3 * r[f"{f}_ci95"] for r in rows], color=colour, marker=marker, capsize=3,
                        label=label)
    cfg = out["config"]
    axes[0].set(xlabel="t (s)", ylabel="RMSE (mm)",
                title=f"over time ({cfg['default_patches']} patches, {cfg['default_rate']:g} Hz)")
    axes[1].set(xlabel="patches per sensor region", ylabel="RMSE (mm)", xscale="log",
                title=f"against sensor resolution ({cfg['default_rate']:g} Hz)")
    axes[1].set_xticks(cfg["patches"], [str(k) for k in cfg["patches"]])
    axes[2].set(xlabel="update rate (Hz)", ylabel="RMSE (mm)", xscale="log",
                title=f"against update rate ({cfg['default_patches']} patches)")
    axes[2].set_xticks(cfg["rates"], [f"{hz:g}" for hz in cfg["rates"]])
    for ax in axes:
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"{cfg['runs']} runs per set-up, {cfg['particles']} particles; mean and 95% CI")
    fig.tight_layout()
    path = save_figure(fig, path, dpi=120)
    plt.close(fig)
