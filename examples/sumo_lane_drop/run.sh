#!/usr/bin/env bash
# The second SUMO network of the estimation benchmark (docs/case-study.md, "A second SUMO
# network: lane drop"): the 3-to-2 lane drop of examples/bring_your_own (ramps at 1400,
# 2000 and 2800 m, 19 cells), every detector at 30 s, two SUMO seeds: 42 trains (UKF grid,
# noise weights), 43 tests. Needs netconvert and sumo. Long: run by hand, not in CI.
# Usage: examples/sumo_lane_drop/run.sh [OUT]   (RAMPART=path/to/rampart)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
byo="$here/../bring_your_own"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:-$here/out}"
mkdir -p "$out"
log() { printf '\n== %s\n' "$*"; }

log "1. netconvert and two SUMO runs (seeds 42 and 43, 1800 s)"
(cd "$out" && netconvert --node-files "$byo/corridor.nod.xml" --edge-files "$byo/corridor.edg.xml" \
  --ramps.guess true --no-turnarounds true -o net.net.xml > netconvert.log 2>&1)
for seed in 42 43; do
  mkdir -p "$out/s$seed"
  cp "$out/net.net.xml" "$byo/demand.rou.xml" "$here/detectors.add.xml" "$out/s$seed/"
  sed "s/<seed value=\"42\"\/>/<seed value=\"$seed\"\/>/" "$byo/sim.sumocfg" > "$out/s$seed/sim.sumocfg"
  (cd "$out/s$seed" && sumo -c sim.sumocfg > sumo.log 2>&1)
done

log "2. import each run; readings only at the step they arrive (the import holds them)"
for seed in 42 43; do
  "$rampart" import sumo --net "$out/s$seed/net.net.xml" --edgedata "$out/s$seed/edgedata.xml" \
    --detectors "$out/s$seed/detectors.add.xml" --out "$out/imp$seed"
  mkdir -p "$out/a$seed"
  cp "$out/imp$seed/states.csv" "$out/imp$seed/inputs.csv" "$out/a$seed/"
  # A 30 s reading of [30 (j - 1), 30 j) is usable from step 30 j; the other steps get no reading.
  awk -F, 'BEGIN { OFS = "," } /^#/ || /^step/ { print; next }
           { if ($1 > 0 && $1 % 30 == 0) print; else { line = $1 "," $2; for (i = 3; i <= NF; ++i) line = line ","; print line } }' \
    "$out/imp$seed/measurements.csv" > "$out/a$seed/measurements.csv"
done

log "3. gains on the training run's scenario: unweighted and weighted by the training run (H = 30)"
scenario="$out/imp42/scenario.json"
"$rampart" design --scenario "$scenario" --formulation multiplier --region uncongested --A regime:uncongested \
  --out "$out/imp42/gains_plain.json"
"$rampart" design --scenario "$scenario" --formulation multiplier --region uncongested --A regime:uncongested \
  --weights-from "$out/a42" --weights-horizon 30 --out "$out/imp42/gains_weighted.json"

log "4. UKF grid on the training run (seed 42)"
best=""
for q in 1e-7 1e-6 1e-5 1e-4; do
  for r in 1e-6 1e-5 1e-4; do
    "$rampart" estimate --filter ukf --scenario "$scenario" --measurements "$out/a42/measurements.csv" \
      --inputs "$out/a42/inputs.csv" --truth "$out/a42/states.csv" --ukf-process-noise "$q" \
      --ukf-measurement-noise "$r" --out "$out/grid" --quiet
    rmse=$(grep -o '"paper_rmse": [0-9.e+-]*' "$out/grid/summary.json" | tail -1 | awk '{ print $2 }')
    echo "q = $q, r = $r: training RMSE $rmse"
    best=$(printf '%s\n%s %s %s\n' "$best" "$rmse" "$q" "$r" | awk 'NF == 3' | sort -g | head -1)
  done
done
read -r _ q r <<< "$best"
echo "tuned UKF: q = $q, r = $r"

log "5. every estimator on the test run (seed 43)"
for g in plain weighted; do
  "$rampart" estimate --gains "$out/imp42/gains_$g.json" --scenario "$scenario" \
    --measurements "$out/a43/measurements.csv" --inputs "$out/a43/inputs.csv" --truth "$out/a43/states.csv" \
    --baselines --ukf-process-noise "$q" --ukf-measurement-noise "$r" --out "$out/estimate_$g"
done
