"""``drake-push bench mechanics``: throughput of the batched quasi-static pusher.

Pose-steps per second (samples x path steps / wall time) at N = 1, 100 and
10,000 for a probe and for the hand pushing a cylinder (the thesis' appendix-A
object) along a 0.5 m path in 1 mm steps; the time of a 0.5 m hand push of
10,000 poses; the cost of one short call as a particle filter makes it (500
particles, one 1 mm step) and of the same call for one particle (the per-call
overhead); and Drake's MultibodyPlant time for one push over ours, both for a
single push and per push inside a batch.
"""

from __future__ import annotations

import time

import numpy as np

from drake_push.core.footprint import Circle
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import simulate_push, straight_path
from drake_push.runner import progress
from drake_push.validation.physics import PUSH, Case, _start_poses, drake, ours


def _hand() -> tuple[Pusher, str]:
    try:
        return Pusher.barrett_hand(), "barrett_hand"
    except ImportError:  # pragma: no cover - the robot module is part of the package
        return Pusher.two_finger_hand(), "two_finger_hand"


def _poses(n: int, rng: np.random.Generator) -> np.ndarray:
    # Cylinders spread in front of the hand, clear of it at the start.
    return np.column_stack([rng.uniform(0.13, 0.35, n), rng.uniform(-0.12, 0.12, n),
                            rng.uniform(-np.pi, np.pi, n)])


def run_benchmark(quick: bool = False, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    cyl = Circle(0.04)
    hand, hand_name = _hand()
    pushers = {"probe": Pusher.probe(0.005), "hand": hand}
    length = 0.1 if quick else 0.5
    path = straight_path(np.zeros(3), length, 1e-3)
    steps = len(path) - 1
    sizes = (1, 100, 1000) if quick else (1, 100, 10_000)
    rates: dict[str, dict[str, float]] = {}
    # one tick per timed stage: throughput per pusher and size, the big hand push, short calls, Drake
    bar = progress(None, total=len(pushers) * len(sizes) + 4, desc="bench mechanics")
    # Warm up (lazy imports, first-call allocations, loading or compiling the
    # numba probe kernel) outside the timings.
    for pusher in pushers.values():
        simulate_push(cyl, pusher, path[:3], _poses(4, rng), mu_c=0.5)
    for name, pusher in pushers.items():
        rates[name] = {}
        for n in sizes:
            X0 = _poses(n, rng)
            t0 = time.perf_counter()
            simulate_push(cyl, pusher, path, X0, mu_c=0.5)
            rates[name][str(n)] = n * steps / (time.perf_counter() - t0)
            bar.update()
    n_big = 1000 if quick else 10_000
    t0 = time.perf_counter()
    simulate_push(cyl, hand, straight_path(np.zeros(3), length, 1e-3), _poses(n_big, rng),
                  mu_c=0.5)
    hand_push = time.perf_counter() - t0
    bar.update()
    # A particle filter's motion update: one 1 mm step (a 2-pose path) per call.
    short = path[:2]
    update_ms = {}
    for n in (1, 500):
        X0 = _poses(n, rng)
        simulate_push(cyl, hand, short, X0, mu_c=0.5)
        reps = 50 if quick else 500
        t0 = time.perf_counter()
        for _ in range(reps):
            simulate_push(cyl, hand, short, X0, mu_c=0.5)
        update_ms[f"hand_n{n}_one_step"] = (time.perf_counter() - t0) / reps * 1e3
        bar.update()


    case = Case("cylinder-probe-20mm", cyl, pushers["probe"], 0.02)
    _, t_drake = drake(case)
    bar.update()
    _, t_one = ours(case)
    # The same push at 1,000 lateral offsets in one batched call.

    X_WH0, X_WO = _start_poses(case)
    offsets = np.linspace(-0.03, 0.03, 1000)
    X0 = np.tile(X_WO, (1000, 1))
    X0[:, 1] -= offsets
    t0 = time.perf_counter()
    simulate_push(cyl, pushers["probe"], straight_path(X_WH0, PUSH), X0, mu_c=0.5)
    t_batch = (time.perf_counter() - t0) / 1000
    bar.close()
    return {
        "pose_steps_per_s": rates,
        "hand_push_10k_s": hand_push,
        "short_call_ms": update_ms,
        "drake_over_ours": {"single_push": t_drake / t_one,
                            "per_push_in_batch_of_1000": t_drake / t_batch},
        "object": "cylinder r=0.04 m", "hand": hand_name, "path_m": length, "step_m": 1e-3,
        "n_hand_push": n_big, "drake_push_s": t_drake, "ours_single_push_s": t_one,
        "quick": quick,
    }


def format_result(r: dict) -> str:
    lines = ["pose-steps per second (cylinder, 1 mm steps):"]
    for name, per_n in r["pose_steps_per_s"].items():
        lines.append(f"  {name:6s} " + "  ".join(f"N={n}: {v:,.0f}" for n, v in per_n.items()))
    lines.append(f"{r['path_m']} m hand push of {r['n_hand_push']} poses: "
                 f"{r['hand_push_10k_s']:.2f} s")
    u = r["short_call_ms"]
    lines.append(f"one 1 mm hand step per call: {u['hand_n500_one_step']:.3f} ms for 500 "
                 f"poses, {u['hand_n1_one_step']:.3f} ms for one")
    d = r["drake_over_ours"]
    lines.append(f"Drake / ours, one push: {d['single_push']:.0f}x; per push in a batch of "
                 f"1000: {d['per_push_in_batch_of_1000']:.0f}x")
    return "\n".join(lines)
