#!/usr/bin/env bash
# Builds the Debian package: ./scripts/package.sh [amd64|arm64|armhf] -> build-deb-ARCH/posegraph_<version>_<arch>.deb
# Native builds make their own default graph; cross builds run the native package build's
# posegraph for that (graph files are architecture-independent), building it first if needed,
# or $POSEGRAPH_HOST_CLI when set (e.g. build/cli/posegraph).
# ./scripts/package.sh arm64-rpi -> build-deb-arm64-rpi/posegraph-rpi_<version>_arm64.deb, the
# Raspberry Pi OS flavour: linked against the vendored libcamera 0.7.1 cross-built into that
# build tree (scripts/build-libcamera-cross.sh, cached), depending on Raspberry Pi OS's libcamera0.7.
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:-$(dpkg --print-architecture)}
dir=build-deb-$arch
name=posegraph
args=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr -DPOSEGRAPH_WERROR=ON
      -DPOSEGRAPH_BUILD_TESTS=OFF -DPOSEGRAPH_BUILD_BENCH=OFF)
case "$arch" in
  "$(dpkg --print-architecture)") ;;
  arm64|armhf|arm64-rpi)
    triple=$([ "$arch" = armhf ] && echo arm-linux-gnueabihf || echo aarch64-linux-gnu)
    host_cli=${POSEGRAPH_HOST_CLI:-}
    if [ -z "$host_cli" ]; then
      native=build-deb-$(dpkg --print-architecture)
      [ -x "$native/cli/posegraph" ] || bash "$0" "$(dpkg --print-architecture)" >/dev/null
      host_cli=$PWD/$native/cli/posegraph
    fi
    args+=(-DCMAKE_TOOLCHAIN_FILE="$PWD/toolchains/$triple.cmake"
           -DPOSEGRAPH_HOST_CLI="$(realpath "$host_cli")")
    if [ "$arch" = arm64-rpi ]; then
      bash scripts/build-libcamera-cross.sh "$dir"
      # pkg-config reads PKG_CONFIG_PATH before the target's multiarch .pc files (the
      # toolchain's PKG_CONFIG_LIBDIR), so libcamera is the vendored 0.7.1, not Debian's 0.0.3;
      # the other libraries are Debian's arm64 ones. The result is kept in the cache.
      export PKG_CONFIG_PATH="$PWD/$dir/libcamera-aarch64/prefix/lib/aarch64-linux-gnu/pkgconfig"
      args+=(-DPOSEGRAPH_DEB_FLAVOUR=rpi)
      arch=arm64 name=posegraph-rpi
    fi
    ;;
  *) echo "package.sh: unknown architecture $arch" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" "${args[@]}" >/dev/null
if [ "$name" = posegraph-rpi ] && ! grep -q '^LIBCAMERA_VERSION:INTERNAL=0\.7\.' "$dir/CMakeCache.txt"; then
  echo "package.sh: $dir is not configured against libcamera 0.7 ($(grep '^LIBCAMERA_VERSION:' "$dir/CMakeCache.txt")): remove $dir/CMakeCache.txt" >&2
  exit 1
fi
cmake --build "$dir" -j"$(nproc)"
(cd "$dir" && cpack -G DEB >/dev/null)
ls "$dir/$name"_*_"$arch".deb
