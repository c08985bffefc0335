#!/usr/bin/env bash
# Instructions per frame of the per-frame pipeline (FramePipeline::process, 640x480 BGR frame to
# pose) natively (x86-64, callgrind) and for aarch64 (cross-built, counted under qemu-aarch64
# with a small TCG plugin), the native time per frame, and the frames-per-second estimate for a
# Cortex-A72 at 1.5 GHz that docs/arm-performance.md explains.
#
#   scripts/count-instructions.sh [--frames N] [--lag L] [--runs R] [--dir DIR]
#
#   --frames N  frames per counted run (default 300); per frame = (count(N) - count(0)) / N
#   --lag L     tracker look-ahead (default 12, the daemon's default)
#   --runs R    timed native runs, the median is reported (default 5)
#   --dir DIR   work directory (default build-armperf): a native CMake build of bench_frames,
#               the graph and frames (data/), the aarch64 objects and binary (aarch64/)
#
# Needs: cmake, ninja, valgrind, g++, aarch64-linux-gnu-g++ and qemu-aarch64 (on Debian:
# apt-get install valgrind crossbuild-essential-arm64 qemu-user), libtomlplusplus-dev (its
# headers are used header-only for the static aarch64 binary).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD

FRAMES=300 LAG=12 RUNS=5 DIR=build-armperf
while [ $# -gt 0 ]; do
  case $1 in
    --frames) FRAMES=$2; shift 2 ;;
    --lag) LAG=$2; shift 2 ;;
    --runs) RUNS=$2; shift 2 ;;
    --dir) DIR=$2; shift 2 ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "count-instructions: unknown argument $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd)
DATA=$DIR/data A64=$DIR/aarch64
mkdir -p "$DATA" "$A64/obj" "$A64/inc"
log() { printf '== %s\n' "$*" >&2; }
need() {
  command -v "$1" >/dev/null || { echo "count-instructions: $1 not found ($2)" >&2; exit 1; }
}
need cmake "apt-get install cmake"
need ninja "apt-get install ninja-build"
need valgrind "apt-get install valgrind"
need aarch64-linux-gnu-g++ "apt-get install crossbuild-essential-arm64"
need qemu-aarch64 "apt-get install qemu-user"
need gcc "apt-get install gcc"
[ -f /usr/include/toml++/toml.h ] || { echo "count-instructions: toml++ headers missing (apt-get install libtomlplusplus-dev)" >&2; exit 1; }

# ---- 1. Native build (CMake, the project's flags, RelWithDebInfo = -O2; -O3 for the matcher) ----
log "native build: $DIR"
if [ ! -f "$DIR/build.ninja" ]; then
  cmake -S "$SRC" -B "$DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOSEGRAPH_BUILD_TESTS=OFF >/dev/null
fi
cmake --build "$DIR" --target bench_frames >/dev/null
NATIVE=$DIR/bench/bench_frames

# ---- 2. Data: a ~1,400-node graph and the test frames ----
GRAPH=$DATA/graph.pgraph RAW=$DATA/frames.raw
FRAME_BYTES=921600
have=0
[ -f "$RAW" ] && have=$(( $(stat -c %s "$RAW") / FRAME_BYTES ))
if [ ! -f "$GRAPH" ] || [ "$have" -lt "$FRAMES" ]; then
  log "making the graph and $FRAMES frames"
  "$NATIVE" --make "$GRAPH" "$RAW" "$FRAMES" >&2
fi

# ---- 3. Native instruction counts (callgrind: total Ir, user space, the whole process) ----
ir_native() {  # KERNEL N -> Ir
  POSEGRAPH_MATCHER_KERNEL=$1 valgrind --tool=callgrind --callgrind-out-file=/dev/null \
    "$NATIVE" "$GRAPH" "$RAW" "$2" --lag "$LAG" 2>"$DIR/cg.err" >"$DIR/cg.out" ||
    { cat "$DIR/cg.err" >&2; exit 1; }
  grep -q "frames $2," "$DIR/cg.out" || { cat "$DIR/cg.out" "$DIR/cg.err" >&2; exit 1; }
  sed -n 's/.*checksum \([0-9a-f]*\).*/\1/p' "$DIR/cg.out" >"$DIR/last.sum"
  sed -n 's/.*kernel \([a-z0-9_]*\),.*/\1/p' "$DIR/cg.out" >"$DIR/last.kernel"
  sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$DIR/cg.err"
}

