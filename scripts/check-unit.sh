#!/usr/bin/env bash
# Checks the generated systemd unit: `systemd-analyze verify` must print nothing and
# `systemd-analyze security --offline=true` must score at most 2.5. The unit's binaries are
# pointed at the build tree so that no install is needed.
#   usage: check-unit.sh BUILD_DIR
set -euo pipefail
build=${1:?usage: check-unit.sh BUILD_DIR}
unit="$build/systemd/posegraphd.service"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sbin=$(sed -n 's|^ExecStart=\(.*\)/posegraphd .*|\1|p' "$unit")
sed "s|$sbin/posegraphd|$(realpath "$build")/daemon/posegraphd|g" "$unit" >"$tmp/posegraphd.service"
out=$(systemd-analyze verify "$tmp/posegraphd.service" 2>&1 || true)
if [ -n "$out" ]; then
  echo "systemd-analyze verify reported:"; echo "$out"; exit 1
fi
score=$(systemd-analyze security --offline=true "$tmp/posegraphd.service" 2>&1 | sed -n 's/.*Overall exposure level for posegraphd.service: \([0-9.]*\).*/\1/p')
echo "systemd-analyze verify: clean; security exposure: $score"
[ -n "$score" ] || { echo "no exposure score"; exit 1; }
awk -v s="$score" 'BEGIN { exit !(s <= 2.5) }' || { echo "exposure $score is above 2.5"; exit 1; }
