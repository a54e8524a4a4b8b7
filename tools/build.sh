#!/usr/bin/env bash
# Configures and builds rampart in build/ (Release). Idempotent.
# A new build folder uses Ninja (Debian's ninja-build), which compiles the sources of one
# target while another target still links, so both cores stay busy; an existing folder
# keeps the generator it was made with.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${RAMPART_BUILD_DIR:-$here/build}"
jobs="${RAMPART_JOBS:-$(nproc)}"
generator=()
if [ ! -f "$build/CMakeCache.txt" ] && command -v ninja > /dev/null; then
  generator=(-G Ninja)
fi
# RAMPART_UNITY_BUILD=ON|OFF in the environment overrides the CMake default (unity builds
# unless a compiler launcher such as ccache is set; docs/decisions.md, "Unity builds").
unity=()
if [ -n "${RAMPART_UNITY_BUILD:-}" ]; then
  unity=(-DRAMPART_UNITY_BUILD="$RAMPART_UNITY_BUILD")
fi
cmake -S "$here" -B "$build" "${generator[@]}" "${unity[@]}" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$jobs"
