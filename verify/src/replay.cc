// Measurement replay: observer and UKF on measurements from files
// (include/rampart/verify/replay.h, docs/file-formats.md "Measurement CSV"); the files'
// readers are in measurement_csv.cc.
#include "rampart/verify/replay.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/scenario.h"
#include "rampart/model/input_error.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/metrics.h"

namespace rampart::verify {
namespace {

void Accumulate(UnscentedKalmanFilter::Summary* total, const UnscentedKalmanFilter::Summary& s) {
  total->corrections += s.corrections;
  total->predictions += s.predictions;
  total->cholesky_failures += s.cholesky_failures;
  total->jitter_retries += s.jitter_retries;
  total->eigenvalue_repairs += s.eigenvalue_repairs;
  total->max_jitter = std::max(total->max_jitter, s.max_jitter);
  total->clamped_components += s.clamped_components;
  total->non_finite_resets += s.non_finite_resets;
  total->seconds += s.seconds;
}

void CheckRun(const model::ActmModel& model, const std::vector<int>& sensor_states,
              const model::InputProfile& inputs, const Eigen::Ref<const Eigen::MatrixXd>& y,
              const Eigen::Ref<const Eigen::VectorXd>& x0, const char* who) {
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  if (y.rows() != p) throw std::invalid_argument(fmt::format("{}: y has {} rows, expected p = {}", who, y.rows(), p));
  if (y.cols() < 1) throw std::invalid_argument(fmt::format("{}: no measurement step", who));
  if (inputs.NumSteps() < y.cols() - 1)
    throw std::invalid_argument(fmt::format("{}: {} input steps for {} measurement steps", who, inputs.NumSteps(), y.cols()));
  if (x0.size() != n) throw std::invalid_argument(fmt::format("{}: initial estimate of size {}, expected {}", who, x0.size(), n));
  for (int s : sensor_states)
    if (s < 0 || s >= n) throw std::invalid_argument(fmt::format("{}: sensor state {} out of range", who, s));
}

}  // namespace

ReplayRun ReplayObserver(const model::ActmModel& model, const Eigen::Ref<const Eigen::MatrixXd>& L,
                         const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                         const Eigen::Ref<const Eigen::MatrixXd>& y,
                         const Eigen::Ref<const Eigen::VectorXd>& xhat0, PNormBoxProjector* projector,
                         const model::GainSelector* selector) {
  CheckRun(model, sensor_states, inputs, y, xhat0, "ReplayObserver");
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  if (L.rows() != n || L.cols() != p)
    throw std::invalid_argument(fmt::format("ReplayObserver: L is {} x {}, expected {} x {}", L.rows(), L.cols(), n, p));
  const int K = static_cast<int>(y.cols()) - 1;
  ReplayRun run;
  run.estimates.resize(n, K + 1);
  run.estimates.col(0) = xhat0;
  Eigen::VectorXd xhat = xhat0, next(n), innovation(p);
  Eigen::MatrixXd gain_workspace(n, p);  // the fitted schedule's composed gain
  std::vector<int> arrived(p);
  model::StepInputs step;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < K; ++k) {
    inputs.Get(k, &step);
    // Only the columns of L of the sensors whose reading arrived are applied: with
    // multi-rate readings most steps have none (no allocation in the loop).
    int num_arrived = 0;
    for (int i = 0; i < p; ++i) {
      const double yi = y(i, k);
      if (std::isnan(yi)) {
        ++run.skipped;
      } else {
        innovation[i] = yi - xhat[sensor_states[i]];
        arrived[num_arrived++] = i;
        ++run.corrections;
      }
    }
    model.Step(xhat, step, next);
    if (num_arrived > 0) {
      // The scheduled gain of the estimate's regime: a lookup (model/gain_schedule.h).
      int chosen = -1;
      const Eigen::Ref<const Eigen::MatrixXd> gain =
          selector ? Eigen::Ref<const Eigen::MatrixXd>(selector->Select(xhat, &gain_workspace, &chosen)) : L;
      if (chosen >= 0) ++run.scheduled_steps;
      if (num_arrived == p) {
        next.noalias() += gain * innovation;
      } else {
        for (int a = 0; a < num_arrived; ++a) next.noalias() += gain.col(arrived[a]) * innovation[arrived[a]];
      }
    }
    if (projector) projector->Project(next);
    xhat.swap(next);
    run.estimates.col(k + 1) = xhat;
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

ReplayRun ReplayUkf(const model::ActmModel& model, const UnscentedKalmanFilter::Options& options,
                    const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                    const Eigen::Ref<const Eigen::MatrixXd>& y, const Eigen::Ref<const Eigen::VectorXd>& x0) {
  CheckRun(model, sensor_states, inputs, y, x0, "ReplayUkf");
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  const int K = static_cast<int>(y.cols()) - 1;
  auto c_of = [&](const std::vector<int>& rows) {
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<int>(rows.size()), n);
    for (size_t r = 0; r < rows.size(); ++r) C(static_cast<int>(r), sensor_states[rows[r]]) = 1.0;
    return C;
  };
  auto options_of = [&](const std::vector<int>& rows) {
    UnscentedKalmanFilter::Options o = options;
    if (o.measurement_noise.size() != 0) {
      Eigen::MatrixXd R(rows.size(), rows.size());
      for (size_t a = 0; a < rows.size(); ++a)
        for (size_t b = 0; b < rows.size(); ++b) R(a, b) = options.measurement_noise(rows[a], rows[b]);
      o.measurement_noise = R;
    }
    return o;
  };
  std::vector<int> all(p);
  for (int i = 0; i < p; ++i) all[i] = i;
  UnscentedKalmanFilter filter(c_of(all), options_of(all));
  filter.Initialize(x0);
  // Filters on subsets of the sensors, made on first use (key: the valid rows).
  std::map<std::vector<int>, std::unique_ptr<UnscentedKalmanFilter>> partial;
  ReplayRun run;
  run.estimates.resize(n, K + 1);
  run.estimates.col(0) = filter.state();
  model::StepInputs step;
  Eigen::VectorXd ysub;
  std::vector<int> rows;
  const UnscentedKalmanFilter::ProcessFunction process =
      [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> x_next) { model.Step(x, step, x_next); };
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < K; ++k) {
    inputs.Get(k, &step);
    rows.clear();
    for (int i = 0; i < p; ++i)
      if (!std::isnan(y(i, k))) rows.push_back(i);
    run.corrections += static_cast<std::int64_t>(rows.size());
    run.skipped += p - static_cast<std::int64_t>(rows.size());
    if (static_cast<int>(rows.size()) == p) {
      filter.Correct(y.col(k));
    } else if (!rows.empty()) {
      auto& sub = partial[rows];
      if (!sub) sub = std::make_unique<UnscentedKalmanFilter>(c_of(rows), options_of(rows));
      ysub.resize(static_cast<int>(rows.size()));
      for (size_t r = 0; r < rows.size(); ++r) ysub[static_cast<int>(r)] = y(rows[r], k);
      sub->Initialize(filter.state(), filter.covariance());
      sub->Correct(ysub);
      Accumulate(&run.ukf, sub->summary());
      Accumulate(&run.ukf, filter.summary());  // Initialize resets the counters
      filter.Initialize(sub->state(), sub->covariance());
    }
    filter.Predict(process);
    run.estimates.col(k + 1) = filter.state();
  }
  Accumulate(&run.ukf, filter.summary());
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

ErrorReport CompareWithTruth(const Eigen::Ref<const Eigen::MatrixXd>& estimates,
                             const Eigen::Ref<const Eigen::MatrixXd>& truth, int num_sections) {
  const int cols = static_cast<int>(std::min(estimates.cols(), truth.cols()));
  if (estimates.rows() != truth.rows() || cols < 2)
    throw std::invalid_argument(fmt::format("CompareWithTruth: estimates {} x {}, truth {} x {}", estimates.rows(),
                                            estimates.cols(), truth.rows(), truth.cols()));
  // e[k] for k = 1..K (the paper's sum starts at k = 1).
  const Eigen::MatrixXd errors = truth.middleCols(1, cols - 1) - estimates.middleCols(1, cols - 1);
  ErrorReport r;
  r.per_state_rms = PerStateRms(errors);
  r.paper_rmse = PaperRmse(errors);
  r.sections_rmse = r.per_state_rms.head(num_sections).sum();
  return r;
}

std::string ReplaySummaryJson(const model::Scenario& scenario, const MeasurementSeries& m,
                              const std::string& measurements_path, const ReplayRun* observer,
                              const ReplayRun* ukf, const ErrorReport* observer_error,
                              const ErrorReport* ukf_error) {
  const model::Network& net = scenario.network;
  nlohmann::ordered_json j;
  j["format"] = "rampart-estimate-summary";
  j["format_version"] = 1;
  j["scenario"] = scenario.name;
  j["measurements"] = measurements_path;
  j["steps"] = m.last_step;
  j["time_step_s"] = net.time_step;
  const auto counts = m.Counts();
  nlohmann::ordered_json sensors = nlohmann::ordered_json::array();
  std::vector<std::int64_t> totals(kNumSkipReasons, 0);
  std::int64_t saturated_total = 0;  // used, capped at the standing-queue density
  // Readings of steps 0..K-1 feed a correction; the last row (step K) only ends the horizon.
  for (int i = 0; i < m.y.rows(); ++i) {
    nlohmann::ordered_json s;
    s["sensor"] = i + 1;
    s["name"] = scenario.sensors.SensorName(net, i);
    s["column"] = m.columns[i];
    s["unit"] = m.units[i];
    nlohmann::ordered_json by;
    for (int r = 0; r < kNumSkipReasons; ++r) {
      by[ToString(static_cast<SkipReason>(r))] = counts[i][r];
      totals[r] += counts[i][r];
    }
    s["readings"] = by;
    const std::int64_t saturated = i < static_cast<int>(m.saturated.size()) ? m.saturated[i] : 0;
    s["saturated_loop_readings"] = saturated;
    saturated_total += saturated;
    sensors.push_back(s);
  }
  nlohmann::ordered_json tot;
  std::int64_t skipped = 0;
  for (int r = 0; r < kNumSkipReasons; ++r) {
    tot[ToString(static_cast<SkipReason>(r))] = totals[r];
    if (r != 0) skipped += totals[r];
  }
  j["readings"] = {{"used", totals[0]}, {"skipped", skipped}, {"by_reason", tot},
                   {"saturated_loop_readings", saturated_total}};
  j["sensors"] = sensors;
  auto run_json = [&](const ReplayRun& run, const ErrorReport* err, bool is_ukf) {
    nlohmann::ordered_json r;
    r["corrections_applied"] = run.corrections;
    r["corrections_skipped"] = run.skipped;
    r["seconds"] = run.seconds;
    if (!is_ukf) r["scheduled_gain_steps"] = run.scheduled_steps;
    if (is_ukf)
      r["ukf"] = {{"cholesky_failures", run.ukf.cholesky_failures}, {"jitter_retries", run.ukf.jitter_retries},
                  {"eigenvalue_repairs", run.ukf.eigenvalue_repairs}, {"max_jitter", run.ukf.max_jitter},
                  {"clamped_components", run.ukf.clamped_components}, {"non_finite_resets", run.ukf.non_finite_resets}};
    if (err) {
      r["paper_rmse"] = err->paper_rmse;
      r["sections_rmse"] = err->sections_rmse;
      r["per_state_rms"] = std::vector<double>(err->per_state_rms.data(), err->per_state_rms.data() + err->per_state_rms.size());
    }
    return r;
  };
  if (observer) j["observer"] = run_json(*observer, observer_error, false);
  if (ukf) j["ukf"] = run_json(*ukf, ukf_error, true);
  j["warnings"] = m.warnings;
  return j.dump(2) + "\n";
}

}  // namespace rampart::verify
