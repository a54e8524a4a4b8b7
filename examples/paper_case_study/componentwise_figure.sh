#!/usr/bin/env bash
# The componentwise bound in the case study's queue (docs/case-study.md, "The componentwise
# bound, measured"): local gains (each sensor corrects its own cell) for the paper's 13
# sensors and for all 30, their componentwise coverage under the scenario's estimation
# protocol (plain observer), and one run's bound max_i b_i over time beside the actual
# error (PNG).
# Usage: examples/paper_case_study/componentwise_figure.sh OUT [RUNS]   (RAMPART=path/to/rampart)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:?usage: componentwise_figure.sh OUT [RUNS]}"
runs="${2:-200}"
level="${LEVEL:-20}"
mkdir -p "$out"
for name in paper all; do
  scenario="$here/scenario.json"; [ "$name" = all ] && scenario="$here/scenario_all_sensors.json"
  gains="$out/local_$name.json"
  [ -f "$gains" ] || "$rampart" certify --scenario "$scenario" --region uncongested --alpha 0.05 --gain-radius 0 --out "$gains"
  "$rampart" verify --gains "$gains" --protocol --componentwise --observer plain --runs "$runs" --steps 3000 \
    --claim-level "$level" --trace-run 1 --trace-csv "$out/trace_$name.csv" --json "$out/componentwise_$name.json" |
    tee "$out/componentwise_$name.txt"
done
gnuplot -e "paper='$out/trace_paper.csv'; all='$out/trace_all.csv'; level=$level; out='$out/componentwise_queue.png'" \
  "$here/componentwise_figure.gp"
echo "wrote $out/componentwise_queue.png"
