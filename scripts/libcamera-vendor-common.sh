# Shared by build-libcamera-vendor.sh (native, for the tests) and build-libcamera-cross.sh
# (aarch64, for the Raspberry Pi OS package): sourced, not run. Both scripts put this file's
# SHA256 in their cache stamps.

# lc_install_deps SCRIPT PACKAGE...: installs the missing Debian packages with apt-get when
# root; otherwise stops, naming them.
lc_install_deps() {
  local script=$1 p
  shift
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "$script: missing Debian packages: ${missing[*]} (run as root or install them)" >&2
    exit 1
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# lc_extract TARBALL WORK: a clean WORK/src from the tarball.
lc_extract() {
  local tarball=$1 work=$2
  # Meson checks Python modules with the first python3 on PATH: make it Debian's (a pyenv shim
  # would hide python3-jinja2/ply/yaml).
  export PATH="/usr/bin:/bin:$PATH"
  rm -rf "$work"
  mkdir -p "$work"
  tar -xzf "$tarball" -C "$work"
  mv "$work/libcamera-0.7.1" "$work/src"
  # A git archive has no version file: without one libcamera would take its version from
  # `git describe` of whatever repository encloses the build tree (posegraph's).
  echo "0.7.1+rpt20260429" >"$work/src/.tarball-version"
}

# lc_build WORK PREFIX MESON_OPTION...: configures WORK/src into WORK/build, builds only what is
# installed (libcamera and libcamera-base: not libipa, the apps' common library, ipa_verify or
# the ipu3 tools, which `ninja all` would build too) and installs it into PREFIX. buildtype
# plain: no optimisation, no debug info (compiles fastest; it is a test fixture or only linked
# against). werror off: it is not our code.
lc_build() {
  local work=$1 prefix=$2
  shift 2
  meson setup "$work/build" "$work/src" --prefix "$prefix" --buildtype=plain --wrap-mode=nodownload "$@" \
    -Dipas= -Dudev=disabled -Dv4l2=disabled -Dgstreamer=disabled \
    -Dcam=disabled -Dqcam=disabled -Dlc-compliance=disabled -Dtest=false -Ddocumentation=disabled \
    -Dpycamera=disabled -Dtracing=disabled -Drpi-awb-nn=disabled -Dsoftisp-gpu=disabled \
    -Dandroid=disabled -Dlibdw=disabled -Dlibunwind=disabled -Dwerror=false >"$work/meson-setup.log" 2>&1 \
    || { cat "$work/meson-setup.log" >&2; exit 1; }
  ninja -C "$work/build" -j"${POSEGRAPH_JOBS:-2}" src/libcamera/libcamera.so.0.7.1 >"$work/ninja.log" 2>&1 \
    || { tail -50 "$work/ninja.log" >&2; exit 1; }
  meson install -C "$work/build" --no-rebuild --quiet >>"$work/ninja.log" 2>&1 \
    || { tail -50 "$work/ninja.log" >&2; exit 1; }
}
