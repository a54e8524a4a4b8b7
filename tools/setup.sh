#!/usr/bin/env bash
# README command 1: install what is missing, build, run the main job
# (`rampart demo` on the embedded paper case study).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$here/tools/install-deps.sh"
"$here/tools/build.sh"
build="${RAMPART_BUILD_DIR:-$here/build}"
# rampart replaces an output folder only when its .rampart-manifest shows rampart wrote it;
# a demo-output/ from a rampart without manifests is moved aside, never deleted.
if [ -d "$here/demo-output" ] && [ ! -e "$here/demo-output/.rampart-manifest" ]; then
  mv "$here/demo-output" "$here/demo-output.old.$(date +%Y%m%d%H%M%S)"
  echo "setup: moved an older demo-output/ aside (no .rampart-manifest in it)"
fi
"$build/cli/rampart" demo --out "$here/demo-output"
