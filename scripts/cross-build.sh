#!/usr/bin/env bash
# Cross-builds posegraph for an ARM board with Debian's cross compilers (warnings are errors)
# into build-aarch64 or build-armhf, and with --test runs the test suite under qemu-user.
#   usage: cross-build.sh aarch64|armhf [--test]
# Install the dependencies first: scripts/install-cross-deps.sh (as root).
# Without OpenCV for the target (Debian's does not co-install) the build has posegraphd, the
# libraries, the tests and the benchmarks, but no posegraph CLI, and the file camera is a stub;
# tests needing OpenCV are left out. The installed default graph is made by a native posegraph:
# $POSEGRAPH_HOST_CLI when set (e.g. build/cli/posegraph), else one built here in
# build-ARCH/host-tools (the graph file is the same on every architecture).
# Under emulation the whole suite runs except the label "package" (deb_install builds and
# installs the native .deb: nothing of the cross build).
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { echo "usage: $0 aarch64|armhf [--test]" >&2; exit 2; }
[ $# -ge 1 ] || usage
case "$1" in
  aarch64|arm64) arch=aarch64 triple=aarch64-linux-gnu qemu=qemu-aarch64 ;;
  armhf|arm) arch=armhf triple=arm-linux-gnueabihf qemu=qemu-arm ;;
  *) usage ;;
esac
shift
run_tests=0
for a in "$@"; do
  case "$a" in
    --test) run_tests=1 ;;
    *) usage ;;
  esac
done
for tool in "$triple-g++" cmake ninja; do
  command -v "$tool" >/dev/null || { echo "cross-build.sh: $tool not found: run scripts/install-cross-deps.sh $arch" >&2; exit 1; }
done
if [ "$run_tests" = 1 ] && ! command -v "$qemu" >/dev/null; then
  echo "cross-build.sh: $qemu not found (package qemu-user): run scripts/install-cross-deps.sh $arch" >&2
  exit 1
fi
build=build-$arch
jobs=$(nproc)

host_cli=${POSEGRAPH_HOST_CLI:-}
if [ -z "$host_cli" ]; then
  echo "== native posegraph for the default graph ($build/host-tools)"
  cmake -S . -B "$build/host-tools" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOSEGRAPH_WERROR=ON \
    -DPOSEGRAPH_BUILD_TESTS=OFF -DPOSEGRAPH_BUILD_BENCH=OFF >/dev/null
  cmake --build "$build/host-tools" --target posegraph -j"$jobs"
  host_cli=$PWD/$build/host-tools/cli/posegraph
fi
[ -x "$host_cli" ] || { echo "cross-build.sh: $host_cli is not an executable posegraph" >&2; exit 1; }
host_cli=$(realpath "$host_cli")

echo "== $arch cross build ($build, toolchains/$triple.cmake)"
cmake -S . -B "$build" -G Ninja --toolchain "$PWD/toolchains/$triple.cmake" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOSEGRAPH_WERROR=ON -DPOSEGRAPH_HOST_CLI="$host_cli" >/dev/null
cmake --build "$build" -j"$jobs"

if [ "$run_tests" = 1 ]; then
  echo "== $arch tests under $qemu -L /"
  ctest --test-dir "$build" --output-on-failure -j"$jobs" --timeout 1500 -LE package
fi
