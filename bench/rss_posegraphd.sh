#!/usr/bin/env bash
# rss_posegraphd.sh POSEGRAPHD GRAPH [FRAMES]: posegraphd's memory per camera backend, as a
# Markdown table: VmRSS and VmHWM (kB, /proc/PID/status) and Pss (smaps_rollup: shared pages
# divided among the processes mapping them) SETTLE seconds (default 3) after start, and the
# shared objects mapped. Backends: libcamera (on a machine without a camera: NoCamera, as a box
# whose camera is unplugged), and file replaying FRAMES (default: the golden session's 24
# frames) at 30 fps, in a loop (file-loop: the frames kept decoded after the first pass) and once
# (file-once: measured while it plays, before the end). No Modbus client, GPIO "none".
# EMULATOR="qemu-aarch64 -L /" runs a cross-built posegraphd: the figures are then qemu's, and
# include the emulator (measure an idle program under it as a baseline).
set -euo pipefail
daemon=$1
graph=$(realpath "$2")
frames=${3:-$(cd "$(dirname "$0")/.." && pwd)/tests/data/golden/frames}
tmp=$(mktemp -d /tmp/posegraph_rss.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
field() { awk -v k="$1:" '$1 == k { print $2 }' "$2"; }
measure() {
  local name=$1 camera=$2 port=$((20000 + RANDOM % 20000))
  printf '[graph]\npath = "%s"\n[camera]\n%b\n[modbus]\nbind = "127.0.0.1"\nport = %d\n[gpio]\nbackend = "none"\n[log]\nlevel = "warn"\n' \
    "$graph" "$camera" "$port" >"$tmp/$name.toml"
  # shellcheck disable=SC2086  # EMULATOR is words
  ${EMULATOR:-} "$daemon" --config "$tmp/$name.toml" 2>"$tmp/$name.log" &
  local pid=$!
  sleep "${SETTLE:-3}"
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "rss_posegraphd: posegraphd ($name) exited early:" >&2
    cat "$tmp/$name.log" >&2
    exit 1
  fi
  local rss hwm pss libs
  rss=$(field VmRSS "/proc/$pid/status")
  hwm=$(field VmHWM "/proc/$pid/status")
  pss=$(field Pss "/proc/$pid/smaps_rollup")
  libs=$(awk '$6 ~ /\.so/ { print $6 }' "/proc/$pid/maps" | sort -u | wc -l)
  kill -TERM "$pid"
  wait "$pid" || true
  printf '| %s | %s | %s | %s | %s |\n' "$name" "$rss" "$hwm" "$pss" "$libs"
}
echo "| backend | VmRSS kB | VmHWM kB | Pss kB | shared objects |"
echo "|---|---|---|---|---|"
measure libcamera 'backend = "libcamera"'
measure file-loop "backend = \"file\"\nfile = \"$frames\"\nloop = true\nrealtime = true\nfps = 30"
measure file-once "backend = \"file\"\nfile = \"$frames\"\nloop = false\nrealtime = true\nfps = 30"
