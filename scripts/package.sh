#!/usr/bin/env bash
# Builds the Debian package: ./scripts/package.sh [amd64|arm64|armhf] -> build-deb-ARCH/posegraph_<version>_<arch>.deb
# Native builds make their own default graph; cross builds run the native package build's
# posegraph for that (graph files are architecture-independent), building it first if needed.
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:-$(dpkg --print-architecture)}
dir=build-deb-$arch
args=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr -DPOSEGRAPH_WERROR=ON
      -DPOSEGRAPH_BUILD_TESTS=OFF -DPOSEGRAPH_BUILD_BENCH=OFF)
case "$arch" in
  "$(dpkg --print-architecture)") ;;
  arm64|armhf)
    triple=$([ "$arch" = arm64 ] && echo aarch64-linux-gnu || echo arm-linux-gnueabihf)
    native=build-deb-$(dpkg --print-architecture)
    [ -x "$native/cli/posegraph" ] || bash "$0" "$(dpkg --print-architecture)" >/dev/null
    args+=(-DCMAKE_TOOLCHAIN_FILE="$PWD/toolchains/$triple.cmake"
           -DPOSEGRAPH_HOST_CLI="$PWD/$native/cli/posegraph")
    ;;
  *) echo "package.sh: unknown architecture $arch" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" "${args[@]}" >/dev/null
cmake --build "$dir" -j"$(nproc)"
(cd "$dir" && cpack -G DEB >/dev/null)
ls "$dir"/posegraph_*_"$arch".deb
