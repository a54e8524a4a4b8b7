// Gain rows fitted to training runs (include/rampart/verify/fitted_gain_design.h).
#include "rampart/verify/fitted_gain_design.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

#include "rampart/verify/replay.h"

namespace rampart::verify {

bool FittedGainOptions::IsValid(std::string* error) const {
  std::string e;
  if (!(regularisation > 0.0) || !std::isfinite(regularisation))
    e = "regularisation must be a finite number > 0";
  else if (neighbourhood_radius < 0 || neighbourhood_radius > 2)
    e = "neighbourhood_radius must be in 0..2";
  else if (!(key_threshold_fraction >= 0.0 && key_threshold_fraction < 1.0))
    e = "key_threshold_fraction must be in [0, 1)";
  else if (min_pattern_steps < 1)
    e = "min_pattern_steps must be >= 1";
  else if (iterations < 1 || iterations > 100)
    e = "iterations must be in 1..100";
  if (error) *error = e;
  return e.empty();
}

namespace {

// The normal equations of one (section, pattern): sum nu nu', sum nu d, the step count.
struct RowSums {
  Eigen::MatrixXd nn;
  Eigen::VectorXd nd;
  std::int64_t steps = 0;
};

// Step 2 of the procedure on one run's replay: the sums of every (section, pattern).
void Accumulate(const model::ActmModel& model, const TrainingRun& run, const Eigen::MatrixXd& xhat,
                const Eigen::VectorXd& thresholds, int radius,
                std::map<std::pair<int, int>, RowSums>* sums) {
  const int n = model.num_states(), N = static_cast<int>(thresholds.size());
  const int p = static_cast<int>(run.readings.rows()), K = static_cast<int>(xhat.cols()) - 1;
  Eigen::VectorXd nu(p), f(n);
  model::StepInputs step;
  for (int k = 0; k < K; ++k) {
    bool any = false;
    for (int j = 0; j < p; ++j) {
      const double y = run.readings(j, k);
      nu[j] = std::isnan(y) ? 0.0 : y - xhat(run.geometry.sensor_states[j], k);
      any = any || !std::isnan(y);
    }
    if (!any) continue;
    std::uint64_t key = 0;
    for (int i = 0; i < N; ++i)
      if (xhat(i, k) > thresholds[i]) key |= std::uint64_t{1} << i;
    if (key == 0) continue;
    run.inputs.Get(k, &step);
    model.Step(xhat.col(k), step, f);
    for (int i = 1; i <= N; ++i) {
      const int pattern = model::LocalPattern(key, i, radius, N);
      if (pattern == 0) continue;
      RowSums& s = (*sums)[{i, pattern}];
      if (s.steps == 0) {
        s.nn = Eigen::MatrixXd::Zero(p, p);
        s.nd = Eigen::VectorXd::Zero(p);
      }
      s.nn.noalias() += nu * nu.transpose();
      s.nd += nu * (run.truth(i - 1, k + 1) - f[i - 1]);
      ++s.steps;
    }
  }
}

}  // namespace

model::GainSchedule FitGainRows(const model::ActmModel& model, const model::GainFile& gains,
                                const std::vector<TrainingRun>& runs,
                                const FittedGainOptions& options, std::vector<std::string>* notes) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("FitGainRows: " + error);
  if (runs.empty()) throw std::invalid_argument("FitGainRows: no training run");
  const model::Network& net = model.network();
  const int n = model.num_states(), N = net.num_sections, p = static_cast<int>(gains.L.cols());
  if (N > 64)
    throw std::invalid_argument("FitGainRows: a schedule's key covers at most 64 sections");
  if (gains.region.upper.size() != n || gains.L.rows() != n)
    throw std::invalid_argument("FitGainRows: the gain file does not fit the model");
  for (const TrainingRun& run : runs)
    if (run.truth.rows() != n || run.readings.rows() != p ||
        run.truth.cols() != run.readings.cols() ||
        static_cast<int>(run.geometry.sensor_states.size()) != p)
      throw std::invalid_argument(
          fmt::format("FitGainRows: the training run {} does not fit the gain file", run.name));
  model::GainSchedule s;
  s.num_sections = N;
  s.neighbourhood_radius = options.neighbourhood_radius;
  s.regularisation = options.regularisation;
  s.key_threshold_fraction = options.key_threshold_fraction;
  s.key_thresholds = model::ScheduleKeyThresholds(gains.region.upper, net.JamDensities(),
                                                  options.key_threshold_fraction, N);
  for (const TrainingRun& run : runs) s.training_runs.push_back(run.name);
  s.procedure = fmt::format(
      "per section row and local pattern (sections i - {0} .. i + {0} of the estimate above rho_c "
      "+ {1:g} (rho_m - "
      "rho_c)) with at least {2} correction steps of the training runs: the row minimising the "
      "squared one-step "
      "residual of the truth plus {3:g} |l - L0_i|^2, refitted {4} times on the observer re-run "
      "with the fitted "
      "gains (the iteration of least training RMSE kept); L0's rows elsewhere",
      options.neighbourhood_radius, options.key_threshold_fraction, options.min_pattern_steps,
      options.regularisation, options.iterations);
  model::GainSchedule best;
  double best_rmse = std::numeric_limits<double>::infinity();
  model::GainSchedule current = s;  // no row: L0
  for (int it = 0; it <= options.iterations; ++it) {
    std::map<std::pair<int, int>, RowSums> sums;
    double rmse = 0.0;
    {
      const model::GainSelector selector(gains.L, gains.region.upper, current);
      for (const TrainingRun& run : runs) {
        const ReplayRun replay =
            ReplayObserver(model, gains.L, run.geometry.sensor_states, run.inputs, run.readings,
                           run.x0, nullptr, current.present() ? &selector : nullptr);
        rmse += ComputeMetrics(net, run.truth, replay.estimates).rmse;
        if (it < options.iterations)
          Accumulate(model, run, replay.estimates, s.key_thresholds, options.neighbourhood_radius,
                     &sums);
      }
    }
    if (it > 0) {
      if (notes)
        notes->push_back(fmt::format("fit {}: {} rows, summed training RMSE {:.4f}", it,
                                     current.row_gains.size(), rmse));
      if (rmse < best_rmse) {
        best_rmse = rmse;
        best = current;
      }
    } else if (notes) {
      notes->push_back(fmt::format("L0: summed training RMSE {:.4f}", rmse));
    }
    if (it == options.iterations) break;
    // Step 3: the regularised least-squares row of every (section, pattern) with enough steps.
    model::GainSchedule next = s;
    next.fit_iterations = it + 1;
    const Eigen::MatrixXd lambda_identity =
        options.regularisation * Eigen::MatrixXd::Identity(p, p);
    for (const auto& [key, sum] : sums) {  // std::map: increasing (section, pattern)
      if (sum.steps < options.min_pattern_steps) continue;
      model::GainSchedule::RowGain g;
      g.section = key.first;
      g.pattern = key.second;
      g.training_steps = sum.steps;
      const Eigen::VectorXd rhs =
          sum.nd + options.regularisation * gains.L.row(key.first - 1).transpose();
      g.l = (sum.nn + lambda_identity).ldlt().solve(rhs).transpose();
      if (!g.l.allFinite()) continue;
      next.row_gains.push_back(std::move(g));
    }
    current = std::move(next);
  }
  return best;
}

}  // namespace rampart::verify
