#!/usr/bin/env bash
# Issue 9's held-out evaluation: a graph without the held-out subjects (02, 07, 08, 09) and the
# tuning clips (06_01, 06_10, 06_14), at the default build settings (node threshold 0.25 m, the
# 16 nearest neighbours plus temporal edges), cached under build/; then `posegraph eval` on the
# held-out clips rendered as another person (--girth 1.15 --limbs 0.93 --colours 7) in three
# conditions: as recorded, starting facing away (--heading 180) and turning round mid-clip
# (--turn 180). Prints one table: subject, condition, path mm, oracle mm, single node mm,
# path/oracle, heading wrong %, the blended output (TrackerOptions::blend) and on how many clips it is
# worse than the single node, and the clips where the path is worse than the single node.
#
#   scripts/heldout-eval.sh [--tuning] [--trace] [--table-only] [--posegraph BIN] [--out DIR] [-- EVAL OPTIONS]
#
# --tuning: the tuning split instead (06_01, 06_10, 06_14 rendered as a third person,
# --girth 0.9 --limbs 1.05 --colours 3). Choose weights and thresholds there, never on the
# held-out rows. Extra options after `--` go to every eval run (e.g. `-- --facing 0`).
# --trace: also write each run's per-frame CSV (eval --trace) to DIR; --table-only: print the
# table from DIR's last run without running eval again.
# Data: $POSEGRAPH_MOCAP_DIR, else ../shared/mocap/train beside the checkout. Per-run outputs
# (eval tables, traces with --trace) are kept in DIR (default build/heldout/run).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/cli/posegraph"
out=""
split=heldout
trace=0
run=1
extra=()
while (($#)); do
  case "$1" in
    --tuning) split=tuning ;;
    --posegraph) bin="$2"; shift ;;
    --out) out="$2"; shift ;;
    --trace) trace=1 ;;
    --table-only) run=0 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "heldout-eval.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
mocap="${POSEGRAPH_MOCAP_DIR:-$root/../shared/mocap/train}"
[[ -d "$mocap" ]] || { echo "heldout-eval.sh: no motion capture at $mocap (set POSEGRAPH_MOCAP_DIR)" >&2; exit 2; }
[[ -x "$bin" ]] || { echo "heldout-eval.sh: no $bin (cmake --build build --target posegraph)" >&2; exit 2; }
out="${out:-$root/build/heldout/run}"
mkdir -p "$root/build/heldout" "$out"

# The graph: built when missing (delete it after changing the data or the graph format).
graph="$root/build/heldout/heldout-0.25-k16.pgraph"
excl=(--exclude '02_*' --exclude '07_*' --exclude '08_*' --exclude '09_*'
      --exclude '06_01*' --exclude '06_10*' --exclude '06_14*')
if [[ ! -s "$graph" ]]; then
  echo "building $graph (once; under a minute)" >&2
  nice "$bin" build --bvh "$mocap" "${excl[@]}" --out "$graph.tmp" >&2
  mv "$graph.tmp" "$graph"
fi

if [[ $split == heldout ]]; then
  clips=(02_01 02_02 02_03 02_05 07_01 07_04 07_12 08_01 08_04 08_07 09_01 09_05 09_10 09_12)
  person=(--girth 1.15 --limbs 0.93 --colours 7)
else
  clips=(06_01 06_10 06_14)
  person=(--girth 0.9 --limbs 1.05 --colours 3)
fi
files=()
for c in "${clips[@]}"; do files+=("$mocap/$c.bvh"); done

declare -A cond=([recorded]="" [away]="--heading 180" [turn]="--turn 180")
if ((run)); then
for c in recorded away turn; do
  tr=()
  ((trace)) && tr=(--trace "$out/$split-$c.csv")
  # shellcheck disable=SC2086
  nice "$bin" eval --graph "$graph" --bvh "${files[@]}" --no-full "${person[@]}" ${cond[$c]} "${tr[@]}" "${extra[@]}" \
    >"$out/$split-$c.txt" 2>"$out/$split-$c.log"
done
fi

# One row per subject and condition, frame-weighted as eval's overall row; then the totals.
awk '
  FNR == 1 { c = FILENAME; sub(/.*-/, "", c); sub(/\.txt$/, "", c); conds[++nc] = c; next }
  $1 == "overall" { next }
  {
    s = substr($1, 1, 2); f = $2
    key = s SUBSEP c
    if (!(key in fr)) { if (!(s in seen)) { seen[s] = 1; subj[++ns] = s } }
    fr[key] += f; p[key] += $3 * f; o[key] += $6 * f; sg[key] += $7 * f; bl[key] += $12 * f
    hw = $10; sub(/%/, "", hw); h[key] += hw * f / 100
    if ($3 > $7) worse[key] = worse[key] " " $1
    n[key]++; if ($3 > $7) nw[key]++; if ($12 > $7) { nbw[key]++; nbw["all" SUBSEP c]++ }
    T = "all" SUBSEP c; fr[T] += f; p[T] += $3 * f; o[T] += $6 * f; sg[T] += $7 * f; h[T] += hw * f / 100; bl[T] += $12 * f
    n[T]++; if ($3 > $7) nw[T]++
  }
  END {
    printf "%-7s %-9s %6s %8s %8s %8s %8s %7s %8s %8s  %s\n", "subject", "condition", "frames", "path_mm", "oracle", "single",
           "path/orc", "head!%", "blend_mm", "bl>single", "path>single"
    subj[++ns] = "all"
    for (i = 1; i <= ns; ++i) for (j = 1; j <= nc; ++j) {
      k = subj[i] SUBSEP conds[j]; if (!(k in fr)) continue
      printf "%-7s %-9s %6d %8.1f %8.1f %8.1f %8.2f %6.1f%% %8.1f %6d/%d  %d/%d%s\n", subj[i], conds[j], fr[k], p[k] / fr[k],
             o[k] / fr[k], sg[k] / fr[k], p[k] / o[k], 100 * h[k] / fr[k], bl[k] / fr[k], nbw[k], n[k], nw[k], n[k], worse[k]
    }
  }' "$out/$split-recorded.txt" "$out/$split-away.txt" "$out/$split-turn.txt"
