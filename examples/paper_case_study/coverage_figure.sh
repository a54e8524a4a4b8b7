#!/usr/bin/env bash
# What the certificates say in the case study's queue (docs/case-study.md, "What the
# certificates say in the queue"): the uncongested certificate and the switched one
# (uncongested decay + full-box growth), their coverage under the scenario's estimation
# protocol, and one run's per-cell bound over time beside the actual error (PNG).
# Usage: examples/paper_case_study/coverage_figure.sh OUT [RUNS]
#   (RAMPART=path/to/rampart; UNCONGESTED=... SWITCHED=... reuse gain files instead of designing)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:?usage: coverage_figure.sh OUT [RUNS]}"
runs="${2:-200}"
level="${LEVEL:-20}"
mkdir -p "$out"
unc="${UNCONGESTED:-$out/uncongested.json}"
sw="${SWITCHED:-$out/switched.json}"
if [ ! -f "$unc" ]; then
  "$rampart" certify --formulation multiplier --region uncongested --alpha 0.05 --out "$unc"
fi
if [ ! -f "$sw" ]; then
  "$rampart" certify --formulation switched --region uncongested --alpha 0.05 --class full --out "$sw"
fi
for name in uncongested switched; do
  gains="$unc"; [ "$name" = switched ] && gains="$sw"
  "$rampart" verify --gains "$gains" --protocol --runs "$runs" --steps 3000 --claim-level "$level" \
    --trace-run 1 --trace-csv "$out/trace_$name.csv" --json "$out/coverage_$name.json" | tee "$out/coverage_$name.txt"
done
gnuplot -e "unc='$out/trace_uncongested.csv'; sw='$out/trace_switched.csv'; level=$level; out='$out/coverage_queue.png'" \
  "$here/coverage_figure.gp"
echo "wrote $out/coverage_queue.png"
