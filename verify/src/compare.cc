// Observer versus UKF on one run (docs/verification.md, "Comparison"; seed paper
// section IV.B, Table II and Fig. 4).
#include "rampart/verify/compare.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "verify_detail.h"
#include "rampart/model/gain_file.h"
#include "rampart/verify/metrics.h"

namespace rampart::verify {
namespace {

using detail::ToVector;

void Finish(const model::Simulation& sim, EstimatorRun* run) {
  const int K = sim.NumSteps();
  const Eigen::MatrixXd errors = sim.states - run->estimates;
  run->error_norm = errors.colwise().norm().transpose();
  run->per_state_rmse = PerStateRms(errors.rightCols(K));
  run->rmse = run->per_state_rmse.sum();
  run->microseconds_per_step = K > 0 ? 1e6 * run->seconds / K : 0.0;
}

}  // namespace

bool CompareOptions::IsValid(int n, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (initial_estimate.size() != 0 && initial_estimate.size() != n)
    return fail(fmt::format("initial estimate must have size {}, got {}", n, initial_estimate.size()));
  if (initial_estimate.size() != 0 && !initial_estimate.allFinite())
    return fail("initial estimate must be finite");
  if (!(initial_density_fraction >= 0.0 && initial_density_fraction <= 1.0))
    return fail(fmt::format("initial density fraction must be in [0, 1], got {}", initial_density_fraction));
  if (timing_repetitions < 1) return fail("timing repetitions must be >= 1");
  return true;
}

Eigen::MatrixXd RunObserver(const model::ActmModel& model, const model::Simulation& sim,
                            const Eigen::Ref<const Eigen::MatrixXd>& L,
                            const Eigen::Ref<const Eigen::MatrixXd>& C,
                            const Eigen::Ref<const Eigen::VectorXd>& xhat0, const model::GainSelector* selector) {
  const int n = model.num_states(), K = sim.NumSteps();
  if (L.rows() != n || L.cols() != C.rows() || C.cols() != n || C.rows() != sim.measurements.rows() ||
      xhat0.size() != n)
    throw std::invalid_argument(fmt::format(
        "observer: L is {} x {}, C is {} x {}, measurements have {} rows, xhat0 has {} entries (n = {})",
        L.rows(), L.cols(), C.rows(), C.cols(), sim.measurements.rows(), xhat0.size(), n));
  Eigen::MatrixXd xhat(n, K + 1);
  xhat.col(0) = xhat0;
  model::StepInputs in;
  Eigen::VectorXd innovation(C.rows()), next(n);
  Eigen::MatrixXd gain_workspace(n, C.rows());  // the fitted schedule's composed gain
  for (int k = 0; k < K; ++k) {
    sim.inputs.Get(k, &in);
    innovation = sim.measurements.col(k);
    innovation.noalias() -= C * xhat.col(k);
    model.Step(xhat.col(k), in, next);
    if (selector)
      next.noalias() += selector->Select(xhat.col(k), &gain_workspace) * innovation;
    else
      next.noalias() += L * innovation;
    xhat.col(k + 1) = next;
  }
  return xhat;
}

CompareSummary RunComparison(const model::Scenario& scenario, const model::Simulation& sim,
                             const model::GainFile& gains, const CompareOptions& options) {
  const model::ActmModel model(scenario.network);
  const int n = model.num_states(), K = sim.NumSteps();
  std::string error;
  if (!options.IsValid(n, &error)) throw std::invalid_argument("compare options: " + error);
  model::CheckFits(gains, scenario.network, "gain file");
  if (gains.C.rows() != sim.measurements.rows())
    throw std::invalid_argument(fmt::format("gain file has p = {} sensors, the scenario has p = {}",
                                            gains.C.rows(), sim.measurements.rows()));
  CompareSummary s;
  s.scenario_name = scenario.name;
  s.num_states = n;
  s.num_sensors = static_cast<int>(gains.C.rows());
  s.steps = K;
  s.design_seconds = gains.design_seconds;
  s.gains_formulation = gains.formulation;
  s.gains_region = gains.region.name;
  Eigen::VectorXd xhat0 = options.initial_estimate;
  if (xhat0.size() == 0) xhat0 = options.initial_density_fraction * scenario.network.CriticalDensities();
  s.initial_estimate = xhat0;

  // Observer.
  s.observer.name = "L-infinity observer";
  s.observer.seconds = std::numeric_limits<double>::infinity();
  std::optional<model::GainSelector> selector;
  if (gains.schedule.present()) selector.emplace(gains.L, gains.region.upper, gains.schedule);
  for (int rep = 0; rep < options.timing_repetitions; ++rep) {
    const auto start = std::chrono::steady_clock::now();
    s.observer.estimates = RunObserver(model, sim, gains.L, gains.C, xhat0, selector ? &*selector : nullptr);
    s.observer.seconds = std::min(
        s.observer.seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  Finish(sim, &s.observer);

  // UKF.
  UnscentedKalmanFilter::Options uo = options.ukf;
  if (uo.state_lower.size() == 0) {
    uo.state_lower = Eigen::VectorXd::Zero(n);
    uo.state_upper = scenario.network.JamDensities();
  }
  s.ukf_options = uo;
  s.ukf.name = "UKF";
  s.ukf.seconds = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd filtered(n, K + 1);
  for (int rep = 0; rep < options.timing_repetitions; ++rep) {
    UnscentedKalmanFilter ukf(gains.C, uo);
    ukf.Initialize(xhat0);
    model::StepInputs in;
    const UnscentedKalmanFilter::ProcessFunction process =
        [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) {
          model.Step(x, in, out);
        };
    Eigen::MatrixXd estimates(n, K + 1);
    estimates.col(0) = ukf.state();
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < K; ++k) {
      ukf.Correct(sim.measurements.col(k));
      filtered.col(k) = ukf.state();
      sim.inputs.Get(k, &in);
      ukf.Predict(process);
      estimates.col(k + 1) = ukf.state();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (seconds < s.ukf.seconds) s.ukf.seconds = seconds;
    if (rep == 0) {
      s.ukf.estimates = estimates;
      s.ukf_summary = ukf.summary();
      // x[K|K]: one more correction with the last measurement.
      ukf.Correct(sim.measurements.col(K));
      filtered.col(K) = ukf.state();
    }
  }
  Finish(sim, &s.ukf);
  s.ukf_filtered_rmse = PaperRmse((sim.states - filtered).rightCols(K));
  return s;
}

std::string CompareSummary::TableTwo() const {
  using T = PaperTableTwo;
  std::string out;
  out += "Table II: RMSE and running time (paper: MATLAB R2019a, i7-6700; ours: this machine, C++)\n";
  out += fmt::format("  {:<22} {:>10} {:>10} {:>14} {:>14}\n", "estimator", "RMSE", "paper", "time [s]",
                     "paper [s]");
  out += fmt::format("  {:<22} {:>10.4f} {:>10.4f} {:>14.6f} {:>14.3f}\n", "L-infinity observer",
                     observer.rmse, T::kObserverRmse, observer.seconds, T::kObserverSeconds);
  out += fmt::format("  {:<22} {:>10.4f} {:>10.4f} {:>14.6f} {:>14.3f}\n", "UKF", ukf.rmse, T::kUkfRmse,
                     ukf.seconds, T::kUkfSeconds);
  out += fmt::format("  {:<22} {:>10} {:>10} {:>14.6f} {:>14.4f}\n", "gain computation", "", "",
                     design_seconds, T::kGainSeconds);
  out += fmt::format("  UKF / observer time ratio: {:.1f} (paper {:.1f})\n",
                     observer.seconds > 0 ? ukf.seconds / observer.seconds : 0.0,
                     T::kUkfSeconds / T::kObserverSeconds);
  return out;
}

std::string CompareSummary::BriefReport() const {
  return fmt::format("compare: observer RMSE {:.4f} in {:.4f} s, UKF RMSE {:.4f} in {:.4f} s ({} steps)",
                     observer.rmse, observer.seconds, ukf.rmse, ukf.seconds, steps);
}

std::string CompareSummary::FullReport() const {
  std::string out = fmt::format(
      "Observer versus UKF on scenario '{}' (n = {}, p = {}, k_f = {} steps)\n"
      "  gain: formulation '{}', certified on region '{}'\n"
      "  both start from the same xhat[0] (|xhat[0]|_2 = {:.4g}); errors at k = 1..k_f use the\n"
      "  same data y[0..k-1] (UKF: predicted estimate x[k|k-1])\n",
      scenario_name, num_states, num_sensors, steps, gains_formulation, gains_region,
      initial_estimate.norm());
  out += TableTwo();
  out += fmt::format("  UKF with the filtered estimate x[k|k] (one more measurement): RMSE {:.4f}\n",
                     ukf_filtered_rmse);
  out += fmt::format("  UKF settings: alpha = {}, beta = {}, kappa = {}, Q = {} I, R = {} I, P0 = {} I\n",
                     ukf_options.alpha, ukf_options.beta, ukf_options.kappa,
                     ukf_options.process_noise_variance, ukf_options.measurement_noise_variance,
                     ukf_options.initial_covariance_variance);
  out += "  " + ukf_summary.BriefReport() + "\n";
  out += fmt::format("  per step: observer {:.3f} us, UKF {:.3f} us\n", observer.microseconds_per_step,
                     ukf.microseconds_per_step);
  return out;
}

std::string CompareSummary::ToJson() const {
  using T = PaperTableTwo;
  nlohmann::json j;
  j["format"] = "rampart-compare-report";
  j["version"] = 1;
  j["scenario"] = scenario_name;
  j["num_states"] = num_states;
  j["num_sensors"] = num_sensors;
  j["steps"] = steps;
  j["gains"] = {{"formulation", gains_formulation}, {"region", gains_region}, {"design_seconds", design_seconds}};
  j["initial_estimate"] = ToVector(initial_estimate);
  auto run_json = [&](const EstimatorRun& r, double paper_rmse, double paper_seconds) {
    return nlohmann::json{{"name", r.name},
                          {"rmse", r.rmse},
                          {"per_state_rmse", ToVector(r.per_state_rmse)},
                          {"seconds", r.seconds},
                          {"microseconds_per_step", r.microseconds_per_step},
                          {"paper_rmse", paper_rmse},
                          {"paper_seconds", paper_seconds}};
  };
  j["observer"] = run_json(observer, T::kObserverRmse, T::kObserverSeconds);
  j["ukf"] = run_json(ukf, T::kUkfRmse, T::kUkfSeconds);
  j["ukf"]["filtered_rmse"] = ukf_filtered_rmse;
  j["ukf"]["settings"] = {{"alpha", ukf_options.alpha},
                          {"beta", ukf_options.beta},
                          {"kappa", ukf_options.kappa},
                          {"process_noise_variance", ukf_options.process_noise_variance},
                          {"measurement_noise_variance", ukf_options.measurement_noise_variance},
                          {"initial_covariance_variance", ukf_options.initial_covariance_variance},
                          {"clamp_sigma_points", ukf_options.clamp_sigma_points}};
  j["ukf"]["events"] = {{"cholesky_failures", ukf_summary.cholesky_failures},
                        {"jitter_retries", ukf_summary.jitter_retries},
                        {"eigenvalue_repairs", ukf_summary.eigenvalue_repairs},
                        {"max_jitter", ukf_summary.max_jitter},
                        {"clamped_components", ukf_summary.clamped_components},
                        {"non_finite_resets", ukf_summary.non_finite_resets}};
  j["paper"] = {{"observer_rmse", T::kObserverRmse},
                {"observer_seconds", T::kObserverSeconds},
                {"ukf_rmse", T::kUkfRmse},
                {"ukf_seconds", T::kUkfSeconds},
                {"gain_seconds", T::kGainSeconds}};
  j["time_ratio_ukf_over_observer"] = observer.seconds > 0 ? ukf.seconds / observer.seconds : 0.0;
  return j.dump(2);
}

}  // namespace rampart::verify
