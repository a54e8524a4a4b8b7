#!/usr/bin/env bash
# README command 1: install what is missing, build, run the main job
# (`rampart demo` on the embedded paper case study).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/install-deps.sh"
"$here/tools/build.sh"
build="${RAMPART_BUILD_DIR:-$here/build}"
"$build/cli/rampart" demo --out "$here/demo-output"
