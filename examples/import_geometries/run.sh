#!/usr/bin/env bash
# The imported model's vehicle count against SUMO's on three networks of different
# geometry (docs/sumo.md, "Vehicle count"; issue 14's 2 % target):
#   1. examples/bring_your_own (3-to-2 lane drop, two on-ramps and an off-ramp with
#      auxiliary lanes), its stored raw outputs;
#   2. examples/sumo_corridor's network (20 cells, 3 then 2 lanes, four on- and three
#      off-ramps), exported and run by `rampart sumo run` for 1800 s;
#   3. weave.*: two lanes at 33 m/s, an on-ramp and an off-ramp 400 m apart (a short
#      weave), a long on-ramp 1900 m further with a peak that queues behind its merge.
# Each import is run with the calibrated diagram, merge shares and capacity per cell (the
# default), the same with one lane-scaled capacity (--cell-capacity lane-scaled), and the guessed ones.
# Needs netconvert and sumo for 2 and 3. SEED (default 42) is SUMO's random seed: with
# another seed, network 1 is run again in SUMO from examples/bring_your_own's sources.
# Usage: [SEED=S] examples/import_geometries/run.sh [OUT]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:-$here/out}"
mkdir -p "$out"
count() { grep -A3 '"vehicle_count"' "$1/import.json" | grep -o '"relative_error": [0-9.e+-]*' | awk '{ print $2 }'; }
import() {  # name net edgedata
  for d in calibrated guessed; do
    "$rampart" import sumo --net "$2" --edgedata "$3" --diagram "$d" --out "$out/$1_$d" --quiet
    echo "$1, $d diagram: sum_k |model - SUMO| / sum_k SUMO = $(count "$out/$1_$d")"
  done
  "$rampart" import sumo --net "$2" --edgedata "$3" --cell-capacity lane-scaled --out "$out/$1_lane_scaled" --quiet
  echo "$1, calibrated diagram, lane-scaled capacities: sum_k |model - SUMO| / sum_k SUMO = $(count "$out/$1_lane_scaled")"
}

seed="${SEED:-42}"
byo="$here/../bring_your_own/raw"
if [ "$seed" != 42 ]; then
  src="$here/../bring_your_own"
  mkdir -p "$out/lane_drop_sumo"
  cp "$byo/net.net.xml" "$src/demand.rou.xml" "$src/detectors.add.xml" "$out/lane_drop_sumo/"
  (cd "$out/lane_drop_sumo" && nice -n 10 timeout 900 sumo -n net.net.xml -r demand.rou.xml -a detectors.add.xml \
    -b 0 -e 1800 --time-to-teleport -1 --seed "$seed" --no-step-log true > sumo.log 2>&1)
  byo="$out/lane_drop_sumo"
fi
import lane_drop "$byo/net.net.xml" "$byo/edgedata.xml"

nice -n 10 timeout 900 "$rampart" sumo run --scenario "$here/../sumo_corridor/scenario.json" --steps 1800 \
  --sumo-seed "$seed" --out "$out/corridor_run" --quiet
import corridor "$out/corridor_run/sumo/net.net.xml" "$out/corridor_run/sumo/edgedata.xml"

mkdir -p "$out/weave"
cp "$here"/weave.* "$out/weave/"
(cd "$out/weave" && netconvert --node-files weave.nod.xml --edge-files weave.edg.xml --ramps.guess true \
  --no-turnarounds true -o net.net.xml > netconvert.log 2>&1 &&
  nice -n 10 timeout 900 sumo -n net.net.xml -r weave.rou.xml -a weave.add.xml -b 0 -e 1800 \
    --time-to-teleport -1 --seed "$seed" --no-step-log true > sumo.log 2>&1)
import weave "$out/weave/net.net.xml" "$out/weave/edgedata.xml"