# ---- 4. aarch64: static cross build with the same flags as algo/CMakeLists.txt ----
log "aarch64 cross build: $A64"
ln -sfn /usr/include/toml++ "$A64/inc/toml++"  # header-only (TOML_HEADER_ONLY=1): no libtomlplusplus.a
cross_build() {  # OUT EXTRA_FLAGS_FOR_MATCHER
  local out=$1 extra=$2 objdir=$A64/obj$3
  if [ -f "$out" ] && [ -z "$(find "$SRC/algo" "$SRC/bench/bench_frames.cpp" "$0" -newer "$out" -print -quit)" ]; then
    return 0  # up to date
  fi
  mkdir -p "$objdir"
  for s in "$SRC"/algo/*/*.cpp "$SRC"/bench/bench_frames.cpp; do
    local b opt=-O2 more=""
    b=$(basename "$s" .cpp)
    case $b in matcher|simd_*) opt=-O3 ;; esac
    [ "$b" = matcher ] && more=$extra
    printf '%s\0' "aarch64-linux-gnu-g++ -std=c++20 $opt -DNDEBUG -ffp-contract=off $more -I$SRC -isystem $A64/inc -DTOML_HEADER_ONLY=1 -c $s -o $objdir/$b.o"
  done | xargs -0 -P"$(nproc)" -n1 sh -c 'eval "$0"'
  aarch64-linux-gnu-g++ -static -pthread -o "$out" "$objdir"/*.o
}
A64BIN=$A64/bench_frames_aarch64
cross_build "$A64BIN" "" ""
# The "scalar" kernel is auto-vectorised at -O3 (NEON umull/uaddw); this variant shows the
# matcher without any SIMD.
A64NOVEC=$A64/bench_frames_aarch64_novec
cross_build "$A64NOVEC" "-fno-tree-vectorize" "-novec"

# ---- 5. The QEMU plugin, checked on a loop of known length ----
PLUGIN=$A64/libinsncount.so
gcc -shared -fPIC -O2 -Wall -Wextra -o "$PLUGIN" "$SRC/scripts/qemu-insn-count.c"
cat >"$A64/loop.S" <<'EOF'
.global _start
_start:
  mov x0, #1000
1: subs x0, x0, #1
  b.ne 1b
  mov x0, #0
  mov x8, #93
  svc #0
EOF
aarch64-linux-gnu-gcc -nostdlib -static -o "$A64/loop" "$A64/loop.S"
loop=$(qemu-aarch64 -plugin "$PLUGIN" -d plugin "$A64/loop" 2>&1 | sed -n 's/^insns: //p')
[ "$loop" = 2004 ] || { echo "count-instructions: the plugin counted $loop instructions of 2004" >&2; exit 1; }

# -cpu cortex-a72: the guest sees an A72's ID registers and HWCAPs (no SVE, no dot product), so
# glibc's ifuncs pick what they would pick on the board.
ir_qemu() {  # BINARY KERNEL N -> instructions
  POSEGRAPH_MATCHER_KERNEL=$2 qemu-aarch64 -cpu cortex-a72 -plugin "$PLUGIN" -d plugin \
    "$1" "$GRAPH" "$RAW" "$3" --lag "$LAG" 2>"$DIR/q.err" >"$DIR/q.out" || { cat "$DIR/q.err" >&2; exit 1; }
  grep -q "frames $3," "$DIR/q.out" || { cat "$DIR/q.out" "$DIR/q.err" >&2; exit 1; }
  sed -n 's/.*checksum \([0-9a-f]*\).*/\1/p' "$DIR/q.out" >"$DIR/last.sum"
  sed -n 's/.*kernel \([a-z0-9_]*\),.*/\1/p' "$DIR/q.out" >"$DIR/last.kernel"
  sed -n 's/^insns: //p' "$DIR/q.err"
}

