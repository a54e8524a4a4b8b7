// Disturbance weights from a training run (include/rampart/model/noise_weights.h,
// docs/lmi-derivations.md "Weights from data").
#include "rampart/model/noise_weights.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/random.h"

namespace rampart::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// FNV-1a over the bytes of the doubles of `m`, column by column, continuing `h`.
std::uint64_t Fingerprint(std::uint64_t h, const Eigen::Ref<const MatrixXd>& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      const double v = m(i, j);
      unsigned char bytes[sizeof(double)];
      std::memcpy(bytes, &v, sizeof(double));
      for (unsigned char b : bytes) {
        h ^= b;
        h *= 1099511628211ull;
      }
    }
  return h;
}

std::string Range(const VectorXd& v, int begin, int count) {
  if (count <= 0) return "none";
  const auto seg = v.segment(begin, count);
  return fmt::format("{:.2e} to {:.2e}", seg.minCoeff(), seg.maxCoeff());
}

}  // namespace

bool NoiseWeightOptions::IsValid(std::string* error) const {
  if (horizon_steps < 1) {
    if (error) *error = fmt::format("the model-error horizon must be at least 1 step (got {})", horizon_steps);
    return false;
  }
  if (!(floor_relative > 0.0 && floor_relative <= 1.0)) {
    if (error) *error = fmt::format("the weight floor must be in (0, 1] (got {})", floor_relative);
    return false;
  }
  return true;
}

double NoiseWeights::Scale() const {
  double s = 0.0;
  if (model_error_std.size()) s = std::max(s, model_error_std.maxCoeff());
  if (sensor_error_std.size()) s = std::max(s, sensor_error_std.maxCoeff());
  return s;
}

void NoiseWeights::DisturbanceMatrices(MatrixXd* Bw, MatrixXd* Dw) const {
  const int n = static_cast<int>(model_error_std.size()), p = static_cast<int>(sensor_error_std.size());
  const double s = Scale();
  const double floor = options.floor_relative;
  auto weight = [&](double sigma) { return s > 0.0 ? std::max(sigma / s, floor) : 1.0; };
  *Bw = MatrixXd::Zero(n, n + p);
  *Dw = MatrixXd::Zero(p, n + p);
  for (int j = 0; j < n; ++j) (*Bw)(j, j) = weight(model_error_std[j]);
  for (int i = 0; i < p; ++i) (*Dw)(i, n + i) = weight(sensor_error_std[i]);
}

std::string NoiseWeights::Report(const model::Network& net) const {
  const int N = net.num_sections, n = net.NumStates();
  std::string from = source == "protocol" ? fmt::format("the protocol's training run (seed {})", training_seed)
                                          : fmt::format("the training run in '{}'", directory);
  return fmt::format(
      "noise weights from {}: {} steps, {} readings; model error ({}-step prediction from the truth) sections {}, "
      "ramps {}; reading error (causal reading - truth) {}; Bw, Dw = diag / {:.3e} (floor {:g})\n",
      from, training_steps, readings_used, options.horizon_steps, Range(model_error_std, 0, N),
      Range(model_error_std, N, n - N), Range(sensor_error_std, 0, static_cast<int>(sensor_error_std.size())), Scale(),
      options.floor_relative);
}

