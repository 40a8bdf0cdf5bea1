"""The README's picture of the viser viewer (``python docs/img/viewer_screenshot.py``).

The same page and the same screenshot as ``tests/test_viewer_browser.py``: ``ultra-lite view``'s
server on 127.0.0.1, headless Chromium (Debian's ``chromium`` and ``chromium-driver``,
``scripts/install_browser.sh``) driven by selenium, the default camera, the controls loaded.
Shows one object-goal episode walked along its shortest path (a real path on the real pose graph;
no learned behaviour, so no sub-policy colours: the path is the dark grey of "no sub-policy").
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym

import ultra_lite  # noqa: F401
from ultra_lite.envs.demo import shortest_path_actions
from ultra_lite.viz import browser
from ultra_lite.viz.viewer import show

OUT = Path(__file__).resolve().parent / "viewer.png"


def main(scene: str = "living_room_02", seed: int = 1) -> int:
    try:
        browser.browser_paths()
    except browser.BrowserMissing as e:
        print(e, file=sys.stderr)
        return 1
    env = gym.make("UltraLite/ObjectGoal-v1", scenes=[scene]).unwrapped
    _, info = env.reset(seed=seed)
    poses, actions = [info["pose"]], []
    for a in shortest_path_actions(env):
        _, _, _, _, info = env.step(a)
        poses.append(info["pose"])
        actions.append(a)
    record = {"scene": scene, "target": info["target"], "poses": [list(p) for p in poses], "actions": actions,
              "options": [-1] * len(actions), "success": info["success"]}
    with show(env.table.runtimes[0].scene, records=[record], host="127.0.0.1") as handle:
        handle.set_time(len(actions) // 2)
        with browser.open_browser() as driver:
            browser.screenshot(driver, handle.url, OUT, labels=("Play", "Layers"))
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
