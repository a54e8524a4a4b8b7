// Disturbance weights from a training run (docs/lmi-derivations.md, "Weights from
// data"): per-state model error and per-sensor reading error, measured against the
// training truth, become the columns of Bw and Dw, so that the L-infinity gain trusts
// the model and each sensor in proportion to how good they were on the training run,
// as a Kalman gain trusts Q and R.
//
//   model error of state j   sigma_d[j] = RMS over k of ( x_j[k + H] - F^H(x[k], u^)_j ),
//                            the H-step prediction of the model from the true state with
//                            the estimators' inputs u^ (H = horizon_steps);
//   reading error of sensor i sigma_v[i] = RMS over the steps k where a reading arrives of
//                            ( y_i[k] - x_{s(i)}[k] ): the causal reading against the truth
//                            at the step it is used (noise, interval averaging and staleness);
//   Bw = [diag(sigma_d), 0] / s,  Dw = [0, diag(sigma_v)] / s,  s = max(sigma_d, sigma_v),
// each weight raised to at least floor_relative * s. Z stays z I (the RMSE scores every
// state alike; docs/decisions.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"

namespace rampart::model {

struct NoiseWeightOptions {
  /// H: steps of the model prediction whose error is sigma_d (1: the one-step residual).
  int horizon_steps = 1;
  /// Weights below floor_relative * s are raised to it (a state or sensor that looks exact
  /// on one run is not trusted without bound).
  double floor_relative = 1e-2;
  bool IsValid(std::string* error) const;
};

/// The weights of a design and where they came from (the gain file's "noise_weights").
struct NoiseWeights {
  /// "protocol" (the scenario's simulated training run, re-derivable from the gain file's
  /// scenario) or "directory" (a training run on disk: states.csv, inputs.csv, measurements.csv).
  std::string source;
  std::string directory;            ///< source "directory": the folder as given
  std::uint64_t training_seed = 0;  ///< source "protocol": the protocol's training seed
  NoiseWeightOptions options;
  std::vector<int> sensor_periods_steps;  ///< the readings' periods (causal aggregation)
  Eigen::VectorXd model_error_std;   ///< sigma_d, n entries [veh/m] (before the floor)
  Eigen::VectorXd sensor_error_std;  ///< sigma_v, p entries [veh/m] (before the floor)
  int training_steps = 0;            ///< K of the training run
  long long readings_used = 0;       ///< readings that entered sigma_v
  /// FNV-1a of the training truth, inputs and readings (their doubles, in order).
  std::uint64_t data_fingerprint = 0;

  bool present() const { return model_error_std.size() > 0; }
  /// s = the largest weight.
  double Scale() const;
  /// Bw (n x (n + p)) and Dw (p x (n + p)) of the header's formula.
  void DisturbanceMatrices(Eigen::MatrixXd* Bw, Eigen::MatrixXd* Dw) const;
  /// One line per group: ranges of sigma_d over sections / ramps and of sigma_v.
  std::string Report(const Network& network) const;
};

/// sigma_d and sigma_v of the header from one training run: `truth` n x (K + 1),
/// `estimator_inputs` for steps 0..K-1, causal `readings` p x (K + 1) (NaN = no reading),
/// `sensor_states` the state each sensor measures. Fills every field but source,
/// directory, training_seed and sensor_periods_steps. Throws rampart::InputError naming
/// `source` for sizes that do not fit, a horizon longer than the run, a sensor with no
/// reading, or a non-finite truth.
NoiseWeights EstimateNoiseWeights(const ActmModel& model, const InputProfile& estimator_inputs,
                                  const Eigen::Ref<const Eigen::MatrixXd>& truth,
                                  const Eigen::Ref<const Eigen::MatrixXd>& readings,
                                  const std::vector<int>& sensor_states, const NoiseWeightOptions& options,
                                  const std::string& source);

/// The weights of the scenario's own training run (its estimation protocol, training seed;
/// model/protocol_run.h). Throws rampart::InputError when the scenario has no estimation
/// section (the paper's setting has no model error to measure).
NoiseWeights NoiseWeightsFromProtocol(const Scenario& scenario, const NoiseWeightOptions& options);

/// The scale of each disturbance channel of the coverage check's w = [w1 (n); w2 (p)]
/// (docs/verification.md, "Coverage under the estimation protocol") on one run of the
/// scenario's protocol, with the estimate replaced by the truth (the gain is not known yet):
///   w1_j[k] = x_j[k+1] - F(x[k], u^[k], beta^[k])_j   (process, inputs, split ratios),
///   w2_i[k] = y_i[k] - x_{s(i)}[k]                      (held readings, from the first reading on),
/// returned as root mean squares, n + p entries [veh/m]. The run uses `seed`; its source
/// ("protocol training run, seed S" or the paper's setting) goes to `source`. Used as the
/// objective weights of a grouped switched design, never as part of a claim.
Eigen::VectorXd DisturbanceChannelRms(const Scenario& scenario, std::uint64_t seed, std::string* source);
/// The seed DisturbanceChannelRms uses for a scenario: its estimation section's training seed,
/// or DeriveSeed(scenario.seed, 101) without one (a stream no test run uses).
std::uint64_t DisturbanceTrainingSeed(const Scenario& scenario);

}  // namespace rampart::model
