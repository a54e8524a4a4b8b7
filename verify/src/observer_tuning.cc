// The observer's tuning rule (include/rampart/verify/observer_tuning.h).
#include "rampart/verify/observer_tuning.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace rampart::verify {

ObserverSelection SelectObserverCandidate(const std::vector<std::vector<double>>& rmse,
                                          const std::vector<std::string>& labels) {
  const int C = static_cast<int>(rmse.size());
  if (static_cast<int>(labels.size()) != C) throw std::invalid_argument("one label per candidate");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ObserverSelection s;
  s.mean.assign(C, nan);
  s.spread.assign(C, nan);
  s.eligible.assign(C, false);
  s.tied.assign(C, false);
  size_t runs = 0;
  for (int c = 0; c < C; ++c) {
    if (rmse[c].empty()) continue;
    if (runs != 0 && rmse[c].size() != runs) throw std::invalid_argument("every candidate scored on the same runs");
    runs = rmse[c].size();
    double sum = 0.0;
    bool finite = true;
    for (double r : rmse[c]) {
      finite = finite && std::isfinite(r);
      sum += r;
    }
    if (!finite) continue;
    s.eligible[c] = true;
    s.mean[c] = sum / static_cast<double>(runs);
    if (s.best_mean < 0 || s.mean[c] < s.mean[s.best_mean]) s.best_mean = c;
  }
  if (s.best_mean < 0) {
    s.reason = "no candidate was certified and scored";
    return s;
  }
  const int b = s.best_mean;
  const double R = static_cast<double>(runs);
  for (int c = 0; c < C; ++c) {
    if (!s.eligible[c]) continue;
    double spread = 0.0;
    if (runs > 1) {
      const double d_mean = s.mean[c] - s.mean[b];
      double ss = 0.0;
      for (size_t j = 0; j < runs; ++j) {
        const double d = rmse[c][j] - rmse[b][j] - d_mean;
        ss += d * d;
      }
      spread = std::sqrt(ss / (R - 1.0)) / std::sqrt(R);
    }
    s.spread[c] = spread;
    s.tied[c] = s.mean[c] - s.mean[b] <= spread;
    if (s.tied[c] && s.selected < 0) s.selected = c;
  }
  const int k = s.selected;
  if (k == b) {
    s.reason = fmt::format("'{}' has the least mean training RMSE ({:.6g} over {} runs) and comes first among the "
                           "candidates within its spread",
                           labels[b], s.mean[b], runs);
  } else {
    s.reason = fmt::format("'{}' (mean {:.6g}) is within the run-to-run spread of the least mean, '{}' ({:.6g}): "
                           "difference {:.3g} <= one standard error {:.3g} over {} runs; the grid's earlier candidate "
                           "is kept",
                           labels[k], s.mean[k], labels[b], s.mean[b], s.mean[k] - s.mean[b], s.spread[k], runs);
  }
  if (runs == 1) s.reason += " (one training run: no spread can be measured, the least RMSE wins)";
  return s;
}

}  // namespace rampart::verify
