// The L-infinity observer against the UKF on one simulated run: the seed paper's
// Table II and Fig. 4 (docs/verification.md, "Comparison").
//
// Both estimators start from the same estimate xhat[0] and use the same data; at
// step k both have seen y[0..k] when they produce the estimate of x[k+1]:
//   observer  xhat[k+1] = F(xhat[k], u[k]) + L (y[k] - C xhat[k])
//   UKF       Correct(y[k]) -> x[k|k], Predict(u[k]) -> x[k+1|k]
// so the errors compared are e[k] = x[k] - xhat[k] for k = 1..k_f (the UKF's
// predicted estimate); the UKF's filtered estimate x[k|k] (one more measurement)
// is reported beside it.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/ukf.h"

namespace rampart::verify {

/// The paper's Table II (seed paper section IV.B; MATLAB R2019a on an i7-6700).
struct PaperTableTwo {
  static constexpr double kObserverRmse = 0.0868;
  static constexpr double kObserverSeconds = 3.422;
  static constexpr double kUkfRmse = 0.1589;
  static constexpr double kUkfSeconds = 70.635;
  static constexpr double kGainSeconds = 0.0993;  ///< SDPNAL+
};

struct CompareOptions {
  /// UKF settings; the defaults are the paper's. The box is set from the network.
  UnscentedKalmanFilter::Options ukf;
  /// xhat[0] for both estimators; empty means every density at
  /// initial_density_fraction * its critical density (a free-flow guess that
  /// uses no knowledge of x[0]).
  Eigen::VectorXd initial_estimate;
  double initial_density_fraction = 0.5;
  /// Timed repetitions of each estimator (the reported time is the fastest).
  int timing_repetitions = 3;
  bool IsValid(int num_states, std::string* error) const;
};

/// One estimator's run.
struct EstimatorRun {
  std::string name;
  Eigen::MatrixXd estimates;       ///< n x (K+1), column k = xhat[k]
  Eigen::VectorXd error_norm;      ///< size K+1, |e[k]|_2
  Eigen::VectorXd per_state_rmse;  ///< size n, over k = 1..K
  double rmse = 0.0;               ///< the paper's: sum of per-state RMS
  double seconds = 0.0;            ///< wall time of the K estimator steps
  double microseconds_per_step = 0.0;
};

struct CompareSummary {
  std::string scenario_name;
  int num_states = 0, num_sensors = 0, steps = 0;
  EstimatorRun observer, ukf;
  double ukf_filtered_rmse = 0.0;       ///< with x[k|k] instead of x[k|k-1]
  UnscentedKalmanFilter::Summary ukf_summary;
  UnscentedKalmanFilter::Options ukf_options;
  double design_seconds = 0.0;          ///< from the gain file
  std::string gains_formulation, gains_region;
  Eigen::VectorXd initial_estimate;

  /// Table II with our numbers beside the paper's.
  std::string TableTwo() const;
  std::string BriefReport() const;
  std::string FullReport() const;
  /// The compare report (docs/file-formats.md, "compare report").
  std::string ToJson() const;
};

/// Runs the observer of `gains` and the UKF on `simulation` (states, inputs and
/// measurements of `scenario`). Throws std::invalid_argument on mismatched sizes.
CompareSummary RunComparison(const model::Scenario& scenario, const model::Simulation& simulation,
                             const model::GainFile& gains, const CompareOptions& options);

/// The observer alone: xhat[k+1] = F(xhat[k], u[k]) + L (y[k] - C xhat[k]), from
/// xhat0 over the simulation's K steps; returns n x (K+1) estimates. With `selector` (a
/// gain file's schedule, model/gain_schedule.h) the gain of step k is selector->Select(xhat[k]).
Eigen::MatrixXd RunObserver(const model::ActmModel& model, const model::Simulation& simulation,
                            const Eigen::Ref<const Eigen::MatrixXd>& L,
                            const Eigen::Ref<const Eigen::MatrixXd>& C,
                            const Eigen::Ref<const Eigen::VectorXd>& xhat0,
                            const model::GainSelector* selector = nullptr);

}  // namespace rampart::verify
