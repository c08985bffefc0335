#!/usr/bin/env bash
# Installs posegraph's build and test dependencies from Debian 12's packages (run as root).
# meson ... libyuv-dev build the vendored libcamera 0.7.1 for the virtual-camera tests
# (scripts/build-libcamera-vendor.sh, scripts/ci-libcamera.sh).
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps.sh: run as root (it uses apt-get)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends \
  build-essential cmake ninja-build pkg-config git ca-certificates \
  libopencv-dev libtomlplusplus-dev libcli11-dev \
  libmodbus-dev libgpiod-dev libcamera-dev libsystemd-dev systemd \
  mbpoll python3-pymodbus mmdebstrap dpkg-dev \
  libgtest-dev libgmock-dev googletest libbenchmark-dev \
  clang-14 libclang-rt-14-dev \
  meson python3-jinja2 python3-ply python3-yaml libyaml-dev libjpeg-dev libyuv-dev \
  >/dev/null
echo "install-deps.sh: dependencies installed"
