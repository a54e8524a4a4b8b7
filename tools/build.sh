#!/usr/bin/env bash
# Configures and builds rampart in build/ (Release). Idempotent.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_BUILD_DIR:-$here/build}"
jobs="${RAMPART_JOBS:-$(nproc)}"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$jobs"
