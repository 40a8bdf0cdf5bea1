"""The viewer seen in a real browser: headless Chromium driven by selenium, and pixel counts.

Used by ``tests/test_viewer_browser.py`` (the viewer's page, checked from its screenshot) and by
``docs/img/viewer_screenshot.py`` (the README picture, the same screenshot). Needs Debian's
``chromium`` and ``chromium-driver`` (``scripts/install_browser.sh`` installs them; ``make test``
runs it) and the ``selenium`` package (pinned in ``requirements.txt``). The browser renders WebGL
in software (SwiftShader): no GPU and no display are needed.

    with open_browser() as driver:
        png = screenshot(driver, handle.url, "out.png")       # waits for the page's controls
        color_pixels(png, (0, 114, 178))                       # how many pixels show that colour
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

__all__ = ["BrowserMissing", "browser_paths", "open_browser", "screenshot", "wait_for_controls",
           "color_mask", "color_pixels", "read_png"]

WINDOW = (1280, 1000)
"""Browser window size (pixels) of every screenshot."""
CONTROLS_TIMEOUT_S = 120.0
"""How long the page may take to show its controls (software WebGL on a loaded two-core machine)."""


class BrowserMissing(RuntimeError):
    """Chromium, its driver or selenium is not installed (the message says which and how)."""


def browser_paths() -> tuple[str, str]:
    """``(chromium, chromedriver)`` paths; raises :class:`BrowserMissing` naming what is absent."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    missing = [name for name, path in (("chromium", browser), ("chromium-driver", driver)) if path is None]
    if missing:
        raise BrowserMissing(f"{' and '.join(missing)} not found: sudo scripts/install_browser.sh "
                             f"(apt-get install chromium chromium-driver)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        raise BrowserMissing("selenium not installed: pip install -r requirements.txt") from None
    return browser, driver


@contextlib.contextmanager
def open_browser(window: tuple[int, int] = WINDOW) -> Iterator:
    """A headless Chromium under selenium's ``webdriver.Chrome``, closed on exit. The driver is
    the system's ``chromedriver`` (given explicitly, so selenium never tries to download one)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser, driver_path = browser_paths()
    with tempfile.TemporaryDirectory(prefix="ultra-lite-chromium-") as profile:
        opts = webdriver.ChromeOptions()
        opts.binary_location = browser
        for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--no-first-run", "--disable-background-networking",
                    "--disable-component-update", "--disable-sync", "--disable-quic", f"--user-data-dir={profile}",
                    f"--window-size={window[0]},{window[1]}"):
            opts.add_argument(arg)
        driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=opts)
        try:
            driver.set_window_size(*window)
            yield driver
        finally:
            driver.quit()


def _retrying(fn, timeout: float):
    """``fn()``, retried while the browser reports a renderer timeout (software WebGL on a busy
    machine can keep the renderer from answering a command within chromedriver's 10 s)."""
    from selenium.common.exceptions import TimeoutException

    t0 = time.monotonic()
    while True:
        try:
            return fn()
        except TimeoutException:
            if time.monotonic() - t0 > timeout:
                raise
            time.sleep(1.0)


def wait_for_controls(driver, labels: tuple[str, ...] = ("Play", "Layers"), timeout: float = CONTROLS_TIMEOUT_S) -> None:
    """Wait until the viewer's control panel shows every text in ``labels`` and a WebGL canvas
    exists; raises ``TimeoutError`` naming what did not appear."""
    from selenium.webdriver.common.by import By

    t0 = time.monotonic()
    missing: list[str] = list(labels)
    while time.monotonic() - t0 < timeout:
        missing = [t for t in labels if not _retrying(
            lambda t=t: driver.find_elements(By.XPATH, f"//*[normalize-space(text())='{t}']"), timeout)]
        if not missing and _retrying(lambda: driver.find_elements(By.TAG_NAME, "canvas"), timeout):
            return
        time.sleep(0.5)
    raise TimeoutError(f"the viewer's page showed no {missing or 'canvas'} within {timeout:.0f} s")


def _close_notifications(driver) -> None:
    """Close the page's notifications (viser warns that WebGL runs in software)."""
    from selenium.webdriver.common.by import By

    for button in driver.find_elements(By.CSS_SELECTOR, "[class*='Notification-closeButton']"):
        with contextlib.suppress(Exception):
            button.click()


def screenshot(driver, url: str, path: str | Path, settle: Callable[[np.ndarray], bool] | None = None,
               timeout: float = CONTROLS_TIMEOUT_S, load: bool = True,
               labels: tuple[str, ...] = ("Layers",)) -> np.ndarray:
    """Open ``url`` (unless ``load=False``: the page already shown), wait for its controls (the
    texts ``labels``: "Layers" is always there, "Play" only with episodes), close
    its notifications and save a screenshot to ``path``; returns it as ``(H, W, 3) uint8``.

    The 3D scene arrives over the page's websocket after the controls: with ``settle`` given, the
    screenshot is retaken every second until ``settle(image)`` is true or ``timeout`` passes (the
    last one is returned either way; the caller's assertions decide)."""
    if load:
        driver.set_page_load_timeout(timeout)
        _retrying(lambda: driver.get(url), timeout)
    wait_for_controls(driver, labels=labels, timeout=timeout)
    _close_notifications(driver)
    time.sleep(1.0)
    path = Path(path)
    t0 = time.monotonic()
    while True:
        _retrying(lambda: driver.save_screenshot(str(path)), timeout)
        img = read_png(path)
        if settle is None or settle(img) or time.monotonic() - t0 > timeout:
            return img
        time.sleep(1.0)


def read_png(path: str | Path) -> np.ndarray:
    """A PNG as ``(H, W, 3) uint8`` (alpha dropped)."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _hsv(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hue (degrees), saturation and value (0..1) of uint8 RGB values (..., 3)."""
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    mx, mn = c.max(axis=-1), c.min(axis=-1)
    d = mx - mn
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    safe = np.where(d > 0, d, 1.0)
    hue = np.where(mx == r, (g - b) / safe % 6, np.where(mx == g, (b - r) / safe + 2, (r - g) / safe + 4)) * 60.0
    sat = np.where(mx > 0, d / np.where(mx > 0, mx, 1.0), 0.0)
    return np.where(d > 0, hue, 0.0), sat, mx


def color_mask(img: np.ndarray, rgb: tuple[int, int, int], hue_tol: float = 8.0, sat_tol: float = 0.25,
               val_tol: float = 0.2) -> np.ndarray:
    """``(H, W)`` bool: the pixels of ``img`` that show the colour ``rgb``, compared in HSV: for a
    colour, hue within ``hue_tol`` degrees, saturation and value within ``sat_tol`` and
    ``val_tol``; for a grey (saturation < 0.1), chroma (largest minus smallest channel) under
    0.08 and value within ``val_tol / 2`` (a dark pixel's saturation says little). The browser's lighting, antialiasing and colour management move a rendered
    colour's channels by up to ~40 of 255 but its hue by a few degrees, so hue is what identifies
    a palette colour on screen."""
    h, s, v = _hsv(img)
    h0, s0, v0 = (float(x) for x in _hsv(np.asarray(rgb, dtype=np.uint8)))
    if s0 < 0.1:
        return (s * v < 0.08) & (np.abs(v - v0) <= val_tol / 2)
    dh = np.abs((h - h0 + 180.0) % 360.0 - 180.0)
    return (dh <= hue_tol) & (np.abs(s - s0) <= sat_tol) & (np.abs(v - v0) <= val_tol)


def color_pixels(img: np.ndarray, rgb: tuple[int, int, int], region: tuple[slice, slice] | None = None,
                 without: np.ndarray | None = None, **tol) -> int:
    """How many pixels of ``img`` (in ``region``, ``(rows, cols)`` slices, when given) show the
    colour ``rgb`` (:func:`color_mask`). With ``without`` (a screenshot of the same page, the
    same size) only pixels that do not show the colour there count: what a layer switched off in
    ``without`` adds, whatever else in the page has that colour."""
    mask = color_mask(img, rgb, **tol)
    if without is not None:
        mask &= ~color_mask(without, rgb, **tol)
    if region is not None:
        mask = mask[region]
    return int(mask.sum())
