#!/usr/bin/env bash
# The main job on the embedded default (no camera, PLC or data needed):
#  1. installs the dependencies and builds;
#  2. builds a posture graph from generated motions, renders a demo clip, tracks it offline and
#     prints the accuracy (posegraph demo);
#  3. starts posegraphd on that clip through the file camera with Modbus on 127.0.0.1:1502 and
#     shows live joint angles with mbpoll, then stops it (--forever keeps it running).
set -euo pipefail
cd "$(dirname "$0")/.."
forever=0
[ "${1:-}" = "--forever" ] && forever=1
bash scripts/install-deps.sh
bash scripts/build.sh
./build/cli/posegraph demo --out build/demo

echo
echo "== posegraphd on the embedded default (config/demo.toml): Modbus on 127.0.0.1:1502"
./build/daemon/posegraphd --check-config config/demo.toml
./build/daemon/posegraphd --config config/demo.toml &
pid=$!
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null || true' EXIT
sleep 2
echo "-- registers 0..21 (status, error, sequence, timestamp, node, confidence, latency, dropped,"
echo "   joint count, flags, reserved, then the root's and first joint's angles in 0.01 deg);"
echo "   see docs/registers.md"
for i in 1 2 3 4 5; do
  mbpoll -m tcp -p 1502 -t 3 -r 1 -c 22 -1 127.0.0.1 | sed -n 's/^\[\([0-9]*\)\]:[[:space:]]*/\1=/p' | tr '\n' ' '
  echo
  sleep 1
done
if [ "$forever" = 1 ]; then
  echo "posegraphd is running (Ctrl-C to stop); try: mbpoll -m tcp -p 1502 -t 3 -r 1 -c 20 127.0.0.1"
  wait $pid
fi
