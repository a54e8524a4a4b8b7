#!/usr/bin/env bash
# The sanitizer pass of CI (docs/reliability.md): builds rampart with clang,
# -fsanitize=address,undefined and the libFuzzer harnesses in build-asan/ (or
# $RAMPART_ASAN_BUILD_DIR), then runs the unit tests and each fuzz harness for
# RAMPART_FUZZ_SECONDS (20) under it. Any sanitizer report fails the test that made it.
# Skipped here: install.consumer (a consumer build without the sanitizer runtime) and the
# tests listed in RAMPART_ASAN_SKIP (a ctest -E regex of slow end-to-end tests).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_ASAN_BUILD_DIR:-$here/build-asan}"
jobs="${RAMPART_JOBS:-$(nproc)}"
skip="${RAMPART_ASAN_SKIP:-^install\.consumer$}"
"$here/tools/install-deps.sh"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -gline-tables-only -DNDEBUG" \
  -DRAMPART_FUZZ=ON -DRAMPART_BUILD_BENCHMARKS=OFF -DRAMPART_FUZZ_SECONDS="${RAMPART_FUZZ_SECONDS:-20}"
cmake --build "$build" -j "$jobs"
cd "$build"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:${UBSAN_OPTIONS:-}"
ctest --output-on-failure -j "$jobs" --timeout 900 -E "$skip"
