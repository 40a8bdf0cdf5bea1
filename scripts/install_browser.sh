#!/usr/bin/env bash
# Debian's chromium and chromium-driver, for the viewer's browser test (tests/test_viewer_browser.py)
# and the README picture (docs/img/viewer_screenshot.py). Idempotent: silent when both are there.
# Installs only as root (CI runs .ci/run as root); otherwise says what to run and exits 0, and the
# browser test is skipped (unless ULTRA_LITE_REQUIRE_BROWSER=1).
set -euo pipefail
if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "install_browser: chromium or chromedriver missing; as root: apt-get install chromium chromium-driver" >&2
    exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
    echo "install_browser: no apt-get here; install chromium and its chromedriver by hand" >&2
    exit 0
fi
echo "install_browser: apt-get install chromium chromium-driver" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >/dev/null
apt-get install -y -qq --no-install-recommends chromium chromium-driver >/dev/null
