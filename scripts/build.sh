#!/usr/bin/env bash
# Configures and builds posegraph in ./build (warnings are errors). With ccache present, through
# it, base_dir the checkout: scripts/ci-libcamera.sh's second build then finds every object that
# does not touch libcamera in the cache.
set -euo pipefail
cd "$(dirname "$0")/.."
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$PWD"
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOSEGRAPH_WERROR=ON "${launcher[@]}" >/dev/null
cmake --build build -j"$(nproc)"
