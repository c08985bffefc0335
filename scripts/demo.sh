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
./build/daemon/posegraphd --config config/demo.toml 2>build/demo/posegraphd.log &
pid=$!
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null || true' EXIT
sleep 2
echo "-- live pose read over Modbus with mbpoll (registers: docs/registers.md; daemon log: build/demo/posegraphd.log)"
echo "   shoulders = LeftArm/RightArm joints, Z Y X rotation in the skeleton's channel order"
for i in 1 2 3 4 5 6; do
  mbpoll -m tcp -p 1502 -t 3 -r 1 -c 55 -1 127.0.0.1 | awk '
    /^\[[0-9]+\]:/ { i = substr($1, 2, index($1, "]") - 2) + 0; v = $2;
                      if ($3 ~ /^\(/) { v = $3; gsub(/[()]/, "", v) } r[i] = v }
    END { printf "status 0x%04x  frame %d  node %d  confidence %.2f  latency %d us  left shoulder %.1f %.1f %.1f  right shoulder %.1f %.1f %.1f deg\n",
                 r[1], r[3] * 65536 + r[4], r[7] * 65536 + r[8], r[9] / 10000, r[10] * 65536 + r[11],
                 r[47] / 100, r[48] / 100, r[49] / 100, r[50] / 100, r[51] / 100, r[52] / 100 }'
  sleep 1
done
if [ "$forever" = 1 ]; then
  echo "posegraphd is running (Ctrl-C to stop); try: mbpoll -m tcp -p 1502 -t 3 -r 1 -c 20 127.0.0.1"
  wait $pid
fi
