#!/usr/bin/env bash
# The SUMO corridor end to end (docs/case-study.md, "SUMO corridor"):
#   SUMO runs (test, seed 43; training, seeds 42 and 44; 30 s detectors) -> calibrated
#   diagram -> the observer tuned on the training runs (rampart tune-observer: every
#   candidate a certified gain, the least mean training RMSE) -> observer and UKF on SUMO's
#   loop data -> the baselines, their UKF's Q, R tuned on the same training runs -> RMSE
#   against SUMO's truth and time-space diagrams.
# Usage: examples/sumo_corridor/run.sh [OUT]   (RAMPART=path/to/rampart to choose the binary)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
rampart="${RAMPART:-$here/../../build/cli/rampart}"
out="${1:-$here/out}"
mkdir -p "$out"
log() { printf '\n== %s\n' "$*"; }

log "1. SUMO runs of the first-guess scenario (3600 s; netconvert --ramps.guess, Poisson demand)"
# The test run (seed 43) is scored; the training runs (seeds 42 and 44, other traffic of the
# same demand) calibrate the diagram (42), tune the observer and the UKF's Q and R (42, 44):
# nothing is tuned on the test run.
"$rampart" sumo run --scenario "$here/scenario.json" --out "$out/sumo_run" --detector-period 30 --sumo-seed 43
"$rampart" sumo run --scenario "$here/scenario.json" --out "$out/sumo_train" --detector-period 30 --sumo-seed 42
"$rampart" sumo run --scenario "$here/scenario.json" --out "$out/sumo_train44" --detector-period 30 --sumo-seed 44

log "2. Fundamental diagram and on-ramp merge shares from the training run's edge data (Edie samples, 60 s windows)"
# --scenario writes calibration/scenario.json: this scenario with the fitted diagram (its
# nominal split ratios and generator inputs are what the design needs; the SUMO run's
# measured inputs are given to the estimators below) and, from --ramp-data, each on-ramp's
# merge share xi (on-ramp 4, which SUMO jams for good, gets 0; the run's inputs.csv has no
# xi, so the estimators use these).
"$rampart" calibrate --data "$out/sumo_train/fd_samples.csv" --ramp-data "$out/sumo_train/ramp_samples.csv" \
  --scenario "$here/scenario.json" --out "$out/calibration"

log "3. The observer tuned on the training runs (rampart tune-observer)"
# Theorem 1 with A = I cannot be feasible with unmeasured states (docs/paper-notes.md section 3);
# every candidate uses the free-flow Jacobian as A on the uncongested region, multiplier LMI.
# The grid (weights' horizon 1x, 2x, 0.5x the detectors' 30 s, unweighted, times alpha 0.05,
# 0.1, 0.025) is scored by the paper's RMSE of each certified design's observer on the two
# training runs (causal 30 s readings); the least mean wins unless an earlier candidate is
# within one standard error (docs/decisions.md, "Tuning the observer on training runs").
set +e
"$rampart" tune-observer --scenario "$out/calibration/scenario.json" --A regime:uncongested \
  --training "$out/sumo_train" --training "$out/sumo_train44" --training-periods 30 \
  --out "$out/gains.json"
design_status=$?
set -e
echo "rampart tune-observer exit code: $design_status"
if [ "$design_status" -ne 0 ]; then
  echo "no certified gain: the observer is not run (see the tune-observer output above)"
  "$rampart" estimate --filter ukf --scenario "$out/calibration/scenario.json" \
    --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
    --truth "$out/sumo_run/states.csv" --out "$out/estimate"
  exit 0
fi
"$rampart" check-gains "$out/gains.json" || true

log "4. The tuned observer and the UKF with the paper's settings on SUMO's detector data (each reading used at its own step), RMSE against SUMO's ground truth"
"$rampart" estimate --gains "$out/gains.json" --scenario "$out/calibration/scenario.json" \
  --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
  --truth "$out/sumo_run/states.csv" --filter both --out "$out/estimate"

log "4b. Causal readings (each 30 s value used from the step after its interval) and every baseline"
# The UKF (standard sigma points) and the EnKF get the Q = q I, R = r I of the UKF's grid
# with the least mean RMSE on the training runs (their readings aggregated the same way);
# summary.json's ukf_tuning has every grid point's score. This is the command of
# docs/case-study.md's corridor table (its seed 43 column).
"$rampart" estimate --gains "$out/gains.json" --scenario "$out/calibration/scenario.json" \
  --measurements "$out/sumo_run/measurements.csv" --inputs "$out/sumo_run/inputs.csv" \
  --truth "$out/sumo_run/states.csv" --sensor-periods 30 --baselines \
  --training "$out/sumo_train" --training "$out/sumo_train44" --out "$out/estimate_baselines"

log "5. Time-space diagrams"
gnuplot -e "truth='$out/sumo_run/states.csv'; obs='$out/estimate/estimates_observer.csv'; \
  ukf='$out/estimate/estimates_ukf.csv'; out='$out/time_space.png'; N=20" "$here/time_space.gp"
gnuplot -e "truth='$out/sumo_run/states.csv'; obs='$out/estimate_baselines/estimates_observer.csv'; \
  ukf='$out/estimate_baselines/estimates_ukf_tuned.csv'; out='$out/time_space_tuned_ukf.png'; N=20; \
  ukflabel='UKF (Q, R tuned on the training runs)'" "$here/time_space.gp"
echo "wrote $out/time_space.png, $out/time_space_tuned_ukf.png, $out/calibration/fit.png, $out/estimate_baselines/summary.json"
