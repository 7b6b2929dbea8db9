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
