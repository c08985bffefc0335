#!/usr/bin/env bash
# Cross-builds the vendored libcamera 0.7.1 (Raspberry Pi fork, ../shared/vendor) for aarch64 into
# a prefix inside a build tree, for linking the Raspberry Pi OS flavour of the arm64 package
# (scripts/package.sh arm64-rpi). Only what linking needs: the headers, libcamera and
# libcamera-base, with the uvcvideo pipeline (no extra arm64 libraries), no IPAs, apps or tests.
# The package depends on Raspberry Pi OS's own libcamera and never carries this one.
#   scripts/build-libcamera-cross.sh BUILD_DIR
# Prefix: BUILD_DIR/libcamera-aarch64/prefix (pkg-config files in lib/aarch64-linux-gnu/pkgconfig).
# Cached: skipped when the prefix holds a stamp with the SHA256 of the tarball, this script,
# scripts/libcamera-vendor-common.sh and the meson cross file (toolchains/aarch64-linux-gnu.meson).
# Tarball: $POSEGRAPH_VENDOR_DIR (default ../shared/vendor beside the checkout).
# Installs its Debian build dependencies (the cross compiler, meson, libyaml-dev:arm64) with
# apt-get when run as root and any are missing (arm64 must be a dpkg architecture already:
# scripts/install-cross-deps.sh aarch64).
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
CROSS="$SRC/toolchains/aarch64-linux-gnu.meson"
if [ ! -f "$TARBALL" ]; then
  echo "build-libcamera-cross.sh: $TARBALL not found (set POSEGRAPH_VENDOR_DIR)" >&2
  exit 1
fi
WORK="$BUILD/libcamera-aarch64"
PREFIX="$WORK/prefix"
STAMP="$PREFIX/.stamp-sha256"
COMMON="$SRC/scripts/libcamera-vendor-common.sh"
# shellcheck source=libcamera-vendor-common.sh
. "$COMMON"
SHA="$(sha256sum "$TARBALL" | cut -d' ' -f1) $(sha256sum "$0" | cut -d' ' -f1) $(sha256sum "$CROSS" | cut -d' ' -f1) $(sha256sum "$COMMON" | cut -d' ' -f1)"
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$SHA" ]; then
  echo "build-libcamera-cross.sh: $PREFIX is up to date (sha256 ${SHA%% *})"
  exit 0
fi

# Build dependencies: meson and the Python modules its code generators import (native), the
# cross compiler, and for the target libyaml (libcamera's configuration files) and libssl-dev
# (libcamera looks for a crypto library to check IPA signatures; without the target's, meson's
# fallback finds the build machine's OpenSSL headers and stops). No libjpeg or libyuv (the
# virtual pipeline is not built), no udev (the uvcvideo pipeline enumerates without it).
DEPS=(meson ninja-build pkg-config python3-jinja2 python3-ply python3-yaml g++-aarch64-linux-gnu
      libyaml-dev:arm64 libssl-dev:arm64)
lc_install_deps build-libcamera-cross.sh "${DEPS[@]}"
lc_extract "$TARBALL" "$WORK"
start=$(date +%s)
lc_build "$WORK" "$PREFIX" --cross-file "$CROSS" --libdir lib/aarch64-linux-gnu -Dpipelines=uvcvideo
echo "$SHA" >"$STAMP"
echo "build-libcamera-cross.sh: built libcamera $(PKG_CONFIG_LIBDIR="$PREFIX/lib/aarch64-linux-gnu/pkgconfig" pkg-config --modversion libcamera) for aarch64 into $PREFIX in $(( $(date +%s) - start )) s"
