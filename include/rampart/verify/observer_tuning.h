// The observer's tuning rule on training data (docs/decisions.md, "Tuning the observer on
// training runs"; `rampart tune-observer`): every candidate is a certified design, scored by
// the paper's RMSE of its observer on each of R training runs. The rule:
//   1. mean_c = the mean over the runs of candidate c's RMSE; b = the candidate of least mean;
//   2. spread_c = one standard error of the paired difference d_j = rmse_cj - rmse_bj,
//      sd(d) / sqrt(R) (sample standard deviation; 0 with one run, which cannot rank);
//   3. c is tied with b when mean_c - mean_b <= spread_c;
//   4. the selected candidate is the first tied one in grid order (the grid lists the
//      preferred design first: a deviation from it must beat it by more than the spread).
#pragma once

#include <string>
#include <vector>

namespace rampart::verify {

struct ObserverSelection {
  std::vector<double> mean;       ///< per candidate; NaN when not eligible
  std::vector<double> spread;     ///< per candidate: standard error of its difference to the best
  std::vector<bool> eligible;     ///< certified and every run's RMSE finite
  std::vector<bool> tied;         ///< within the spread of the best mean
  int best_mean = -1;             ///< index of the least mean (-1: no eligible candidate)
  int selected = -1;              ///< index chosen by the rule
  std::string reason;             ///< one sentence, with the figures
};

/// The rule of the header. `rmse[c]` holds candidate c's RMSE on each training run, in the
/// same run order for every candidate, or is empty when the candidate was not certified (or
/// not run). A candidate with a non-finite RMSE is not eligible. Throws std::invalid_argument
/// when two nonempty rows differ in length.
ObserverSelection SelectObserverCandidate(const std::vector<std::vector<double>>& rmse,
                                          const std::vector<std::string>& labels);

}  // namespace rampart::verify
