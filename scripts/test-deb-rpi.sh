#!/usr/bin/env bash
# Builds the Raspberry Pi OS flavour of the arm64 package (scripts/package.sh arm64-rpi) and
# checks it without a Pi: posegraphd needs libcamera.so.0.7 (and nothing of Debian's 0.0.3), the
# package depends on Raspberry Pi OS's libcamera0.7 instead of libcamera0.0.3, carries no
# libcamera of its own, and its aarch64 posegraphd runs under qemu-user with the cross-built
# libcamera: --version, and --check-config with backend = "libcamera" (no camera here: "not
# available now").
# Needs the cross toolchain, qemu-user and the vendored tarball; exits 77 (skipped) without them.
# $POSEGRAPH_HOST_CLI (a native posegraph for the default graph) is passed on to package.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in aarch64-linux-gnu-g++ qemu-aarch64 meson readelf dpkg-deb; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool not found (scripts/install-cross-deps.sh aarch64)"; exit 77; }
done
tarball="${POSEGRAPH_VENDOR_DIR:-../shared/vendor}/libcamera-0.7.1-rpt.tar.gz"
[ -f "$tarball" ] || { echo "SKIP: $tarball not found (set POSEGRAPH_VENDOR_DIR)"; exit 77; }

deb=$(bash scripts/package.sh arm64-rpi | tail -n 1)
fail() { echo "FAIL: $*" >&2; exit 1; }
case "$(basename "$deb")" in posegraph-rpi_*_arm64.deb) ;; *) fail "unexpected file name $deb" ;; esac
[ "$(dpkg-deb -f "$deb" Package)" = posegraph-rpi ] || fail "package name is not posegraph-rpi"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
grep -Eq '(^|, )libcamera0\.7 \(>= 0\.7\.[0-9]+\)(,|$)' <<<"$depends" || fail "Depends has no libcamera0.7"
! grep -q 'libcamera0\.0\.3' <<<"$depends" || fail "Depends names Debian's libcamera0.0.3"
for field in Conflicts Replaces; do
  [ "$(dpkg-deb -f "$deb" "$field")" = posegraph ] || fail "$field is not posegraph"
done
dpkg-deb -f "$deb" Provides | grep -Eq '^posegraph \(= [0-9.]+\)$' || fail "Provides is not posegraph (= VERSION)"
! dpkg-deb -c "$deb" | grep -q 'libcamera' || fail "the package carries a libcamera: $(dpkg-deb -c "$deb" | grep libcamera)"

root=$(mktemp -d /tmp/posegraph-rpi.XXXXXX)
trap 'rm -rf "$root"' EXIT
dpkg-deb -x "$deb" "$root"
daemon="$root/usr/sbin/posegraphd"
needed=$(readelf -d "$daemon" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
echo "NEEDED: $(tr '\n' ' ' <<<"$needed")"
grep -qx 'libcamera\.so\.0\.7' <<<"$needed" || fail "posegraphd does not need libcamera.so.0.7"
! grep -q 'libcamera.*0\.0\.3' <<<"$needed" || fail "posegraphd needs Debian's libcamera 0.0.3"
! readelf -d "$daemon" | grep -Eq '\((RPATH|RUNPATH)\)' || fail "posegraphd has an RPATH/RUNPATH: $(readelf -d "$daemon" | grep -E 'R(UN)?PATH')"

# Under qemu-user: the target's libraries from the multiarch tree (-L /), libcamera 0.7 from the
# cross prefix the package was linked against.
lib="$PWD/build-deb-arm64-rpi/libcamera-aarch64/prefix/lib/aarch64-linux-gnu"
run() { qemu-aarch64 -L / -E LD_LIBRARY_PATH="$lib" "$daemon" "$@"; }
run --version | tee "$root/version.txt"
grep -q '^posegraphd [0-9]' "$root/version.txt" || fail "--version printed no version"
printf '[graph]\npath = "%s"\n[camera]\nbackend = "libcamera"\n[gpio]\nbackend = "none"\n' \
  "$root/usr/share/posegraph/default.pgraph" >"$root/rpi.toml"
run --check-config "$root/rpi.toml" | tee "$root/check.txt"
grep -q ': OK (graph .*camera libcamera' "$root/check.txt" || fail "--check-config did not accept the configuration"
grep -q '^camera: not available now: ' "$root/check.txt" || fail "--check-config did not report the camera as not available now"
echo "Raspberry Pi OS package test: OK ($(basename "$deb"))"
