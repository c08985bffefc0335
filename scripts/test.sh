#!/usr/bin/env bash
# The whole test suite: installs dependencies, builds with warnings as errors, runs ctest.
# Tests that need the CMU motion capture look in $POSEGRAPH_MOCAP_DIR or ../shared/mocap/train
# and skip with a message when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2 --timeout 1500
