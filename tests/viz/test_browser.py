"""The replay renders in a real browser: headless Chromium shows a non-blank Meshcat scene."""

import shutil
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser


def _chrome():
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        pytest.skip("headless Chromium is not installed (make test installs Debian's chromium and "
                    "chromium-driver; as root: apt-get install chromium chromium-driver)")
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--window-size=1024,768", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"):
        options.add_argument(arg)
    options.binary_location = chromium
    return webdriver.Chrome(service=Service(driver), options=options)


def test_replay_renders_the_scene(demo_replay):
    from PIL import Image

    html, _ = demo_replay
    browser = _chrome()
    try:
        browser.get(html.as_uri())
        deadline = time.time() + 30
        canvases = 0
        while time.time() < deadline:
            canvases = browser.execute_script("return document.querySelectorAll('canvas').length")
            if canvases:
                break
            time.sleep(0.5)
        assert canvases >= 1, "no Meshcat canvas in the page"
        time.sleep(3)  # let the scene load and draw
        # Kept in out/ (ignored by git) so a person can look at what the test saw.
        shot = Path(__file__).resolve().parents[2] / "out" / "browser_test_replay.png"
        shot.parent.mkdir(exist_ok=True)
        browser.save_screenshot(str(shot))
    finally:
        browser.quit()
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    # A blank or single-colour page has almost no variance; the scene (robot, table, objects) does.
    assert pixels.std() > 10.0, f"screenshot looks blank (std {pixels.std():.1f})"
    # Something in the warm colours of the table / objects is drawn, not just the grey background.
    r, b = pixels[..., 0], pixels[..., 2]
    assert np.mean((r - b) > 40) > 0.01


def _wait_for_animation(browser, timeout: float = 60.0) -> float:
    """Waits until the replay's animation is loaded; returns its duration (s)."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        duration = browser.execute_script(
            "return (typeof viewer !== 'undefined' && viewer.animator.actions.length) ? "
            "viewer.animator.duration : null")
        if duration:
            return float(duration)
        time.sleep(0.5)
    raise AssertionError("the replay's animation did not load")


_SAMPLE_POSITIONS = """
const a = viewer.animator; a.pause(); a.seek(arguments[0]);
const root = viewer.scene_tree.children['drake'];
const samples = root && root.children['uncertainty_samples'];
if (!samples) return null;
return Object.keys(samples.children).sort((p, q) => p - q).map(k => {
  const p = samples.children[k].object.position; return [p.x, p.y, p.z]; });
"""


@pytest.fixture(scope="module")
def push_grasp_replay(tmp_path_factory):
    """The default push-grasp demo's replay, the plan it shows and a planner of the same scene."""
    from drake_push import DIAGRAMS_DIR
    from drake_push.demos.push_grasp import run_push_grasp_demo
    from drake_push.planning.push_grasp import GraspPlanner
    from drake_push.scenario.resolve import load_world

    world = load_world(DIAGRAMS_DIR / "push_grasp_clutter.yaml")
    html = tmp_path_factory.mktemp("push_grasp") / "push_grasp.html"
    result = run_push_grasp_demo(world, html)  # the plan its planner system made in the diagram
    planner = GraspPlanner(world, world.scenario.task.grasp_target)
    plan = result.plan
    return html, plan, planner


def test_push_grasp_replay_funnels_every_sample_into_the_hand(push_grasp_replay):
    """At the end of the replay every uncertainty sample's copy is inside the hand (where its own
    predicted push ends), not at its start pose; the caption and the controls are shown."""
    import shapely
    from PIL import Image

    from drake_push.core import se2

    html, plan, planner = push_grasp_replay
    browser = _chrome()
    try:
        browser.get(html.as_uri())
        duration = _wait_for_animation(browser)
        start = np.array(browser.execute_script(_SAMPLE_POSITIONS, 0.0))
        end = np.array(browser.execute_script(_SAMPLE_POSITIONS, duration))
        caption = browser.execute_script(
            "const c = document.getElementById('replay-caption'); return c ? c.innerText : ''")
        controls_open = browser.execute_script("return !viewer.gui.closed")
        time.sleep(2)  # let the end frame draw
        shot = Path(__file__).resolve().parents[2] / "out" / "browser_test_push_grasp_end.png"
        shot.parent.mkdir(exist_ok=True)
        browser.save_screenshot(str(shot))
        # the same replay as a tutorial shows it: inline, in an iframe's srcdoc
        from drake_push.viz.notebook import replay_iframe

        inline = html.with_name("inline.html")
        inline.write_text(f"<html><body>{replay_iframe(html)}</body></html>")
        browser.get(inline.as_uri())
        browser.switch_to.frame(browser.find_element("css selector", "iframe"))
        inline_duration = _wait_for_animation(browser)
        inline_end = np.array(browser.execute_script(_SAMPLE_POSITIONS, inline_duration))
    finally:
        browser.quit()
    n = len(plan.predicted_motion)
    assert start.shape == (n, 3) and end.shape == (n, 3), "every sample is drawn"
    # the browser plays each sample along its own prediction: start and end as planned
    np.testing.assert_allclose(start[:, :2], plan.predicted_motion[:, 0, :2], atol=1e-3)
    np.testing.assert_allclose(end[:, :2], plan.predicted_motion[:, -1, :2], atol=1e-3)
    # ... so at the end every sample is inside the hand's outline (frame h at the push's end)
    hand = shapely.MultiPolygon([shapely.Polygon(P) for P in planner.object_polygons[plan.preshape]])
    inside = shapely.convex_hull(hand)
    p_hO = se2.relative(plan.X_Wh_end, np.column_stack([end[:, :2], np.zeros(n)]))[:, :2]
    assert all(inside.contains(shapely.Point(p)) for p in p_hO), "a sample ends outside the hand"
    # ... having moved there: no copy stays at its start pose (one the hand meets late moves only the
    # last part of the push: in the default scene the least-moved sample moves about 8 mm)
    moved = np.linalg.norm(end[:, :2] - start[:, :2], axis=1)
    assert moved.min() > 0.005, f"a sample moved only {1000 * moved.min():.1f} mm"
    assert "Push-grasp" in caption and "samples" in caption and "world frame" in caption
    assert controls_open, "the animation controls are folded away"
    np.testing.assert_allclose(inline_end, end, atol=1e-9)  # the inline replay is the same animation
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    assert pixels.std() > 10.0, f"screenshot looks blank (std {pixels.std():.1f})"


def test_capture_region_drawn_holds_every_sample(push_grasp_replay):
    """The capture region the replay draws on the table contains every sample's start (the plan's
    promise), and a shorter push's region does not (so the outline is the push's, not any)."""
    import shapely

    from drake_push.demos.push_grasp import capture_outline_W

    _, plan, planner = push_grasp_replay
    region = planner.regions[plan.preshape]
    starts = [shapely.Point(p) for p in plan.predicted_motion[:, 0, :2]]
    outline = shapely.Polygon(capture_outline_W(region, plan.X_Wh_start, 0.0, plan.push_distance))
    assert outline.is_valid and all(outline.buffer(1e-3).contains(p) for p in starts)
    short = shapely.Polygon(capture_outline_W(region, plan.X_Wh_start, 0.0, 0.3 * plan.push_distance))
    assert not all(short.contains(p) for p in starts)
