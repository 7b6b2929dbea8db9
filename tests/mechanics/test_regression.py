"""Regression: the simulator's outputs must not drift when it is optimised.

``data/simulate_expected.npz`` was computed by the pure-numpy simulator
before the per-step work was compiled or restructured (regenerate only for
an intended change of the model: ``python tests/mechanics/test_regression.py``).
``data/simulate_expected_single.npz`` holds the same numpy path's outputs for
the polygon-pusher cases run one sample at a time (the numpy solver is
batch-coupled: per step a group's largest contact count picks the solver, so
a sample's result depends on its batch by up to 3.2e-4 rad, ellipse-hand).
The compiled hand kernel solves each sample alone and is held to the
one-at-a-time outputs to 1e-9, and to the batched ones to BATCH_TOL.
Every case is run through the default path and, where numba is present, through
the numpy fallback as well.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from drake_push.core.footprint import Circle, Ellipse, Polygon, Rectangle
from drake_push.mechanics import kernels
from drake_push.mechanics import simulate as sim
from drake_push.mechanics.pusher import Pusher
from drake_push.mechanics.simulate import line_path, simulate_push, straight_path

DATA = Path(__file__).parent / "data" / "simulate_expected.npz"
SINGLE = Path(__file__).parent / "data" / "simulate_expected_single.npz"
#: The batched numpy path's own spread against one-at-a-time runs (see above).
BATCH_TOL = 5e-4
HAND = Pusher.two_finger_hand(palm_width=0.12, finger_length=0.08, finger_width=0.02,
                              aperture=0.10)
FIELDS = ("poses", "n_contacts", "first_contact", "jammed", "jam_step", "max_penetration")


def _cases() -> dict[str, dict]:
    rng = np.random.default_rng(2026)
    L = Polygon([[0, 0], [0.1, 0], [0.1, 0.03], [0.03, 0.03], [0.03, 0.08], [0, 0.08]])
    curved = line_path([-0.1, 0.02], [0.2, 0.02])
    curved[:, 2] = np.linspace(0, 0.3, len(curved))
    n = 16
    X0 = np.column_stack([rng.uniform(0.09, 0.2, n), rng.uniform(-0.1, 0.1, n),
                          rng.uniform(-np.pi, np.pi, n)])
    Xb = np.column_stack([rng.uniform(0.13, 0.3, n), rng.uniform(-0.12, 0.12, n),
                          rng.uniform(-np.pi, np.pi, n)])
    path = straight_path(np.zeros(3), 0.25, 2e-3)
    cases: dict[str, dict] = {}
    shapes = {"disk": Circle(0.04), "box": Rectangle(0.07, 0.045), "ellipse": Ellipse(0.05, 0.03)}
    pushers = {"probe": Pusher.probe(0.005), "palm": Pusher.palm(0.12), "hand": HAND}
    for fname, fp in shapes.items():
        for pname, p in pushers.items():
            cases[f"{fname}-{pname}"] = dict(footprint=fp, pusher=p, X_WH=path, X_WO=X0,
                                             mu_c=0.6)
    cases["barrett-disk"] = dict(footprint=Circle(0.04), pusher=Pusher.barrett_hand(),
                                 X_WH=path, X_WO=Xb, mu_c=rng.uniform(0.2, 0.9, n),
                                 c=rng.uniform(0.015, 0.03, n))
    cases["barrett-box"] = dict(footprint=Rectangle(0.06, 0.09), pusher=Pusher.barrett_hand(),
                                X_WH=path, X_WO=Xb, mu_c=0.4)
    cases["curved-L"] = dict(footprint=L, pusher=HAND, X_WH=curved,
                             X_WO=np.array([[0.02, -0.02, 0.0], [0.03, 0.0, 1.0]]), mu_c=0.5)
    cases["jammed"] = dict(footprint=Rectangle(0.1, 0.16), pusher=HAND,
                           X_WH=straight_path(np.zeros(3), 0.05), X_WO=np.array([0.04, 0.0, 0.0]),
                           mu_c=0.5)
    cases["probe-single"] = dict(footprint=Circle(0.05), pusher=Pusher.probe(0.00475),
                                 X_WH=line_path([-0.06, 0.01], [0.05, 0.02]),
                                 X_WO=np.zeros(3), mu_c=0.25)
    return cases


def _run(case: dict) -> dict[str, np.ndarray]:
    r = simulate_push(**case)
    return {f: np.asarray(getattr(r, f)) for f in FIELDS}


def _run_single(case: dict) -> dict[str, np.ndarray]:
    X0 = np.atleast_2d(case["X_WO"])
    runs = []
    for i in range(len(X0)):
        one = dict(case, X_WO=X0[i])
        for key in ("mu_c", "c"):
            if np.ndim(case.get(key)):
                one[key] = case[key][i]
        runs.append(_run(one))
    return {f: np.concatenate([r[f] for r in runs]) for f in FIELDS}


def _compiled_hand(case: dict) -> bool:
    """Whether the default path runs ``case`` through the compiled hand kernel."""
    return kernels.ENABLED and len(case["pusher"].polygons) > 0


def _check(name: str, got: dict, want, tol: float = 1e-9, n_contact_ties: float = 0.0) -> None:
    fin = got["poses"][:, -1]
    want_fin = want[f"{name}/poses"][:, -1]
    assert np.abs(fin[:, :2] - want_fin[:, :2]).max(initial=0) <= tol, name
    assert np.abs(fin[:, 2] - want_fin[:, 2]).max(initial=0) <= tol, name
    assert np.abs(got["poses"] - want[f"{name}/poses"]).max(initial=0) <= tol, name
    for f in ("first_contact", "jammed", "jam_step"):
        assert np.array_equal(got[f], want[f"{name}/{f}"]), (name, f)
    # n_contacts counts impulses > 0; a redundant contact's impulse may be 1e-18
    # in one path and exactly 0 in the other (tests/mechanics/test_hand_kernel.py).
    assert (got["n_contacts"] != want[f"{name}/n_contacts"]).mean() <= n_contact_ties, name
    assert got["max_penetration"] == pytest.approx(want[f"{name}/max_penetration"],
                                                   abs=max(tol, 1e-9))


@pytest.fixture(scope="module")
def expected():
    return np.load(DATA)


@pytest.fixture(scope="module")
def expected_single():
    return np.load(SINGLE)


@pytest.mark.parametrize("name", list(_cases()))
def test_matches_saved_expectations(name, expected, expected_single):
    case = _cases()[name]
    got = _run(case)
    if _compiled_hand(case):
        _check(name, got, expected_single, n_contact_ties=0.01)
        _check(name, got, expected, tol=BATCH_TOL, n_contact_ties=0.05)
    else:
        _check(name, got, expected)


@pytest.mark.parametrize("name", ["barrett-disk", "box-hand", "curved-L", "probe-single"])
def test_numpy_fallback_matches_saved_expectations(name, expected, monkeypatch):
    if not getattr(sim, "HAVE_KERNELS", False):
        pytest.skip("no compiled kernels: the default path above is the numpy one")
    monkeypatch.setattr(kernels, "ENABLED", False)
    _check(name, _run(_cases()[name]), expected)


if __name__ == "__main__":
    kernels.ENABLED = False  # the numpy reference
    out, single = {}, {}
    for name, case in _cases().items():
        for f, v in _run(case).items():
            out[f"{name}/{f}"] = v
        if len(case["pusher"].polygons):
            for f, v in _run_single(case).items():
                single[f"{name}/{f}"] = v
    np.savez_compressed(DATA, **out)
    np.savez_compressed(SINGLE, **single)
    print(f"wrote {DATA} ({len(out)} arrays), {SINGLE} ({len(single)} arrays)")
