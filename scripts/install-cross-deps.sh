#!/usr/bin/env bash
# Installs what scripts/cross-build.sh needs on Debian 12 (run as root; safe to run again):
# the native dependencies (install-deps.sh: the native posegraph that builds the default graph),
# Debian's cross compilers, qemu-user (runs the tests), and the arm64/armhf -dev packages beside
# the native ones (multiarch). OpenCV is left out: libopencv-dev:arm64 does not co-install with
# the native one, so cross builds have the file camera as a stub and no CLI (README.md).
#   usage: install-cross-deps.sh [aarch64|armhf]...   (default: both)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" -ne 0 ]; then
  echo "install-cross-deps.sh: run as root (it uses dpkg and apt-get)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
debarchs=()
for a in "${@:-aarch64 armhf}"; do
  for w in $a; do
    case "$w" in
      aarch64|arm64) debarchs+=(arm64) ;;
      armhf|arm) debarchs+=(armhf) ;;
      *) echo "install-cross-deps.sh: unknown architecture $w (aarch64 or armhf)" >&2; exit 2 ;;
    esac
  done
done

bash scripts/install-deps.sh  # also runs apt-get update for the architectures already added

added=0
for d in "${debarchs[@]}"; do
  if ! dpkg --print-foreign-architectures | grep -qx "$d"; then
    dpkg --add-architecture "$d"
    added=1
  fi
done
[ "$added" = 0 ] || apt-get update -qq

pkgs=(qemu-user)
for d in "${debarchs[@]}"; do
  pkgs+=(crossbuild-essential-"$d")
  for p in libmodbus-dev libgpiod-dev libcamera-dev libsystemd-dev libtomlplusplus-dev \
           libgtest-dev libgmock-dev libbenchmark-dev; do
    pkgs+=("$p:$d")
  done
done
# The target's -dev packages need the same versions of the native libraries they share files
# with (libc6, ...): apt upgrades those where the mirror has newer ones.
apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
echo "install-cross-deps.sh: cross dependencies installed for ${debarchs[*]}"
