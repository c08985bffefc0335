#!/usr/bin/env bash
# scripts/fuzz.sh [SECONDS] [TARGET...]: builds the libFuzzer targets of tests/fuzz with
# clang-14, ASan and UBSan (in build-fuzz/, or $POSEGRAPH_FUZZ_BUILD) and runs each for SECONDS
# (default 30) from the committed seed corpus and dictionary. Fails on any finding (crash,
# sanitizer report, leak, timeout, out-of-memory); the input that found it is kept in
# BUILD/artifacts/. New corpus entries go to BUILD/corpus/, never into the source tree.
# Prints one line per target: executions, seconds, corpus size.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-30}
shift || true
dir=${POSEGRAPH_FUZZ_BUILD:-build-fuzz}
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_bvh fuzz_graph fuzz_graph_sealed fuzz_camera fuzz_daemon_config
                                     fuzz_segment fuzz_modbus)
for tool in clang++-14 cmake ninja; do
  command -v "$tool" >/dev/null || { echo "fuzz.sh: $tool not found (run scripts/install-deps.sh)" >&2; exit 1; }
done
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
CXX=clang++-14 cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOSEGRAPH_FUZZ=ON \
  -DPOSEGRAPH_BUILD_TESTS=OFF -DPOSEGRAPH_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
cmake --build "$dir" -j"$(nproc)" --target "${targets[@]}"

# target -> seed corpus, dictionary, longest input
spec() {
  case $1 in
    fuzz_bvh) echo "bvh bvh.dict 16384" ;;
    fuzz_graph | fuzz_graph_sealed) echo "graph graph.dict 8192" ;;
    fuzz_camera) echo "camera toml.dict 16384" ;;
    fuzz_daemon_config) echo "daemon_config toml.dict 16384" ;;
    fuzz_segment) echo "segment - 8192" ;;
    fuzz_modbus) echo "modbus modbus.dict 300" ;;
    *) echo "fuzz.sh: unknown target $1" >&2; return 1 ;;
  esac
}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=0
mkdir -p "$dir/artifacts"
for t in "${targets[@]}"; do
  read -r seeds dict maxlen < <(spec "$t")
  work="$dir/corpus/$t"
  mkdir -p "$work"
  args=(-max_total_time="$secs" -timeout=25 -rss_limit_mb=2048 -max_len="$maxlen" -print_final_stats=1
        -artifact_prefix="$dir/artifacts/$t-")
  [ "$dict" = - ] || args+=(-dict="tests/fuzz/$dict")
  log="$dir/$t.log"
  if "$dir/tests/fuzz/$t" "${args[@]}" "$work" "tests/fuzz/corpus/$seeds" >"$log" 2>&1; then
    status=ok
  else
    status=FAILED
    failed=1
    grep -E "ERROR|SUMMARY|runtime error|Test unit written" "$log" | head -20 >&2 || true
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  echo "fuzz.sh: $t: $status, ${execs:-?} executions in ${secs} s, corpus $(ls "$work" | wc -l) files (log $log)"
done
exit $failed