# ---- Counting ----
ROWS=() SUMS=()
row() {  # LABEL BASE COUNT
  local per
  per=$(( ($3 - $2) / FRAMES ))
  ROWS+=("$(printf '%-34s %-8s %12s %14s %14s' "$1" "$(cat "$DIR/last.kernel")" "$per" "$2" "$3")")
  SUMS+=("$(cat "$DIR/last.sum")")
}
log "callgrind, x86-64 (default kernel, then scalar)"
b=$(ir_native "" 0); c=$(ir_native "" "$FRAMES"); row "x86-64 native, default kernel" "$b" "$c"
NATIVE_DEFAULT_PER=$(( (c - b) / FRAMES )) NATIVE_KERNEL=$(cat "$DIR/last.kernel")
b=$(ir_native scalar 0); c=$(ir_native scalar "$FRAMES"); row "x86-64 native, scalar" "$b" "$c"
log "qemu-aarch64 -cpu cortex-a72 (neon, scalar, scalar without auto-vectorisation)"
b=$(ir_qemu "$A64BIN" "" 0); c=$(ir_qemu "$A64BIN" "" "$FRAMES"); row "aarch64 (qemu), NEON" "$b" "$c"
A64_PER=$(( (c - b) / FRAMES ))
b=$(ir_qemu "$A64BIN" scalar 0); c=$(ir_qemu "$A64BIN" scalar "$FRAMES"); row "aarch64 (qemu), scalar" "$b" "$c"
A64_SCALAR_PER=$(( (c - b) / FRAMES ))
b=$(ir_qemu "$A64NOVEC" scalar 0); c=$(ir_qemu "$A64NOVEC" scalar "$FRAMES")
row "aarch64 (qemu), scalar, no autovec" "$b" "$c"

# ---- 6. Native time per frame and the native IPC cross-check ----
# perf's cycle counter is often unavailable in a VM (it is here); so the core clock is measured
# just before every timed run with a chain of dependent adds (one per cycle on any x86-64 core
# of the last 15 years), which follows turbo and load. The nominal /proc/cpuinfo clock is shown
# for reference only.
cat >"$DIR/clock.c" <<'EOF'
#include <stdio.h>
#include <time.h>
int main(void) {  /* GHz: 4 dependent adds (4 cycles) per iteration, best of 5 */
  const long iters = 50000000;
  double best = 1e9;
  for (int r = 0; r < 5; ++r) {
    long x = 0, n = iters;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    __asm__ volatile("1:\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tdec %1\n\tjnz 1b" : "+r"(x), "+r"(n));
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double s = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    if (s < best) best = s;
  }
  printf("%.3f\n", 4.0 * (double)iters / best / 1e9);
  return 0;
}
EOF
CLOCK=""
if [ "$(uname -m)" = x86_64 ] && gcc -O2 -o "$DIR/clock" "$DIR/clock.c"; then CLOCK=$DIR/clock; fi
PERF=no
if perf stat -x, -e cycles,instructions true 2>&1 | grep -q '^[0-9][0-9]*,,cycles'; then PERF=yes; fi

log "timing natively ($RUNS runs of $FRAMES frames and of 0)"
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
loop_ms=() wall_ms=() ghz=() mcyc=()
for ((r = 0; r < RUNS; ++r)); do
  g=""
  [ -n "$CLOCK" ] && g=$("$CLOCK")
  t0=$(date +%s%N); "$NATIVE" "$GRAPH" "$RAW" 0 --lag "$LAG" >/dev/null; t1=$(date +%s%N)
  "$NATIVE" "$GRAPH" "$RAW" "$FRAMES" --lag "$LAG" >"$DIR/t.out"; t2=$(date +%s%N)
  ms=$(sed -n 's/.*(\([0-9.]*\) ms\/frame).*/\1/p' "$DIR/t.out")
  loop_ms+=("$ms")
  wall_ms+=("$(awk -v a="$((t1 - t0))" -v b="$((t2 - t1))" -v n="$FRAMES" 'BEGIN { printf "%.3f", (b - a) / 1e6 / n }')")
  if [ -n "$g" ]; then ghz+=("$g"); mcyc+=("$(awk -v m="$ms" -v g="$g" 'BEGIN { printf "%.4f", m * g }')"); fi
