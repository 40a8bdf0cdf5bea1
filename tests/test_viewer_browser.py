"""The viewer in a real browser: ``ultra-lite view`` on 127.0.0.1, opened in headless Chromium,
its controls waited for, a screenshot taken from the default camera, the episodes layer switched
off in the page and a second screenshot taken. The trajectory's sub-policy colours and the start's
must each cover enough pixels of the 3D view that the second screenshot does not show in that
colour: what the trajectory and the start add to the page, so a start hidden behind a wall, a
colour the page does not render, or a layer that never arrives fails.

Chromium and chromium-driver come from Debian (``scripts/install_browser.sh``, which ``make test``
runs as root). Without them the test is skipped, unless ``ULTRA_LITE_REQUIRE_BROWSER=1`` (set by
``.ci/run``), where it fails.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ultra_lite.viz import browser
from ultra_lite.viz.common import START_COLOR, SUBPOLICY_COLORS

ROOT = Path(__file__).resolve().parents[1]
SCENE = "living_room_02"
OPTIONS = (0, 1, 2)
"""Sub-policy labels given to the test episode's steps in turn (colours, not behaviour)."""
PANEL_PX = 470
"""The control panel's width at the right of the screenshot (excluded: its legend has the colours)."""
MIN_PIXELS = 60
"""A colour shown by fewer pixels of the 3D view than this does not count as visible."""


def _rgb(h: str) -> tuple[int, int, int]:
    return tuple(int(h.lstrip("#")[i:i + 2], 16) for i in (0, 2, 4))


@pytest.fixture(scope="module")
def chromium():
    try:
        return browser.browser_paths()
    except browser.BrowserMissing as e:
        if os.environ.get("ULTRA_LITE_REQUIRE_BROWSER") == "1":
            pytest.fail(str(e))
        pytest.skip(str(e))


def _episode_near_the_near_wall(tmp_path: Path) -> Path:
    """An episodes file (``ultra-lite evaluate --json``'s form) with one shortest-path episode of
    ``SCENE`` whose start is the southernmost of twenty resets: the start the near wall of the
    default camera (south of the room) would hide first."""
    import gymnasium as gym

    import ultra_lite  # noqa: F401
    from ultra_lite.envs.demo import shortest_path_actions

    env = gym.make("UltraLite/ObjectGoal-v1", scenes=[SCENE]).unwrapped
    best = None
    for seed in range(20):
        _, info = env.reset(seed=seed)
        if best is None or info["pose"][1] < best[1]:
            best = (seed, info["pose"][1])
    _, info = env.reset(seed=best[0])
    poses, actions = [list(info["pose"])], []
    for a in shortest_path_actions(env):
        _, _, _, _, info = env.step(a)
        poses.append(list(info["pose"]))
        actions.append(int(a))
    assert len(actions) >= len(OPTIONS), "the test episode is too short to show every sub-policy colour"
    options = [OPTIONS[t * len(OPTIONS) // len(actions)] for t in range(len(actions))]
    record = {"scene": SCENE, "target": info["target"], "poses": poses, "actions": actions, "options": options,
              "success": bool(info["success"])}
    path = tmp_path / "episodes.json"
    path.write_text(json.dumps([record]))
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_port(port: int, proc: subprocess.Popen, timeout: float = 90.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            raise AssertionError(f"ultra-lite view exited with {proc.returncode}: {proc.stderr.read()}")
        with socket.socket() as s:
            s.settimeout(0.5)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.3)
    raise AssertionError(f"ultra-lite view did not listen on 127.0.0.1:{port} within {timeout:.0f} s")


def _counts(img, without=None):
    view = (slice(None), slice(0, img.shape[1] - PANEL_PX))
    colours = {f"sub-policy {o}": _rgb(SUBPOLICY_COLORS[o]) for o in OPTIONS} | {"start": _rgb(START_COLOR)}
    return {name: browser.color_pixels(img, rgb, region=view, without=without) for name, rgb in colours.items()}


def test_viewer_page_shows_trajectory_and_start_from_the_default_camera(chromium, tmp_path):
    episodes = _episode_near_the_near_wall(tmp_path)
    port = _free_port()
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "ultra_lite.cli", "view", "--episodes", str(episodes),
                             "--host", "127.0.0.1", "--port", str(port)], env=env, cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_port(port, proc)
        with browser.open_browser() as driver:
            def visible(img):
                return all(n >= MIN_PIXELS for n in _counts(img).values())

            on = browser.screenshot(driver, f"http://127.0.0.1:{port}", tmp_path / "on.png", settle=visible,
                                    labels=("Play", "Layers"))
            from selenium.webdriver.common.by import By

            # switch the episodes layer off in the page itself, as a user would
            label = driver.find_element(By.XPATH, "//*[normalize-space(text())='Evaluation episodes']")
            box = label.find_element(By.XPATH, "following::input[@type='checkbox'][1]")
            browser._retrying(lambda: driver.execute_script("arguments[0].click();", box), 60.0)
            sub = [f"sub-policy {o}" for o in OPTIONS]

            def gone(img):
                return all(_counts(img)[k] < MIN_PIXELS / 4 for k in sub)

            off = browser.screenshot(driver, "", tmp_path / "off.png", settle=gone, timeout=30.0, load=False)
            assert all(_counts(off)[k] < MIN_PIXELS / 4 for k in sub), \
                f"the episodes layer did not switch off: {_counts(off)}; see {tmp_path / 'off.png'}"
            # what the episodes layer adds to the page: its colours where the page without it has none
            added = _counts(on, without=off)
            assert all(n >= MIN_PIXELS for n in added.values()), \
                f"pixels the episodes layer adds, per colour (want >= {MIN_PIXELS}): {added}; see {tmp_path}/on.png"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
