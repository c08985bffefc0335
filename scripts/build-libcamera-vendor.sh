#!/usr/bin/env bash
# Builds the vendored libcamera 0.7.1 (Raspberry Pi fork, ../shared/vendor) into a prefix inside a
# build tree, for the libcamera integration tests: virtual pipeline only, no IPAs, no apps,
# unoptimised (a test fixture: compile time is what counts), only the two libraries.
#   scripts/build-libcamera-vendor.sh BUILD_DIR
# Prefix: BUILD_DIR/libcamera-vendor/prefix (pkg-config files in its lib/*/pkgconfig).
# The extracted source gets a test-only patch, tests/libcamera/virtual-camera-test-knobs.patch:
# the virtual camera can offer YUV420, RGB888 and BGR888 besides NV12 and can stop delivering
# after N frames (virtual.yaml keys pixel_formats and stop_after_frames).
# Cached: skipped when the prefix holds a stamp with the SHA256 of the tarball, this script,
# scripts/libcamera-vendor-common.sh and the patch.
# Tarball: $POSEGRAPH_VENDOR_DIR (default ../shared/vendor beside the checkout).
# Installs its Debian build dependencies with apt-get when run as root and any are missing.
set -euo pipefail
SRC="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
mkdir -p "$1"
BUILD="$(cd "$1" && pwd)"
VENDOR="${POSEGRAPH_VENDOR_DIR:-$SRC/../shared/vendor}"
TARBALL="$VENDOR/libcamera-0.7.1-rpt.tar.gz"
PATCH="$SRC/tests/libcamera/virtual-camera-test-knobs.patch"
if [ ! -f "$TARBALL" ]; then
  echo "build-libcamera-vendor.sh: $TARBALL not found (set POSEGRAPH_VENDOR_DIR)" >&2
  exit 1
fi
WORK="$BUILD/libcamera-vendor"
PREFIX="$WORK/prefix"
STAMP="$PREFIX/.tarball-sha256"
# The stamp (a change of options rebuilds too).
COMMON="$SRC/scripts/libcamera-vendor-common.sh"
# shellcheck source=libcamera-vendor-common.sh
. "$COMMON"
SHA="$(sha256sum "$TARBALL" | cut -d' ' -f1) $(sha256sum "$0" | cut -d' ' -f1) $(sha256sum "$PATCH" | cut -d' ' -f1) $(sha256sum "$COMMON" | cut -d' ' -f1)"
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$SHA" ]; then
  echo "build-libcamera-vendor.sh: $PREFIX is up to date (sha256 ${SHA%% *})"
  exit 0
fi

# Build dependencies: meson and the Python modules its code generators import, libyaml
# (configuration files), libjpeg and libyuv (the virtual camera decodes JPEG frames and converts
# them to NV12; without libyuv-dev meson would try to download it). No libevent: the cam app is off.
DEPS=(meson ninja-build pkg-config python3-jinja2 python3-ply python3-yaml libyaml-dev libjpeg-dev libyuv-dev)
lc_install_deps build-libcamera-vendor.sh "${DEPS[@]}"
lc_extract "$TARBALL" "$WORK"
patch -p1 -s -d "$WORK/src" <"$PATCH"
start=$(date +%s)
lc_build "$WORK" "$PREFIX" -Dpipelines=virtual
echo "$SHA" >"$STAMP"
echo "build-libcamera-vendor.sh: built libcamera $(PKG_CONFIG_PATH="$(dirname "$(find "$PREFIX" -name libcamera.pc | head -1)")" pkg-config --modversion libcamera) into $PREFIX in $(( $(date +%s) - start )) s"
