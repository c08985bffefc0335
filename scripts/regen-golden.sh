#!/usr/bin/env bash
# scripts/regen-golden.sh [BUILD]: re-records the golden replay in tests/data/golden (frames
# rendered from the generated demo motion, and expected.txt from the real posegraphd with the
# default graph). Run it when a change alters the daemon's output on purpose, look at the diff
# of expected.txt, and say in the commit why the output changed.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
cmake --build "$build" --target test_posegraphd posegraphd default_graph
POSEGRAPH_REGEN_GOLDEN=1 "$build/tests/test_posegraphd" --gtest_filter=Posegraphd.GoldenReplay
du -sh tests/data/golden
git status --short tests/data/golden
