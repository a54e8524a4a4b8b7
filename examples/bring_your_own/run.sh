#!/usr/bin/env bash
# A corridor rampart did not write, from SUMO's raw outputs to an estimate against truth
# (docs/sumo.md, "Importing a SUMO network"), in three rampart commands:
#   import sumo -> design -> estimate.
# raw/ holds the network (netconvert of corridor.nod.xml + corridor.edg.xml) and SUMO's raw
# outputs of sim.sumocfg; `--rerun-sumo` makes them again (needs netconvert and sumo).
# Usage: examples/bring_your_own/run.sh [--rerun-sumo] [OUT]   (RAMPART=path/to/rampart)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
rerun=0
if [ "${1:-}" = "--rerun-sumo" ]; then rerun=1; shift; fi
out="${1:-$here/out}"
mkdir -p "$out"
raw="$here/raw"
log() { printf '\n== %s\n' "$*"; }

if [ "$rerun" -eq 1 ]; then
  log "0. SUMO: a 3-to-2 lane drop, two on-ramps and an off-ramp with auxiliary lanes, 1800 s"
  raw="$out/raw"
  mkdir -p "$raw"
  cp "$here"/corridor.nod.xml "$here"/corridor.edg.xml "$here"/demand.rou.xml "$here"/detectors.add.xml \
    "$here"/sim.sumocfg "$raw/"
  (cd "$raw" && netconvert --node-files corridor.nod.xml --edge-files corridor.edg.xml \
    --ramps.guess true --no-turnarounds true -o net.net.xml > netconvert.log 2>&1 &&
    sumo -c sim.sumocfg > sumo.log 2>&1)
fi

log "1. import: network, edge data (30 s), loops (20, 30 and 60 s) and lane areas"
"$rampart" import sumo --net "$raw/net.net.xml" --edgedata "$raw/edgedata.xml" \
  --detectors "$raw/detectors.add.xml" --out "$out/imported"

log "2. design: a certified gain for the imported layout on the uncongested region"
"$rampart" design --scenario "$out/imported/scenario.json" --formulation multiplier \
  --region uncongested --A regime:uncongested --out "$out/gains.json"

log "3. estimate: observer and UKF on the imported detector readings, RMSE against SUMO's truth"
"$rampart" estimate --gains "$out/gains.json" --scenario "$out/imported/scenario.json" \
  --measurements "$out/imported/measurements.csv" --inputs "$out/imported/inputs.csv" \
  --truth "$out/imported/states.csv" --filter both --out "$out/estimate"
echo "wrote $out/imported/import.json and $out/estimate/summary.json"
