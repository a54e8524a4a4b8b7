#!/usr/bin/env bash
# Do two `rampart` binaries give the same SDP results? For every .dat-s file in a folder
# (default: $RAMPART_SDPLIB_DIR, else the SDPLIB folder the build uses by default, read in
# place), runs
#   BINARY sdp FILE --json --verbose [EXTRA ARGS]
# with both binaries and compares everything except timings: the JSON summary without its
# *_seconds keys, and the per-iteration log on stderr without its seconds column. Objectives
# and residuals are printed with 17 significant digits, so "same" means the same doubles.
#
#   tools/sdp_same_results.sh BASELINE_RAMPART CANDIDATE_RAMPART [--dir DIR] [-- EXTRA ARGS]
#
# Prints one line per problem (status, iterations, both wall times) and exit 0 when every
# problem matches, 1 when one differs (the diff is printed), 2 on bad arguments. A
# refactoring check, not a test: it takes about a minute on SDPLIB (two full solves each).
set -uo pipefail
usage() {
  echo "usage: $0 BASELINE_RAMPART CANDIDATE_RAMPART [--dir DIR] [-- EXTRA ARGS]" >&2
  exit 2
}
[[ $# -ge 2 ]] || usage
base=$1 cand=$2
shift 2
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dir="${RAMPART_SDPLIB_DIR:-$here/../shared/sdplib}"
extra=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --dir) [[ $# -ge 2 ]] || usage; dir=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) usage ;;
  esac
done
for b in "$base" "$cand"; do
  [[ -x $b ]] || { echo "$0: $b: expected an executable rampart binary" >&2; exit 2; }
done
command -v jq > /dev/null || { echo "$0: jq is required (Debian package jq)" >&2; exit 2; }
shopt -s nullglob
files=("$dir"/*.dat-s)
[[ ${#files[@]} -gt 0 ]] || { echo "$0: $dir: expected .dat-s files, found none" >&2; exit 2; }
scratch=$(mktemp -d "${TMPDIR:-/tmp}/rampart_sdp_same_XXXXXX")
trap 'rm -rf "$scratch"' EXIT

# run BINARY FILE OUT: the comparable output in OUT, the wall seconds on stdout.
run() {
  local t0 t1
  t0=$(date +%s.%N)
  "$1" sdp "$2" --json --verbose "${extra[@]}" > "$3.json" 2> "$3.log"
  echo "exit $?" > "$3.exit"
  t1=$(date +%s.%N)
  {
    cat "$3.exit"
    jq -S 'with_entries(select(.key | endswith("_seconds") | not))' "$3.json"
    # Log rows: iteration number first, wall seconds last.
    awk '$1 ~ /^[0-9]+$/ && NF == 11 { NF = 10 } { print }' "$3.log"
  } > "$3"
  echo "$t1 - $t0" | bc
}

differ=0
total_base=0 total_cand=0
for f in "${files[@]}"; do
  name=$(basename "$f" .dat-s)
  tb=$(run "$base" "$f" "$scratch/$name.base")
  tc=$(run "$cand" "$f" "$scratch/$name.cand")
  total_base=$(echo "$total_base + $tb" | bc)
  total_cand=$(echo "$total_cand + $tc" | bc)
  summary=$(jq -r '"\(.status) \(.iterations) iterations"' "$scratch/$name.cand.json" 2> /dev/null)
  if cmp -s "$scratch/$name.base" "$scratch/$name.cand"; then
    printf '%-10s same       %-40s %7.3f s  %7.3f s\n' "$name" "$summary" "$tb" "$tc"
  else
    printf '%-10s DIFFERENT  %-40s %7.3f s  %7.3f s\n' "$name" "$summary" "$tb" "$tc"
    diff "$scratch/$name.base" "$scratch/$name.cand" | head -20
    differ=1
  fi
done
printf '%d problems, %s; wall seconds baseline %.3f, candidate %.3f\n' "${#files[@]}" \
  "$([[ $differ == 0 ]] && echo "all the same" || echo "SOME DIFFER")" "$total_base" "$total_cand"
exit $differ
