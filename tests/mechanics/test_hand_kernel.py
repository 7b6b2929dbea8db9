"""The compiled polygon-pusher kernel (hand_kernel.py) against the numpy reference.

The kernel solves each sample on its own. The numpy path batches samples: per
step the group's largest contact count picks the solver and a Gauss-Seidel
chunk sweeps until all of its samples have converged, so a sample's numpy
result depends slightly on its batch. Hence two comparisons:

* against numpy run one sample at a time, which the kernel follows operation
  by operation: poses to 1e-9 where every step is solved exactly (one or two
  contacts; observed <= 1e-12, the rounding of a 4x4 solve and of sums done
  in another order), GS_ONE_TOL where Gauss-Seidel iterates; identical first
  contact and jam flags. ``n_contacts`` counts impulses > 0 and a redundant
  contact can carry an impulse of 1e-18 in one path and exactly 0 in the
  other (a tie in rounding): a few entries may differ, none of the flags.
* against numpy batched: 1e-6 m / 1e-5 rad where the batch needed no
  Gauss-Seidel, GS_TOL where it did (the batched numpy path's own spread).

Whether Gauss-Seidel was needed is seen by running with ``max_sweeps=0``:
only the iterative solver uses sweeps, so the results change exactly then.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from drake_push.core import robot_facts as robot
from drake_push.core.footprint import Circle, Ellipse, Polygon, Rectangle
from drake_push.mechanics import kernels
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import line_path, simulate_push, straight_path

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="numba not installed: no kernel")

HAND = Pusher.two_finger_hand(palm_width=0.12, finger_length=0.08, finger_width=0.02,
                              aperture=0.10)
L_SHAPE = Polygon([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]])
FLAGS = ("first_contact", "jammed", "jam_step")
#: Batched numpy against numpy one sample at a time, where Gauss-Seidel
#: iterates: its stopping test (twist change <= 1e-4 of the step) leaves
#: ~1e-7 per step, and a 128-gon rolling on a face turns that into a different
#: facet landing a step later; the numpy path itself differs from itself by
#: up to 3.2e-4 rad this way (tests/mechanics/test_regression.py, ellipse-hand).
GS_TOL = 1e-3
#: Kernel against numpy one sample at a time where Gauss-Seidel iterates: both
#: stop once a sweep changes the twist by <= 1e-4 of the step (1e-7 m here);
#: summing in another order they may stop a sweep apart (observed 1.5e-6).
GS_ONE_TOL = 1e-5


def _offsets(x: float, ys, thetas) -> np.ndarray:
    return np.array([[x, y, th] for y in ys for th in thetas])


@lru_cache(maxsize=1)
def _cases() -> dict[str, dict]:
    rng = np.random.default_rng(5)
    path = straight_path(np.zeros(3), 0.1, 2e-3)
    turning = line_path([-0.06, 0.0], [0.1, 0.03], 2e-3)
    turning[:, 2] = np.linspace(0.0, 0.4, len(turning))
    cases = {}
    for name, shape in {"push": robot.PUSH_PRESHAPE, "open": robot.OPEN_HAND,
                        "spread": robot.Preshape(0.6, 0.9)}.items():
        hand = Pusher.barrett_hand(shape)
        x0 = 0.12 if name == "spread" else 0.07  # clear of the fingers at the start
        cases[f"barrett-{name}-cylinder"] = dict(
            footprint=Circle(0.04), pusher=hand, X_WH=path,
            X_WO=_offsets(x0 - 0.01, (-0.05, 0.0, 0.03), (0.0,)), mu_c=0.5)
        cases[f"barrett-{name}-box"] = dict(
            footprint=Rectangle(0.06, 0.09), pusher=hand, X_WH=path,
            X_WO=_offsets(x0, (-0.03, 0.02), (0.0, 0.5)), mu_c=rng.uniform(0.2, 0.9, 4),
            c=rng.uniform(0.015, 0.03, 4))
    cases["barrett-turning-box"] = dict(
        footprint=Rectangle(0.06, 0.09), pusher=Pusher.barrett_hand(), X_WH=turning,
        X_WO=_offsets(0.08, (-0.02, 0.02), (0.3,)), mu_c=0.4)
    cases["hand-L-turning"] = dict(footprint=L_SHAPE, pusher=HAND, X_WH=turning,
                                   X_WO=np.array([[0.02, -0.02, 0.0], [0.06, -0.01, -1.0]]),
                                   mu_c=0.5)
    # Starting in contact: touching the palm face exactly, and 0.2 mm into it.
    cases["hand-cylinder-in-contact"] = dict(
        footprint=Circle(0.04), pusher=HAND, X_WH=path,
        X_WO=np.array([[0.04, 0.0, 0.0], [0.0398, 0.02, 0.0], [0.04, -0.03, 1.0]]), mu_c=0.6)
    cases["palm-box-in-contact"] = dict(
        footprint=Rectangle(0.07, 0.045), pusher=Pusher.palm(0.12), X_WH=path,
        X_WO=np.array([[0.035, 0.0, 0.0], [0.0352, 0.03, 0.2]]), mu_c=0.3)
    cases["hand-jammed"] = dict(footprint=Rectangle(0.1, 0.16), pusher=HAND,
                                X_WH=straight_path(np.zeros(3), 0.02),
                                X_WO=np.array([[0.04, 0.0, 0.0], [0.045, 0.01, 0.0]]),
                                mu_c=0.5)
    cases["hand-ellipse"] = dict(footprint=Ellipse(0.05, 0.03), pusher=HAND, X_WH=path,
                                 X_WO=_offsets(0.13, (-0.03, 0.01), (0.0, 1.2)), mu_c=0.6)
    return cases


def _numpy(case: dict, one_at_a_time: bool, **kw) -> dict[str, np.ndarray]:
    saved = kernels.ENABLED
    kernels.ENABLED = False
    try:
        if not one_at_a_time:
            r = simulate_push(**case, **kw)
            return {f: np.asarray(getattr(r, f)) for f in (*FLAGS, "poses", "n_contacts")}
        X0 = np.atleast_2d(case["X_WO"])
        rows = []
        for i in range(len(X0)):
            one = dict(case, X_WO=X0[i])
            for key in ("mu_c", "c"):
                if np.ndim(case.get(key)):
                    one[key] = case[key][i]
            rows.append(simulate_push(**one))
        out = {f: np.stack([getattr(r, f)[0] for r in rows]) for f in (*FLAGS, "n_contacts")}
        out["poses"] = np.stack([r.poses[0] for r in rows])
        return out
    finally:
        kernels.ENABLED = saved


@pytest.fixture(scope="module")
def results():
    out = {}
    for name, case in _cases().items():
        r = simulate_push(**case)
        # Gauss-Seidel iterated somewhere iff results change without sweeps.
        gs_one = not np.array_equal(simulate_push(**case, max_sweeps=0).poses, r.poses)
        batch = _numpy(case, False)
        gs_batch = not np.array_equal(_numpy(case, False, max_sweeps=0)["poses"],
                                      batch["poses"])
        out[name] = (r, _numpy(case, True), batch, gs_one, gs_batch)
    return out


@pytest.mark.parametrize("name", list(_cases()))
def test_kernel_follows_numpy_one_sample_at_a_time(name, results):
    r, one, _, gs, _ = results[name]
    assert np.abs(r.poses - one["poses"]).max() <= (GS_ONE_TOL if gs else 1e-9)
    for f in FLAGS:
        assert np.array_equal(getattr(r, f), one[f]), f
    # Ties in counting a rounding-level impulse as a load (see the module docstring).
    assert (r.n_contacts != one["n_contacts"]).mean() <= 0.02


@pytest.mark.parametrize("name", list(_cases()))
def test_kernel_matches_batched_numpy(name, results):
    r, _, batch, _, gs = results[name]
    d = np.abs(r.final_poses - batch["poses"][:, -1])
    tol_p, tol_th = (GS_TOL, GS_TOL) if gs else (1e-6, 1e-5)
    assert d[:, :2].max() <= tol_p and d[:, 2].max() <= tol_th
    for f in FLAGS:
        assert np.array_equal(getattr(r, f), batch[f]), f


def test_cases_exercise_contacts_jams_and_solvers(results):
    # The comparisons above mean something only if the cases push, jam, use
    # two contacts and, in some, the iterative solver.
    touched = [n for n, res in results.items() if res[0].touched.all()]
    assert len(touched) >= len(results) - 2
    assert results["hand-jammed"][0].jammed.all()
    assert any((res[0].n_contacts == 2).any() for res in results.values())
    assert any((res[0].n_contacts >= 3).any() for res in results.values())
    assert sum(res[3] for res in results.values()) >= 2
    assert sum(not res[4] for res in results.values()) >= 4
    assert (results["hand-cylinder-in-contact"][0].first_contact == 0).all()


def test_kernel_is_used_and_switchable(monkeypatch):
    case = _cases()["barrett-push-cylinder"]
    fast = simulate_push(**case)
    monkeypatch.setattr(kernels, "ENABLED", False)
    slow = simulate_push(**case)
    assert np.abs(fast.poses - slow.poses).max() <= 1e-9
    from drake_push.mechanics import hand_kernel

    assert hand_kernel.hand_kernel() is None  # disabled: the numpy path runs
    monkeypatch.setattr(kernels, "ENABLED", True)
    assert hand_kernel.hand_kernel() is not None


def test_prepared_shapes_are_cached_per_footprint_and_pusher():
    from drake_push.mechanics.simulate import _prepare

    hand = Pusher.barrett_hand()
    fp = Rectangle(0.06, 0.09)
    assert _prepare(fp, hand) is _prepare(Rectangle(0.06, 0.09), hand)  # equal values
    assert _prepare(fp, hand) is not _prepare(fp, Pusher.barrett_hand())  # identity


def test_a_kernel_module_cache_is_emptied_when_the_shared_helpers_change(tmp_path, monkeypatch):
    # numba keys a cached function on its own file only; a LazyKernels with a guard keeps a
    # hash of the guard files (kernels.py, lcp.py) beside the cache of the module compiled
    # against them.
    import importlib
    import sys

    from drake_push.mechanics.jit import LazyKernels

    (tmp_path / "helper_user_mod.py").write_text(
        "from drake_push.mechanics import kernels\n\n\n"
        "def f(x):\n    return kernels._inv(x, 0.0, 0.0)[0]\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("helper_user_mod")
    try:
        lazy = LazyKernels(vars(mod), (mod.f,), after=(kernels.HELPERS,), guard=kernels.HELPER_FILES)
        f = lazy.compiled(mod.f)
        assert f is mod.f and lazy.compiled(f) is f  # the module global is the compiled one
        assert f(2.0) == -2.0  # compiled and cached
        marker = Path(f._cache.cache_path) / "helper_user_mod.helpers.sha256"
        assert marker.is_file()
        digest = marker.read_text()
        marker.write_text("an older kernels.py")
        lazy.flush_if_guard_changed()
        assert marker.read_text() == digest
        assert f._cache._cache_file._load_index() == {}  # emptied: recompiled next time
    finally:
        sys.modules.pop("helper_user_mod", None)
