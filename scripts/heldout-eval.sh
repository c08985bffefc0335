#!/usr/bin/env bash
# Issue 9's held-out evaluation: a graph without the held-out subjects (02, 07, 08, 09) and the
# tuning clips (06_01, 06_06, 06_10, 06_11, 06_14, 01_01), at the default build settings (node
# threshold 0.25 m, the 16 nearest neighbours plus temporal edges), cached under build/; then `posegraph eval` on the
# held-out clips rendered as another person (--girth 1.15 --limbs 0.93 --colours 7) in three
# conditions: as recorded, starting facing away (--heading 180) and turning round mid-clip
# (--turn 180). Prints one table: subject, condition, path mm, oracle mm, single node mm,
# path/oracle, heading wrong %, the blended output (TrackerOptions::blend) and on how many clips it is
# worse than the single node, and the clips where the path is worse than the single node.
#
#   scripts/heldout-eval.sh [--tuning] [--trace] [--table-only] [--posegraph BIN] [--graph FILE] [--out DIR] [-- EVAL OPTIONS]
#
# --tuning: the tuning split instead (06_01, 06_06, 06_10, 06_11, 06_14, 01_01), rendered as two
# more people, c3 (--girth 0.9 --limbs 1.05 --colours 3) and c5 (--girth 1.05 --limbs 0.97
# --colours 5; c5's colours make more heading errors); rows per subject and person ("06/c3").
# Choose weights and thresholds there, never on the held-out rows. The clips were picked by their
# MANIFEST descriptions for what makes the heading hard: walking (06_01), backward dribble
# (06_06), 90-degree left and right turns (06_10, 06_11), crossover dribble and shooting (06_14),
# forward jumps and turning round (01_01).
# Extra options after `--` go to every eval run (e.g. `-- --facing 0`). --graph: evaluate this graph
# instead of the cached default one (it must leave out the same clips, e.g. a variant built with
# the same --exclude patterns and other build options).
# --trace: also write each run's per-frame CSV (eval --trace) to DIR; --table-only: print the
# table from DIR's last run without running eval again.
# Data: $POSEGRAPH_MOCAP_DIR, else ../shared/mocap/train beside the checkout. Per-run outputs
# (eval tables, traces with --trace) are kept in DIR (default build/heldout/run).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/cli/posegraph"
out=""
graph=""
split=heldout
trace=0
run=1
extra=()
while (($#)); do
  case "$1" in
    --tuning) split=tuning ;;
    --posegraph) bin="$2"; shift ;;
    --out) out="$2"; shift ;;
    --graph) graph="$2"; shift ;;
    --trace) trace=1 ;;
    --table-only) run=0 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,26p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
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
excl=(--exclude '02_*' --exclude '07_*' --exclude '08_*' --exclude '09_*'
      --exclude '06_01*' --exclude '06_06*' --exclude '06_10*' --exclude '06_11*' --exclude '06_14*'
      --exclude '01_01*')
if [[ -n "$graph" ]]; then
  [[ -s "$graph" ]] || { echo "heldout-eval.sh: no graph $graph" >&2; exit 2; }
else
  graph="$root/build/heldout/heldout-0.25-k16.pgraph"
  if [[ ! -s "$graph" ]]; then
    echo "building $graph (once; under a minute)" >&2
    nice "$bin" build --bvh "$mocap" "${excl[@]}" --out "$graph.tmp" >&2
    mv "$graph.tmp" "$graph"
  fi
fi

# Each person: a name for the table's rows ("" for the held-out one) and the render options.
if [[ $split == heldout ]]; then
  clips=(02_01 02_02 02_03 02_05 07_01 07_04 07_12 08_01 08_04 08_07 09_01 09_05 09_10 09_12)
  names=("")
  persons=("--girth 1.15 --limbs 0.93 --colours 7")
else
  clips=(06_01 06_06 06_10 06_11 06_14 01_01)
  names=(c3 c5)
  persons=("--girth 0.9 --limbs 1.05 --colours 3" "--girth 1.05 --limbs 0.97 --colours 5")
fi
files=()
for c in "${clips[@]}"; do files+=("$mocap/$c.bvh"); done

declare -A cond=([recorded]="" [away]="--heading 180" [turn]="--turn 180")
tables=()
for i in "${!persons[@]}"; do
  base="$split${names[$i]:+.${names[$i]}}"
  for c in recorded away turn; do
    tables+=("$out/$base-$c.txt")
    ((run)) || continue
    tr=()
    ((trace)) && tr=(--trace "$out/$base-$c.csv")
    # shellcheck disable=SC2086
    nice "$bin" eval --graph "$graph" --bvh "${files[@]}" --no-full ${persons[$i]} ${cond[$c]} "${tr[@]}" "${extra[@]}" \
      >"$out/$base-$c.txt" 2>"$out/$base-$c.log"
  done
done

# One row per subject (and person, as subject/name) and condition, frame-weighted as eval's
# overall row; then the totals per person and, with two people, over both.
awk '
  FNR == 1 {
    c = FILENAME; sub(/.*\//, "", c); sub(/\.txt$/, "", c)
    who = c; sub(/-[^-]*$/, "", who); sub(/^[^.]*/, "", who); sub(/^\./, "/", who)
    sub(/.*-/, "", c); if (!(c in cseen)) { cseen[c] = 1; conds[++nc] = c }
    if (!(who in wseen)) { wseen[who] = 1; whos[++nwho] = who }
    next
  }
  $1 == "overall" { next }
  {
    s = substr($1, 1, 2) who; f = $2
    key = s SUBSEP c
    if (!(s in seen)) { seen[s] = 1; subj[++ns] = s }
    hw = $10; sub(/%/, "", hw)
    split(key SUBSEP "all" who SUBSEP c SUBSEP "all" SUBSEP c, ks, SUBSEP)
    for (t = 1; t <= (who == "" ? 3 : 5); t += 2) {
      K = ks[t] SUBSEP ks[t + 1]
      fr[K] += f; p[K] += $3 * f; o[K] += $6 * f; sg[K] += $7 * f; h[K] += hw * f / 100; bl[K] += $12 * f
      n[K]++; if ($3 > $7) { nw[K]++; if (t == 1) worse[K] = worse[K] " " $1 }; if ($12 > $7) nbw[K]++
    }
  }
  END {
    printf "%-7s %-9s %6s %8s %8s %8s %8s %7s %8s %8s  %s\n", "subject", "condition", "frames", "path_mm", "oracle", "single",
           "path/orc", "head!%", "blend_mm", "bl>single", "path>single"
    for (w = 1; w <= nwho; ++w) subj[++ns] = "all" whos[w]
    if (nwho > 1) subj[++ns] = "all"
    for (i = 1; i <= ns; ++i) for (j = 1; j <= nc; ++j) {
      k = subj[i] SUBSEP conds[j]; if (!(k in fr)) continue
      printf "%-7s %-9s %6d %8.1f %8.1f %8.1f %8.2f %6.1f%% %8.1f %6d/%d  %d/%d%s\n", subj[i], conds[j], fr[k], p[k] / fr[k],
             o[k] / fr[k], sg[k] / fr[k], p[k] / o[k], 100 * h[k] / fr[k], bl[k] / fr[k], nbw[k], n[k], nw[k], n[k], worse[k]
    }
  }' "${tables[@]}"
