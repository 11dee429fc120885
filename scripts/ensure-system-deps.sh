#!/usr/bin/env bash
# System packages the project needs, installed only when missing (Debian/Ubuntu apt):
# - Mesa's EGL (CPU renderer) for headless MuJoCo rendering, and libGL, which PyOpenGL loads even
#   on its EGL platform (importing mujoco with MUJOCO_GL=egl fails without it);
# - with --test: Chromium and its WebDriver, which the report tests use to render the HTML report
#   in a real headless browser (tests/bench/test_report_browser.py; required when CI=true).
set -euo pipefail
want_browser=0
[ "${1:-}" = "--test" ] && want_browser=1

packages=()
if ! { ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' && ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa.so.0' \
       && ldconfig -p 2>/dev/null | grep -q 'libGL.so.1'; }; then
  packages+=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1)
fi
# Debian calls them chromium and chromium-driver; Ubuntu chromium-browser and
# chromium-chromedriver (since 19.10 these install the snap, which needs snapd running)
browser=chromium browser_driver=chromium-driver
if grep -qsE '^ID(_LIKE)?=.*ubuntu' /etc/os-release; then
  browser=chromium-browser browser_driver=chromium-chromedriver
fi
if [ "$want_browser" = 1 ] && ! command -v chromium >/dev/null 2>&1 && ! command -v chromium-browser >/dev/null 2>&1; then
  packages+=("$browser")
fi
if [ "$want_browser" = 1 ] && ! command -v chromedriver >/dev/null 2>&1; then
  packages+=("$browser_driver")
fi
if [ ${#packages[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" = 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
  as_root=(sudo -n)
else
  as_root=(none)
fi
if command -v apt-get >/dev/null 2>&1 && [ "${as_root[0]:-}" != none ]; then
  echo "Installing system packages: ${packages[*]}..."
  "${as_root[@]}" apt-get update -qq
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    "${packages[@]}" >/dev/null
else
  echo "warning: missing system packages: ${packages[*]}. Install them with your distribution's package" \
       "manager (Mesa EGL for rendering, or set MUJOCO_GL=osmesa; chromium + chromedriver for the" \
       "report's browser test)" >&2
fi
