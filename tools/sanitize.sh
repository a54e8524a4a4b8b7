#!/usr/bin/env bash
# The sanitizer stage of CI (docs/reliability.md, "Sanitizer build"), run by .ci/run after
# tools/test.sh. One clang build in build-san/ (or $RAMPART_SAN_BUILD_DIR) with
# -fsanitize=address,undefined -fno-sanitize-recover=all (every report aborts the test
# that made it) and -fsanitize=fuzzer-no-link on the libraries the harnesses read through,
# so the same libraries serve the unit tests and the libFuzzer harnesses (tools/fuzz.sh
# uses this build too). It builds only the libraries, the unit tests of the folders in
# RAMPART_SAN_TESTS (every library's folder; not the CLI's) and the harnesses in
# RAMPART_SAN_FUZZ, then runs those unit tests, without their cases labelled `heavy`
# (larger repeats of lighter cases) and without the entries labelled `end_to_end` (they run
# the rampart program, which this build does not make; tests/CMakeLists.txt), and each
# harness for RAMPART_FUZZ_SECONDS (5) seconds from its seed corpus. Unity batches of
# RAMPART_SAN_UNITY_BATCH (16) files, not the Release build's 8: fewer, larger units compile
# each Eigen kernel fewer times (docs/reliability.md, "Sanitizer build in CI").
#   bash tools/sanitize.sh               build and run
#   bash tools/sanitize.sh --configure   only configure build-san/ (for tools/fuzz.sh)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_SAN_BUILD_DIR:-$here/build-san}"
jobs="${RAMPART_JOBS:-$(nproc)}"
tests="${RAMPART_SAN_TESTS:-io model sdp sumo design verify}"
fuzz="${RAMPART_SAN_FUZZ:-scenario region gain_file sdpa csv sumo measurement}"
"$here/tools/install-deps.sh" > /dev/null  # clang and libclang-rt-14-dev on a fresh machine
start=$SECONDS
generator=()  # a new folder uses Ninja, as tools/build.sh does
if [ ! -f "$build/CMakeCache.txt" ] && command -v ninja > /dev/null; then
  generator=(-G Ninja)
fi
cmake -S "$here" -B "$build" "${generator[@]}" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DRAMPART_FUZZ=ON \
  -DRAMPART_BUILD_BENCHMARKS=OFF -DRAMPART_WITH_MPI=OFF -DRAMPART_TEST_EXCLUDE_LABEL=heavy \
  -DRAMPART_UNITY_BATCH="${RAMPART_SAN_UNITY_BATCH:-16}" \
  -DRAMPART_FUZZ_SECONDS="${RAMPART_FUZZ_SECONDS:-5}" -DRAMPART_FUZZ_RUNS="${RAMPART_FUZZ_RUNS:--1}" > /dev/null
[ "${1:-}" = "--configure" ] && exit 0
targets=()
regex=""
for t in $tests; do targets+=(--target "rampart_${t}_tests"); regex+="${regex:+|}^${t}\\."; done
for f in $fuzz; do targets+=(--target "rampart_${f}_fuzz"); regex+="${regex:+|}^fuzz\\.${f}\$"; done
cmake --build "$build" -j "$jobs" "${targets[@]}"
built=$SECONDS
cd "$build"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
ctest --output-on-failure -j "$jobs" --timeout 900 -R "$regex" -LE end_to_end
echo "sanitize: build $((built - start)) s, tests $((SECONDS - built)) s"
