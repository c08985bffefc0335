#!/usr/bin/env bash
# CI: posegraph against the libcamera Raspberry Pi OS boxes run (the vendored 0.7.1, see
# ../shared/vendor) and its virtual camera. Builds libcamera into BUILD_DIR's prefix (cached by
# the tarball's SHA256), configures a second posegraph build against it (PKG_CONFIG_PATH), and
# runs the libcamera tests: the virtual-camera suite (tests/libcamera) and test_hal_camera's
# libcamera tests with and without virtual cameras present. Run as root on a fresh machine it
# installs the Debian packages it needs. Only the three programs those tests run are built; with
# ccache (base_dir the checkout, as scripts/build.sh uses it) every object not touching libcamera
# comes from the main build's cache. Prints the wall and CPU (user + sys) seconds of each part.
#   scripts/ci-libcamera.sh [BUILD_DIR]    (default build-libcamera)
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p "${1:-build-libcamera}"
BUILD="$(cd "${1:-build-libcamera}" && pwd)"
# CPU=seconds (user + sys) of this script's finished children so far: bash's `times`, run in this
# shell (in a subshell it would count that subshell's children only).
cpu_now() {
  times >"$BUILD/.times"
  CPU=$(awk 'NR == 2 { s = 0; for (i = 1; i <= 2; i++) { split($i, a, "m"); s += a[1] * 60 + a[2] } printf "%.0f", s }' "$BUILD/.times")
}
start=$(date +%s)
bash scripts/build-libcamera-vendor.sh "$BUILD"
built=$(date +%s)
cpu_now
built_cpu=$CPU
PKG_DIR="$(dirname "$(find "$BUILD/libcamera-vendor/prefix" -name libcamera.pc | head -1)")"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
export CCACHE_BASEDIR="$PWD"
PKG_CONFIG_PATH="$PKG_DIR" cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPOSEGRAPH_WERROR=ON -DPOSEGRAPH_BUILD_BENCH=OFF "${launcher[@]}" >"$BUILD/cmake.log"
version="$(grep -o 'posegraph_hal: libcamera [0-9.]* from .*' "$BUILD/cmake.log" || true)"
case "$version" in
  *"libcamera 0.7."*" from $BUILD/libcamera-vendor/prefix"*) echo "ci-libcamera.sh: $version" ;;
  *) echo "ci-libcamera.sh: the build did not pick the vendored libcamera (${version:-no libcamera})" >&2; exit 1 ;;
esac
cmake --build "$BUILD" -j"${POSEGRAPH_JOBS:-2}" --target test_libcamera_virtual test_hal_camera posegraphd
ctest --test-dir "$BUILD" -R '^(VirtualCamera|PosegraphdLibcamera|LibcameraCamera)\.' --output-on-failure --timeout 300 \
  -j"${POSEGRAPH_JOBS:-2}"
# test_hal_camera's libcamera tests again, now with the virtual cameras present (the shim and
# the virtual.yaml the suite above wrote): an unknown id and concurrent instances.
LD_PRELOAD="$BUILD/tests/libcamera/libposegraph_libcamera_shim.so" \
  POSEGRAPH_SHIM_MEDIA_DIR="$BUILD/tests/libcamera/virtual/empty-media-devices" \
  "$BUILD/tests/test_hal_camera" --gtest_filter='LibcameraCamera.*'
cpu_now
echo "ci-libcamera.sh: libcamera $(( built - start )) s wall, ${built_cpu} s CPU; posegraph and tests" \
  "$(( $(date +%s) - built )) s wall, $(( CPU - built_cpu )) s CPU"
