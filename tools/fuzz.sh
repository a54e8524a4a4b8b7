#!/usr/bin/env bash
# A longer fuzzing run (docs/reliability.md, "Fuzzing") in the sanitizer build
# (build-san/, tools/sanitize.sh): builds the harness and runs its CTest entry fuzz.NAME,
# niced, until it has made RUNS executions or spent SECONDS seconds, whichever is first.
#   bash tools/fuzz.sh HARNESS|all [SECONDS] [RUNS]     defaults: 600 s, 1000000 runs
# HARNESS is one of tests/fuzz/*_fuzz.cc without _fuzz.cc (all: each in turn). New inputs
# go to build-san/tests/fuzz/NAME/corpus, a finding to build-san/tests/fuzz/NAME/crash-*
# (or leak-*, timeout-*, oom-*); the log, build-san/tests/fuzz/NAME.log, ends with the
# executions made (stat::number_of_executed_units) and their rate. Exit 1 on a finding.
# The next tools/sanitize.sh puts the CTest entries back to 5 s.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_SAN_BUILD_DIR:-$here/build-san}"
[ $# -ge 1 ] || { sed -n '2,10p' "$0"; exit 2; }
harnesses=("$1")
if [ "$1" = all ]; then
  harnesses=()
  for f in "$here"/tests/fuzz/*_fuzz.cc; do harnesses+=("$(basename "$f" _fuzz.cc)"); done
fi
RAMPART_FUZZ_SECONDS="${2:-600}" RAMPART_FUZZ_RUNS="${3:-1000000}" bash "$here/tools/sanitize.sh" --configure
status=0
for n in "${harnesses[@]}"; do
  nice cmake --build "$build" -j "${RAMPART_JOBS:-$(nproc)}" --target "rampart_${n}_fuzz"
  log="$build/tests/fuzz/$n.log"
  echo "fuzz: $n (${3:-1000000} runs or ${2:-600} s), log $log"
  if ! (cd "$build" && nice ctest -R "^fuzz\\.$n\$" -V > "$log" 2>&1); then
    echo "fuzz: $n: FINDING, see $log"
    status=1
  fi
  grep -oE "stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb): *[0-9]+" "$log" || true
done
exit $status
