#!/usr/bin/env bash
# The SUMO corridor end to end (docs/case-study.md, "SUMO corridor"):
#   SUMO run (test, seed 43) and a training run (seed 42) -> calibrated diagram -> gain
#   design and certificate -> observer and UKF on SUMO's loop data -> the baselines, their
#   UKF's Q, R tuned on the training run -> RMSE against SUMO's truth and time-space diagrams.
# Usage: examples/sumo_corridor/run.sh [OUT]   (RAMPART=path/to/rampart to choose the binary)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:-$here/out}"
mkdir -p "$out"
log() { printf '\n== %s\n' "$*"; }

log "1. SUMO runs of the first-guess scenario (3600 s; netconvert --ramps.guess, Poisson demand)"
# The test run (seed 43) is scored; the training run (seed 42, other traffic of the same
# demand) calibrates the diagram and tunes the UKF's Q and R: nothing is tuned on the test run.
"$rampart" sumo run --scenario "$here/scenario.json" --out "$out/sumo_run" --detector-period 10 --sumo-seed 43
"$rampart" sumo run --scenario "$here/scenario.json" --out "$out/sumo_train" --detector-period 10 --sumo-seed 42

log "2. Fundamental diagram and on-ramp merge shares from the training run's edge data (Edie samples, 60 s windows)"
# --scenario writes calibration/scenario.json: this scenario with the fitted diagram (its
# nominal split ratios and generator inputs are what the design needs; the SUMO run's
# measured inputs are given to the estimators below) and, from --ramp-data, each on-ramp's
# merge share xi (on-ramp 4, which SUMO jams for good, gets 0; the run's inputs.csv has no
# xi, so the estimators use these).
"$rampart" calibrate --data "$out/sumo_train/fd_samples.csv" --ramp-data "$out/sumo_train/ramp_samples.csv" \
  --scenario "$here/scenario.json" --out "$out/calibration"

log "3. Gain design for the calibrated scenario and its sensor layout"
# Theorem 1 with A = I cannot be feasible with unmeasured states (docs/paper-notes.md section 3);
# the design uses the free-flow Jacobian as A on the uncongested region, multiplier LMI.
set +e
"$rampart" design --scenario "$out/calibration/scenario.json" --formulation multiplier \
  --region uncongested --A regime:uncongested --out "$out/gains.json"
design_status=$?
set -e
echo "rampart design exit code: $design_status"
if [ "$design_status" -ne 0 ]; then
  echo "no certified gain: the observer is not run (see the design output above)"
  "$rampart" estimate --filter ukf --scenario "$out/calibration/scenario.json" \
    --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
    --truth "$out/sumo_run/states.csv" --out "$out/estimate"
  exit 0
fi
"$rampart" check-gains "$out/gains.json" || true

log "4. Observer and UKF on SUMO's detector data, RMSE against SUMO's ground truth"
"$rampart" estimate --gains "$out/gains.json" --scenario "$out/calibration/scenario.json" \
  --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
  --truth "$out/sumo_run/states.csv" --filter both --out "$out/estimate"

log "4b. Causal readings (each 10 s value used from the step after its interval) and every baseline"
# The UKF (standard sigma points) and the EnKF get the Q = q I, R = r I of the UKF's grid
# with the least RMSE on the training run (its readings aggregated the same way);
# summary.json's ukf_tuning has every grid point's score.
"$rampart" estimate --gains "$out/gains.json" --scenario "$out/calibration/scenario.json" \
  --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
  --truth "$out/sumo_run/states.csv" --sensor-periods 10 --baselines --projection \
  --training "$out/sumo_train" --out "$out/estimate_baselines"

log "5. Time-space diagrams"
gnuplot -e "truth='$out/sumo_run/states.csv'; obs='$out/estimate/estimates_observer.csv'; \
  ukf='$out/estimate/estimates_ukf.csv'; out='$out/time_space.png'; N=20" "$here/time_space.gp"
gnuplot -e "truth='$out/sumo_run/states.csv'; obs='$out/estimate/estimates_observer.csv'; \
  ukf='$out/estimate_baselines/estimates_ukf_tuned.csv'; out='$out/time_space_tuned_ukf.png'; N=20; \
  ukflabel='UKF (Q, R tuned on the training run)'" "$here/time_space.gp"
echo "wrote $out/time_space.png, $out/calibration/fit.png, $out/estimate/summary.json"
