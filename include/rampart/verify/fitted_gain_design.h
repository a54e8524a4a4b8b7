// Gain rows fitted to training runs (docs/decisions.md, "Gain rows fitted to the training
// runs"; model/gain_schedule.h, the fitted form): per section row and local regime pattern
// of the estimate, a row of L fitted by regularised least squares to what the observer
// should have corrected at the training runs' correction steps.
#pragma once

#include <string>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/gain_file.h"
#include "rampart/model/gain_schedule.h"
#include "rampart/verify/estimation_study.h"

namespace rampart::verify {

struct FittedGainOptions {
  /// lambda [(veh/m)^2]: the weight of |l - L0_i|^2 against the summed squared residuals.
  double regularisation = 1e-3;
  int neighbourhood_radius = 1;         ///< r of model/gain_schedule.h, 0..2
  double key_threshold_fraction = 0.0;  ///< model::GainSchedule::key_threshold_fraction
  /// A (row, pattern) is fitted when the training runs have at least this many correction
  /// steps with it (fewer: L0's row).
  int min_pattern_steps = 10;
  int iterations = 3;  ///< fits, each on the observer re-run with the previous fit's gains
  bool IsValid(std::string* error) const;
};

/// Procedure (docs/decisions.md, "Gain rows fitted to the training runs"), starting from
/// the gain file's L0 and repeated options.iterations times:
///   1. run the observer with the current gains on every run (ReplayObserver);
///   2. at every correction step k (a reading arrived) and every section i whose local
///      pattern pi_i(xhat[k]) is not 0, collect the innovation nu[k] (0 for a sensor without
///      a reading) and the residual d = x[k+1]_i - F(xhat[k], u^[k])_i of the truth;
///   3. per (i, pi) with at least min_pattern_steps steps,
///        l = argmin sum_k (d_k - l' nu_k)^2 + lambda |l - L0_i|^2
///          = (sum nu nu' + lambda I)^-1 (sum nu d + lambda L0_i').
/// Of the iterations the one of least summed training RMSE is returned (the first fit when
/// they tie). `notes` receives one line per iteration. The result may have no row (then it
/// is not present()). Throws std::invalid_argument on invalid options, an empty `runs` or
/// runs that do not fit the model and the gain file.
model::GainSchedule FitGainRows(const model::ActmModel& model, const model::GainFile& gains,
                                const std::vector<TrainingRun>& runs,
                                const FittedGainOptions& options,
                                std::vector<std::string>* notes = nullptr);

}  // namespace rampart::verify
