#!/usr/bin/env bash
# Long fuzzing campaign (docs/reliability.md, "Fuzzing"): builds the libFuzzer harnesses
# with clang, ASan and UBSan in build-fuzz/ (or $RAMPART_FUZZ_BUILD_DIR) and runs each
# harness in turn, niced, until it has made RUNS executions or spent SECONDS seconds.
#   bash tools/fuzz.sh [RUNS] [SECONDS] [HARNESS...]     defaults: 1000000 3600, all
# New inputs go to build-fuzz/tests/fuzz/NAME/corpus, crashes to build-fuzz/tests/fuzz/NAME/;
# the last line of each log (build-fuzz/tests/fuzz/NAME.log) gives the executions made.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_FUZZ_BUILD_DIR:-$here/build-fuzz}"
runs="${1:-1000000}"
seconds="${2:-3600}"
shift $(( $# < 2 ? $# : 2 ))
"$here/tools/install-deps.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DRAMPART_FUZZ=ON \
  -DRAMPART_BUILD_BENCHMARKS=OFF > /dev/null
harnesses=("$@")
if [ ${#harnesses[@]} -eq 0 ]; then
  for f in "$here"/tests/fuzz/*_fuzz.cc; do n="$(basename "$f" _fuzz.cc)"; harnesses+=("$n"); done
fi
targets=()
for n in "${harnesses[@]}"; do targets+=(--target "rampart_${n}_fuzz"); done
nice cmake --build "$build" -j "${RAMPART_JOBS:-$(nproc)}" "${targets[@]}"
status=0
for n in "${harnesses[@]}"; do
  work="$build/tests/fuzz/$n"
  mkdir -p "$work/corpus"
  echo "fuzz: $n ($runs runs or $seconds s)"
  if ! nice "$build/tests/fuzz/rampart_${n}_fuzz" -runs="$runs" -max_total_time="$seconds" \
      -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$work/" "$work/corpus" "$here/tests/fuzz/corpus/$n" > "$build/tests/fuzz/$n.log" 2>&1; then
    echo "fuzz: $n: FINDING, see $build/tests/fuzz/$n.log"
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::average_exec_per_sec|Done [0-9]+ runs" "$build/tests/fuzz/$n.log" || true
done
exit $status