// The header's sigma_d (H-step prediction from the true state, the estimators' inputs)
// and sigma_v (causal reading against the truth at the step it is used).
NoiseWeights EstimateNoiseWeights(const model::ActmModel& model, const model::InputProfile& u,
                                  const Eigen::Ref<const MatrixXd>& truth, const Eigen::Ref<const MatrixXd>& readings,
                                  const std::vector<int>& sensor_states, const NoiseWeightOptions& options,
                                  const std::string& source) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(source, "noise weights", error);
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  const int K = static_cast<int>(truth.cols()) - 1, H = options.horizon_steps;
  if (truth.rows() != n || K < 1)
    throw InputError(source, "truth", fmt::format("{} states over at least 2 steps", n),
                     fmt::format("{} x {}", truth.rows(), truth.cols()));
  if (!truth.allFinite()) throw InputError(source, "truth", "finite densities", "NaN or infinity");
  if (readings.rows() != p || readings.cols() != truth.cols())
    throw InputError(source, "readings", fmt::format("{} x {} (sensors x steps of the truth)", p, truth.cols()),
                     fmt::format("{} x {}", readings.rows(), readings.cols()));
  if (u.NumSteps() < K) throw InputError(source, "inputs", fmt::format("{} steps", K), std::to_string(u.NumSteps()));
  if (H > K) throw InputError(source, "horizon", fmt::format("at most {} steps (the run's length)", K), std::to_string(H));
  NoiseWeights w;
  w.options = options;
  w.training_steps = K;
  VectorXd sum = VectorXd::Zero(n), x(n), next(n);
  model::StepInputs step;
  for (int k = 0; k + H <= K; ++k) {
    x = truth.col(k);
    for (int h = 0; h < H; ++h) {
      u.Get(k + h, &step);
      model.Step(x, step, next);
      x.swap(next);
    }
    sum += (truth.col(k + H) - x).cwiseAbs2();
  }
  w.model_error_std = (sum / (K - H + 1)).cwiseSqrt();
  w.sensor_error_std = VectorXd::Zero(p);
  for (int i = 0; i < p; ++i) {
    double s2 = 0.0;
    long long count = 0;
    for (int k = 0; k <= K; ++k) {
      const double y = readings(i, k);
      if (std::isnan(y)) continue;
      const double e = y - truth(sensor_states[i], k);
      s2 += e * e;
      ++count;
    }
    if (count == 0) throw InputError(source, fmt::format("readings[{}]", i + 1), "at least one reading", "none");
    w.sensor_error_std[i] = std::sqrt(s2 / count);
    w.readings_used += count;
  }
  std::uint64_t h = 14695981039346656037ull;
  h = Fingerprint(h, truth);
  h = Fingerprint(h, u.u.leftCols(K));
  h = Fingerprint(h, u.beta.leftCols(K));
  // Readings: NaN has many bit patterns; hash the positions that have a number.
  MatrixXd r = readings;
  for (Eigen::Index j = 0; j < r.cols(); ++j)
    for (Eigen::Index i = 0; i < r.rows(); ++i)
      if (std::isnan(r(i, j))) r(i, j) = -1.0;
  w.data_fingerprint = Fingerprint(h, r);
  return w;
}

NoiseWeights NoiseWeightsFromProtocol(const model::Scenario& scenario, const NoiseWeightOptions& options) {
  if (!scenario.estimation.present)
    throw InputError(scenario.source, "estimation",
                     "an estimation section (the protocol's training run gives the weights)", "none");
  const model::ProtocolRun run = model::SimulateProtocol(scenario, scenario.estimation.training_seed);
  const model::ActmModel model(scenario.network);
  NoiseWeights w = EstimateNoiseWeights(model, run.estimator_inputs, run.truth.states, run.readings,
                                        scenario.sensors.StateIndices(scenario.network), options,
                                        scenario.source + " (training run)");
  w.source = "protocol";
  w.training_seed = scenario.estimation.training_seed;
  w.sensor_periods_steps = run.schedule.period_steps;
  return w;
}

std::uint64_t DisturbanceTrainingSeed(const Scenario& scenario) {
  return scenario.estimation.present ? scenario.estimation.training_seed : DeriveSeed(scenario.seed, 101);
}

VectorXd DisturbanceChannelRms(const Scenario& scenario, std::uint64_t seed, std::string* source) {
  const ProtocolRun run = SimulateProtocol(scenario, seed);
  const ActmModel model(scenario.network);
  const std::vector<int> states = scenario.sensors.StateIndices(scenario.network);
  const int n = model.num_states(), p = static_cast<int>(states.size());
  const int K = static_cast<int>(run.truth.states.cols()) - 1;
  if (K < 1) throw InputError(scenario.source, "steps", "at least 1 step for the disturbance scale", std::to_string(K));
  VectorXd sum1 = VectorXd::Zero(n), sum2 = VectorXd::Zero(p), next(n);
  VectorXd held = VectorXd::Constant(p, std::numeric_limits<double>::quiet_NaN());
  std::vector<long long> count2(p, 0);
  StepInputs step;
  for (int k = 0; k < K; ++k) {
    const auto x = run.truth.states.col(k);
    run.estimator_inputs.Get(k, &step);
    model.Step(x, step, next);
    sum1 += (run.truth.states.col(k + 1) - next).cwiseAbs2();
    for (int i = 0; i < p; ++i) {
      if (!std::isnan(run.readings(i, k))) held[i] = run.readings(i, k);
      if (std::isnan(held[i])) continue;
      const double e = held[i] - x[states[i]];
      sum2[i] += e * e;
      ++count2[i];
    }
  }
  VectorXd rms(n + p);
  rms.head(n) = (sum1 / K).cwiseSqrt();
  for (int i = 0; i < p; ++i) rms[n + i] = count2[i] > 0 ? std::sqrt(sum2[i] / count2[i]) : 0.0;
  if (source)
    *source = scenario.estimation.present
                  ? fmt::format("root mean square on the protocol's training run (seed {}), estimate = truth", seed)
                  : fmt::format("root mean square on a run of the paper's setting (seed {}), estimate = truth", seed);
  return rms;
}

}  // namespace rampart::model
