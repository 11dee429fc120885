#!/usr/bin/env bash
# Headless MuJoCo rendering needs Mesa's EGL (CPU renderer). Install it only when missing.
set -euo pipefail
if ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' && ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa.so.0'; then
  exit 0
fi
if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  echo "Installing Mesa EGL for headless rendering (libegl1, libegl-mesa0, libgl1-mesa-dri)..."
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null
else
  echo "warning: Mesa EGL (libEGL.so.1, libEGL_mesa.so.0) not found; install your distribution's Mesa EGL" \
       "packages, or set MUJOCO_GL=osmesa" >&2
fi
