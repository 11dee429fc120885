#!/usr/bin/env bash
# Build the image that deploy/ names (Dockerfile at the repository root).
#
#   scripts/build-image.sh [TAG]                 # default tag: pw-ray:latest
#   PW_RAY_BASE=debootstrap scripts/build-image.sh [TAG]
#
# With Docker Hub reachable, this is `docker build -t TAG .` on the official python:3.11-slim.
# Where it is not (an offline or mirror-only site), PW_RAY_BASE=debootstrap first makes the base
# from the Debian mirror: a minimal bookworm root filesystem (debootstrap) with Debian's Python
# 3.11 (the same minor version as python:3.11-slim) and a virtual environment at /opt/venv on the
# PATH, imported as pw-ray-base:bookworm, and builds FROM that. Either way the Dockerfile's steps
# are the same: `pip` is a Python 3.11 pip that installs outside Debian's externally-managed
# system Python. The debootstrap path needs root, debootstrap and a running Docker daemon.
#
# PW_RAY_CA_BUNDLE=/path/to/bundle.pem (debootstrap only): a site whose HTTPS goes through an
# intercepting proxy gives its CA bundle (e.g. the host's /etc/ssl/certs/ca-certificates.crt);
# it is copied into the base and pip trusts it (PIP_CERT). The official base has no such setting.
#
# PW_RAY_SMOKE=1 then runs the offline smoke in the image: one builtin:mini question, Passive and
# ParallelWorld, with the offline agents on a Ray cluster inside the container.
#
# PW_RAY_BUILD_NETWORK=host builds with the host's network (for a sandbox whose bridge network
# cannot reach the package index; pip install needs PyPI or a mirror of it).
set -euo pipefail
tag="${1:-pw-ray:latest}"
base="${PW_RAY_BASE:-python:3.11-slim}"
mirror="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_args=()

if [ "$base" = debootstrap ]; then
  base=pw-ray-base:bookworm
  if ! docker image inspect "$base" >/dev/null 2>&1; then
    if [ "$(id -u)" != 0 ] || ! command -v debootstrap >/dev/null 2>&1; then
      echo "error: PW_RAY_BASE=debootstrap needs root and debootstrap (apt-get install debootstrap)" >&2
      exit 1
    fi
    rootfs="$(mktemp -d)"
    trap 'rm -rf "$rootfs"' EXIT
    echo "Making $base from $mirror (debootstrap bookworm)..."
    debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates bookworm "$rootfs" "$mirror" >/dev/null
    chroot "$rootfs" python3 -m venv /opt/venv
    # the image's apt sources, as python:3.11-slim has them; no cached package lists
    printf 'deb %s bookworm main\ndeb %s bookworm-updates main\ndeb http://deb.debian.org/debian-security bookworm-security main\n' \
      "$mirror" "$mirror" >"$rootfs/etc/apt/sources.list"
    rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/archives/*.deb
    changes=(--change 'ENV PATH=/opt/venv/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin')
    if [ -n "${PW_RAY_CA_BUNDLE:-}" ]; then
      cp "$PW_RAY_CA_BUNDLE" "$rootfs/etc/ssl/certs/pw-ray-site-ca.pem"
      changes+=(--change 'ENV PIP_CERT=/etc/ssl/certs/pw-ray-site-ca.pem')
    fi
    tar -C "$rootfs" -c . | docker import "${changes[@]}" \
      --change 'ENV LANG=C.UTF-8' \
      --change 'CMD ["python3"]' \
      - "$base" >/dev/null
  fi
fi
if [ "$base" != python:3.11-slim ]; then
  build_args+=(--build-arg "BASE_IMAGE=$base")
fi
if [ -n "${PW_RAY_BUILD_NETWORK:-}" ]; then
  build_args+=(--network "$PW_RAY_BUILD_NETWORK")
fi
echo "Building $tag FROM $base..."
docker build "${build_args[@]}" -t "$tag" "$root"
if [ "${PW_RAY_SMOKE:-}" = 1 ]; then
  # shared memory for Ray's object store (Docker's default of 64 MB makes Ray fall back to disk)
  docker run --rm --shm-size=2g "$tag" pw-ray bench --config configs/bench/mini.yaml --out /tmp/smoke \
    --limit 1 --variants Passive,ParallelWorld
fi
