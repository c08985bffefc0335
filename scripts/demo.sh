#!/usr/bin/env bash
# The main job on the embedded default: installs dependencies, builds, then builds a graph
# from generated motions, renders a demo clip, tracks it and prints the accuracy.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
./build/cli/posegraph demo --out build/demo
