"""The replay page in headless Chromium (Debian's chromium, driven by Playwright): no
console error, the named bodies in the scene, the slider moving the vehicle by the
logged amount, a screenshot that is not blank."""

import io
import shutil

import numpy as np
import pytest

from deltaquad.sim.logio import read_stream_numpy
from deltaquad.viz.replay import display_indices, envelope, write_replay
from viz_helpers import write_run

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
BODIES = ["airframe", "arm_base", "platform", "payload", "floor", "trail_vehicle", "trail_end_effector",
          *[f"rotor_{k}" for k in range(4)], *[f"upper_arm_{i}" for i in range(3)],
          *[f"lower_link_{i}" for i in range(3)]]


@pytest.fixture(scope="module")
def page_run(tmp_path_factory):
    d = write_run(tmp_path_factory.mktemp("viz_replay") / "run", duration=1.5)
    return d, write_replay(d, d / "replay.html", display_hz=50.0)


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


def test_replay_in_headless_chromium(page_run, browser):
    from PIL import Image

    run_dir, html = page_run
    page = browser.new_page(viewport={"width": 1000, "height": 650})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: errors.append(f"request {r.url}") if not r.url.startswith(("file:", "blob:", "data:"))
            else None)
    page.goto(html.as_uri())
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=60_000)
    missing = page.evaluate("(names) => names.filter((n) => !replay.scene.getObjectByName(n))", BODIES)
    assert missing == []
    # step the slider as a user does (input events) and read the airframe's world position
    tr = read_stream_numpy(run_dir, "truth")
    idx = display_indices(tr["t"], 50.0)
    assert page.evaluate("replay.frames") == len(idx)
    slider = page.locator("#slider")
    pos = {}
    for k in (5, 60):
        slider.fill(str(k))
        assert page.evaluate("replay.frame") == k
        pos[k] = np.array(page.evaluate("replay.worldPosition('airframe')"))
    logged = {k: np.array([tr["px"][idx[k]], tr["py"][idx[k]], tr["pz"][idx[k]]]) for k in pos}
    moved, logged_move = pos[60] - pos[5], logged[60] - logged[5]
    assert np.linalg.norm(logged_move) > 0.02  # the vehicle does move between the two frames
    np.testing.assert_allclose(moved, logged_move, atol=2e-6)  # float32 display arrays
    np.testing.assert_allclose(pos[60], logged[60], atol=2e-6)
    # play at 0.25x from frame 10 (the end is 5 s of wall time away): time runs on; pause stops it
    slider.fill("10")
    page.select_option("#speed", "0.25")
    page.click("#play")
    page.wait_for_function("replay.frame >= 14", timeout=20_000)
    if page.inner_text("#play") == "pause":  # (not at the end yet, where playback stops by itself)
        page.click("#play")
    assert page.inner_text("#play") == "play"
    stopped = page.evaluate("replay.frame")
    page.wait_for_timeout(300)
    assert page.evaluate("replay.frame") == stopped
    slider.fill("40")
    page.evaluate("replay.render()")
    png = page.screenshot()
    img = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    view = img[:-60, : int(0.6 * img.shape[1])]  # the 3D view, left of the plot and above the controls
    assert view.std() > 8.0, view.std()
    # a real drawing, not only the background: many pixels differ from the most common grey
    vals, counts = np.unique(view.astype(int), return_counts=True)
    assert 1 - counts.max() / view.size > 0.05
    assert errors == []
    page.close()


def test_display_decimation_keeps_logged_samples():
    t = np.arange(0, 2.0005, 0.001)
    idx = display_indices(t, 50.0)
    assert idx[0] == 0 and idx[-1] == len(t) - 1
    assert np.all(np.diff(idx)[:-1] == 20)
    with pytest.raises(ValueError, match="display_hz"):
        display_indices(t, 0.0)


def test_plot_envelope_keeps_peaks():
    t = np.arange(0, 1.0, 0.001)
    x = np.zeros_like(t)
    x[333] = 5.0  # a one-sample spike between display frames
    edges = np.append(t[::20], 1.0)
    _, v = envelope(t, x, edges)
    assert np.nanmax(v) == 5.0 and np.nanmin(v) == 0.0
