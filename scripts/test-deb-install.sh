#!/usr/bin/env bash
# Installs the amd64 package into a fresh Debian 12 root (mmdebstrap) and checks it:
# the posegraph user exists, `posegraphd --check-config` accepts the installed configuration,
# the unit is in place, and an upgrade keeps a locally edited conffile.
# Needs root, mmdebstrap and Debian's package mirror; exits 77 (skipped) when it cannot run.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" -ne 0 ] || ! command -v mmdebstrap >/dev/null; then
  echo "SKIP: needs root and mmdebstrap (apt-get install mmdebstrap)"; exit 77
fi
deb=$(bash scripts/package.sh "$(dpkg --print-architecture)" | tail -n 1)
root=$(mktemp -d /tmp/posegraph-root.XXXXXX)
trap 'rm -rf "$root"' EXIT
m=http://deb.debian.org
mmdebstrap --quiet --variant=apt bookworm "$root" "deb $m/debian bookworm main" \
  "deb $m/debian bookworm-updates main" "deb $m/debian-security bookworm-security main"
cp "$deb" "$root/tmp/posegraph.deb"
cp /etc/resolv.conf "$root/etc/resolv.conf"
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive "$@"; }
in_root apt-get update -qq
in_root apt-get install -y -qq --no-install-recommends /tmp/posegraph.deb >/dev/null
in_root getent passwd posegraph
in_root /usr/sbin/posegraphd --check-config /etc/posegraph/posegraphd.toml
test -f "$root/usr/lib/systemd/system/posegraphd.service"
# The file camera (OpenCV) is a module posegraphd loads only for backend = "file": installed
# in libdir/posegraph, its libraries pulled in by the package's dependencies, and found.
ls "$root"/usr/lib/*/posegraph/posegraph_file_camera.so
printf '[graph]\npath = "/usr/share/posegraph/default.pgraph"\n[camera]\nbackend = "file"\nfile = "/nonexistent/frames"\n' \
  >"$root/tmp/file.toml"
in_root /usr/sbin/posegraphd --check-config /tmp/file.toml | grep 'file camera: /nonexistent/frames: No such file'
in_root /usr/bin/posegraph info /usr/share/posegraph/default.pgraph | head -n 2
# An integrator's edit survives reinstalling (conffile).
sed -i 's/^lag = 6$/lag = 4/' "$root/etc/posegraph/posegraphd.toml"
in_root dpkg -i --force-confdef --force-confold /tmp/posegraph.deb >/dev/null
grep -q '^lag = 4$' "$root/etc/posegraph/posegraphd.toml"
in_root /usr/sbin/posegraphd --check-config /etc/posegraph/posegraphd.toml
echo "package install test: OK ($(basename "$deb"))"