done
LOOP_MS=$(printf '%s\n' "${loop_ms[@]}" | median)
WALL_MS=$(printf '%s\n' "${wall_ms[@]}" | median)
GHZ_NOMINAL=$(awk -F: '/^cpu MHz/ { printf "%.3f", $2 / 1000; exit }' /proc/cpuinfo)
if [ ${#mcyc[@]} -gt 0 ]; then
  GHZ=$(printf '%s\n' "${ghz[@]}" | median) MCYC=$(printf '%s\n' "${mcyc[@]}" | median) CLOCK_SRC="measured"
else
  GHZ=$GHZ_NOMINAL MCYC=$(awk -v m="$LOOP_MS" -v g="$GHZ" 'BEGIN { printf "%.4f", m * g }') CLOCK_SRC="nominal"
fi

# ---- Report ----
echo
echo "Instructions per frame: (count with $FRAMES frames - count with 0) / $FRAMES, lag $LAG"
printf '%-34s %-8s %12s %14s %14s\n' "build / counter" "kernel" "per frame" "0 frames" "$FRAMES frames"
printf '%s\n' "${ROWS[@]}"
uniq_sums=$(printf '%s\n' "${SUMS[@]}" | sort -u | wc -l)
echo "checksums of the committed nodes: ${SUMS[0]}$( [ "$uniq_sums" = 1 ] && echo " (identical in every run)" || echo " -- DIFFER: ${SUMS[*]}")"
echo
echo "Native ($(awk -F: '/^model name/ { sub(/^ */, "", $2); print $2; exit }' /proc/cpuinfo), $NATIVE_KERNEL), median of $RUNS runs:"
echo "  ${LOOP_MS} ms/frame in the processing loop (wall clock of the N=$FRAMES run minus the N=0 run:" \
     "${WALL_MS} ms/frame, which includes reading $((FRAMES * FRAME_BYTES / 1000000)) MB of frames)"
awk -v i="$NATIVE_DEFAULT_PER" -v mc="$MCYC" -v g="$GHZ" -v s="$CLOCK_SRC" -v gn="$GHZ_NOMINAL" -v perf="$PERF" 'BEGIN {
  printf "  clock %.2f GHz (%s; nominal %.2f GHz; perf cycle counter available: %s)\n", g, s, gn, perf
  printf "  %.2f M cycles/frame -> native IPC %.2f (at the nominal clock it would read %.2f)\n", mc, i / (mc * 1e6), i / (mc / g * gn * 1e6) }'
echo
echo "Cortex-A72 @ 1.5 GHz estimate from the aarch64 NEON count ($A64_PER instructions/frame):"
for ipc in 0.5 0.8 1.0 1.25 1.5; do
  awk -v i="$A64_PER" -v s="$A64_SCALAR_PER" -v ipc="$ipc" 'BEGIN {
    t = i / (ipc * 1.5e9); ts = s / (ipc * 1.5e9);
    printf "  IPC %-4s  %5.2f ms/frame  %4.0f fps   (scalar kernel: %5.2f ms, %4.0f fps)\n", ipc, t * 1e3, 1 / t, ts * 1e3, 1 / ts }'
done
echo "Cross-check from the native cycles/frame, if an A72 needs 1.6x-2.4x the cycles of this core for the same work:"
for r in 1.6 2.0 2.4; do
  awk -v mc="$MCYC" -v r="$r" -v i="$A64_PER" 'BEGIN {
    c = mc * 1e6 * r; printf "  %sx  %5.2f M cycles  %5.2f ms/frame  %4.0f fps  (A72 IPC %.2f)\n", r, c / 1e6, c / 1.5e6, 1.5e9 / c, i / c }'
done
