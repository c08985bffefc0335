#!/usr/bin/env bash
# Checks the man pages against the programs: every option that `posegraph --help`,
# `posegraph CMD --help` (for every command it lists) and `posegraphd --help` show must appear
# in posegraph(1) or posegraphd(8); and with groff installed, both pages render without a
# warning (groff -man -ww). Run by ctest (man_pages).
#   usage: check-man.sh POSEGRAPH POSEGRAPHD MAN_DIR [EMULATOR ARGS...]
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: $0 POSEGRAPH POSEGRAPHD MAN_DIR [EMULATOR...]" >&2; exit 2; }
cli=$1 daemon=$2 man_dir=$3
shift 3
emu=("$@")
status=0

# The page's text with roff's \- as -, one word per line.
page_words() { sed 's/\\-/-/g; s/\\f[BIRP]//g' "$1" | tr -s ' \t,()[]|' '\n'; }
# The long and short options a --help text shows.
options() { grep -oE '(^|[ ,[])--?[a-zA-Z][a-zA-Z-]*' | sed 's/^[ ,[]*//' | sort -u; }

check() {  # PAGE WHAT HELP-TEXT
  local page=$1 what=$2 help=$3 opt
  local words
  words=$(page_words "$page")
  while read -r opt; do
    [ -n "$opt" ] || continue
    if ! grep -qxF -- "$opt" <<<"$words"; then
      echo "check-man.sh: $page: option $opt of \`$what --help\` is not documented" >&2
      status=1
    fi
  done < <(options <<<"$help")
}

top=$("${emu[@]}" "$cli" --help)
check "$man_dir/posegraph.1" "posegraph" "$top"
commands=$(sed -n '/^Subcommands:/,$p' <<<"$top" | awk 'NR > 1 && NF { print $1 }')
[ -n "$commands" ] || { echo "check-man.sh: no subcommands in \`posegraph --help\`" >&2; exit 1; }
sections=$(sed -n 's/\\-/-/g; /^\.SS /p' "$man_dir/posegraph.1")
for c in $commands; do
  if ! grep -qE "^\.SS \"?$c( |\"|$)" <<<"$sections"; then
    echo "check-man.sh: $man_dir/posegraph.1: command $c has no section" >&2
    status=1
  fi
  check "$man_dir/posegraph.1" "posegraph $c" "$("${emu[@]}" "$cli" "$c" --help)"
done
check "$man_dir/posegraphd.8" "posegraphd" "$("${emu[@]}" "$daemon" --help)"

if command -v groff >/dev/null; then
  for page in "$man_dir/posegraph.1" "$man_dir/posegraphd.8"; do
    out=$(groff -man -Tutf8 -ww -z "$page" 2>&1 || true)
    if [ -n "$out" ]; then
      echo "check-man.sh: $page: groff warns:" >&2
      echo "$out" >&2
      status=1
    fi
  done
else
  echo "check-man.sh: groff not installed: rendering not checked"
fi
[ $status -eq 0 ] && echo "check-man.sh: posegraph.1 and posegraphd.8 cover every option"
exit $status
