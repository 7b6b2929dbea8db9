"""Drake contact-simulation pushes used by ``validate capture`` (one inside, one outside)."""

import pytest

from drake_push.validation.capture import Trial, hand_friction_for, run_trial


def test_friction_combination_gives_mu_c():
    mu_h = hand_friction_for(0.5, 0.4)
    assert 2 * mu_h * 0.4 / (mu_h + 0.4) == pytest.approx(0.5)
    with pytest.raises(ValueError):
        hand_friction_for(0.9, 0.4)


@pytest.mark.parametrize(("y", "grasped"), [(0.0, True), (0.16, False)])
def test_push_in_drake(y, grasped):
    r = run_trial(Trial("juice_bottle", 0.0, 0.5, 0.06, 0.12, y, 0.0, 0.1, 0.45))
    assert r["grasped"] is grasped
    assert r["pushed"] == pytest.approx(0.1, abs=5e-3)  # the PD-driven hand tracks its push
    assert r["upright"]
