"""Screenshot of the viser viewer for the README (``python docs/img/viewer_screenshot.py``).

Needs Debian's ``chromium`` (headless, software WebGL). Shows one object-goal episode walked along
its shortest path (a real path on the real pose graph; no learned behaviour).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym

import ultra_lite  # noqa: F401
from ultra_lite.envs.demo import shortest_path_actions
from ultra_lite.viz.viewer import show

OUT = Path(__file__).resolve().parent / "viewer.png"


def main(scene: str = "living_room_02", seed: int = 1) -> int:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        print("chromium not found: apt-get install chromium", file=sys.stderr)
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
    handle = show(env.table.runtimes[0].scene, records=[record])
    handle.set_time(len(actions))
    time.sleep(1.0)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([browser, "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                        "--disable-quic", "--no-first-run", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                        "--window-size=1200,800", "--virtual-time-budget=15000", f"--screenshot={OUT}", handle.url],
                       check=True, capture_output=True, timeout=180)
    handle.stop()
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
