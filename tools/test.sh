#!/usr/bin/env bash
# README command 2: build and run the whole test suite (CTest + Boost.Test).
# Installs missing packages first, so it also works on a fresh machine.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/install-deps.sh"
"$here/tools/build.sh"
build="${RAMPART_BUILD_DIR:-$here/build}"
cd "$build"
ctest --output-on-failure -j "${RAMPART_JOBS:-$(nproc)}" --timeout 900
