"""The MPF demo diagram: the particle cloud follows the pushed box."""

import dataclasses as dc

import numpy as np

from drake_push import DIAGRAMS_DIR


def test_mpf_demo_tracks_the_pushed_box(tmp_path):
    from drake_push.demos.mpf import run_mpf_demo
    from drake_push.scenario.resolve import load_world

    html = tmp_path / "mpf.html"
    r = run_mpf_demo(load_world(DIAGRAMS_DIR / "mpf_push.yaml"), html, n_particles=100)
    assert html.stat().st_size > 10_000
    assert r.updates > 50 and r.contact_updates > 20
    # The box was pushed about 7 cm; the estimate ends within a centimetre of it.
    assert np.hypot(*(np.array(r.final_true_pose[:2]) - [0.78, 0.01])) > 0.05
    assert r.final_error_mm < 10.0
    assert dc.asdict(r)["mode"] == "kinematic"
