"""The default demo writes a standalone Meshcat replay; the CLI wraps it."""

import json
import re
import subprocess
import sys


def test_demo_writes_a_standalone_replay(demo_replay):
    html, result = demo_replay
    assert html.exists()
    text = html.read_text()
    assert len(text) > 100_000  # the scene, the animation and Meshcat's JavaScript, inlined
    assert "<html" in text.lower() and "animation" in text.lower()
    # Works offline: no script or stylesheet is fetched from elsewhere.
    assert not re.search(r'<(script|link)[^>]+(src|href)="(https?:)?//', text)
    assert result.success
    assert result.path_steps >= 5
    # The push ends with the palm on the target.
    assert any("target" in pair for pair in result.contacts_at_end)


def test_demo_cli_json_and_errors(tmp_path):
    bad = tmp_path / "nopush.yaml"
    bad.write_text("furniture:\n  - {name: table, type: table, pose: {x: 0.85, y: 0}}\n"
                   "objects:\n  - {name: a, type: soda_can, pose: {x: 0.8, y: 0}}\n")
    proc = subprocess.run([sys.executable, "-m", "drake_push.cli", "demo", str(bad), "--html",
                           str(tmp_path / "x.html"), "--json"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "task.push" in proc.stderr and "Traceback" not in proc.stderr


def test_demo_cli_prints_one_json_object(tmp_path):
    from drake_push import DIAGRAMS_DIR

    html = tmp_path / "d.html"
    scenario = str(DIAGRAMS_DIR / "table_push.yaml")
    command = [sys.executable, "-m", "drake_push.cli", "demo", scenario, "--html", str(html), "--json"]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["html"] == str(html) and html.exists()
    assert result["objects"] == 6


def test_physics_demo_pushes_the_target(tmp_path):
    import pytest

    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.straight_push import run_demo
    from drake_push.scenario.resolve import load_world

    result = run_demo(load_world(DIAGRAMS_DIR / "table_push_physics.yaml"), tmp_path / "physics.html")
    assert result.mode == "physics"
    assert result.success and result.reason == "" and result.target == "target"
    assert result.target_planned_mm == pytest.approx(100.0)  # 0.2 m distance - 0.1 m standoff
    moved = result.object_displacement_mm
    # The palm travels 100 mm past first contact: the bottle goes most of that way ...
    assert 60 < moved["target"] < 140, moved
    # ... and the approach from above disturbs nothing else.
    assert all(v < 5 for k, v in moved.items() if k != "target"), moved


def test_unreachable_push_is_an_input_error(tmp_path):
    import pytest

    from drake_push.core.errors import InputError
    from drake_push.demos.straight_push import run_demo
    from drake_push.scenario.resolve import load_world

    far = tmp_path / "far.yaml"
    far.write_text("furniture:\n  - {name: table, type: table, pose: {x: 0.85, y: 0}}\n"
                   "objects:\n  - {name: a, type: soda_can, pose: {x: 1.22, y: 0.6}}\n"
                   "task: {push: {target: a, approach_deg: 90}}\n")
    with pytest.raises(InputError, match=r"far\.yaml: no feasible push: start pose unreachable"):
        run_demo(load_world(far), tmp_path / "far.html", source=far)


def test_scenarios_pick_their_demo(tmp_path):
    import pytest

    from drake_push import DIAGRAMS_DIR
    from drake_push.core.errors import InputError
    from drake_push.demos import DEFAULT_SCENARIO, DEMOS, demo_for, run_any_demo
    from drake_push.scenario.resolve import load_world

    assert demo_for(load_world(DIAGRAMS_DIR / "table_push.yaml")) == "straight_push"
    assert demo_for(load_world(DEFAULT_SCENARIO)) == "push_grasp"  # issue 7: the default `make demo`
    for path in DIAGRAMS_DIR.glob("*.yaml"):
        assert demo_for(load_world(path)) in DEMOS
    odd = tmp_path / "odd.yaml"
    odd.write_text("task: {demo: juggling}\n")
    with pytest.raises(InputError, match=r"odd\.yaml: task\.demo: unknown demo 'juggling'"):
        demo_for(load_world(odd), odd)
    with pytest.raises(InputError, match=r"odd\.yaml: task\.demo: unknown demo"):
        run_any_demo(odd, tmp_path / "odd.html")
    odd.write_text("objects: []\n")
    with pytest.raises(InputError, match="names nothing to demonstrate"):
        demo_for(load_world(odd))


def test_the_scenario_is_read_once(tmp_path, monkeypatch):
    """The registry chooses from the loaded world and hands that world to the demo."""
    import drake_push.demos as demos
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos import straight_push

    loads, seen = [], {}
    real = demos.load_world
    monkeypatch.setattr(demos, "load_world", lambda path: loads.append(path) or real(path))
    monkeypatch.setattr(straight_push, "run_demo",
                        lambda world, html, meshcat=None, *, source: seen.update(world=world, source=source))
    path = DIAGRAMS_DIR / "table_push.yaml"
    demos.run_any_demo(path, tmp_path / "x.html")
    assert loads == [path] and seen["source"] == path
    assert seen["world"].scenario.task.push is not None


def test_the_push_grasp_demo_plans_inside_the_diagram(tmp_path):
    """The default demo's planner system plans at initialisation and drives the kinematic
    station; the target, moved by the quasi-static pusher from the hand's motion, ends where the
    plan predicts its nominal sample ends."""
    from drake_push.demos import DEFAULT_SCENARIO
    from drake_push.demos.push_grasp import run_push_grasp_demo
    from drake_push.scenario.resolve import load_world

    result = run_push_grasp_demo(load_world(DEFAULT_SCENARIO), tmp_path / "pg.html")
    assert result.success and result.plan is not None and result.plan.success
    assert result.target_moved_mm > 10.0, result  # the push moves it ...
    assert result.target_error_mm < 2.0, result  # ... as the plan predicted


def test_the_kinematic_straight_push_moves_only_the_target(demo_replay):
    _, result = demo_replay
    moved = result.object_displacement_mm
    assert moved["target"] > 5.0, moved  # the quasi-static pusher moved it
    assert all(v == 0.0 for k, v in moved.items() if k != "target"), moved


def test_the_preshape_selector_reads_spread_and_flex_from_the_robot_vector():
    import numpy as np
    from pydrake.multibody.plant import MultibodyPlant

    from drake_push.core.robot_facts import Preshape
    from drake_push.plant.robot import add_wam_bh280
    from drake_push.plant.trajectory import preshape_selector, robot_trajectory

    plant = MultibodyPlant(0.0)
    robot = add_wam_bh280(plant)
    plant.Finalize()
    for pre in (Preshape(0.0, 0.5), Preshape(0.7, 1.2)):
        q = robot_trajectory(plant, robot, [0.0], np.zeros((1, 7)), [pre]).value(0.0).ravel()
        np.testing.assert_allclose(preshape_selector(plant, robot, 7, len(q)) @ q, [pre.spread, pre.proximal])


def test_the_clutter_grasp_demo_plans_inside_the_diagram(tmp_path):
    """Kinematic: the obstacles the plan moves are moved by the quasi-static pusher from the
    hand's motion and the others stay; physics: the same plan, executed from home by the planner
    system, ends with the bottle grasped."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.clutter_grasp import run_clutter_demo
    from drake_push.scenario.resolve import load_world

    kin = run_clutter_demo(load_world(DIAGRAMS_DIR / "clutter_shelf.yaml"), tmp_path / "k.html")
    planned = set(kin["moved"]) - {"target"}
    assert planned, kin
    assert all(kin["moved_mm"][n] > 10.0 for n in planned), kin
    assert all(v == 0.0 for n, v in kin["moved_mm"].items() if n not in planned | {"target"}), kin
    phys = run_clutter_demo(load_world(DIAGRAMS_DIR / "clutter_shelf_physics.yaml"), tmp_path / "p.html")
    assert phys["mode"] == "physics" and phys["target_grasped"] is True, phys
