// Runs of the estimation protocol (include/rampart/model/protocol.h).
#include "rampart/model/protocol_run.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "rampart/model/input_error.h"
#include "rampart/model/one_based.h"
#include "rampart/model/random.h"
#include "rampart/model/scenario.h"
#include "rampart/io/enum_names.h"

namespace rampart::model {
namespace {

// Seed streams of a protocol run (streams 1 and 2 are the generator and the noise).
constexpr std::uint64_t kStreamInputError = 3, kStreamDisturbance = 4, kStreamSplit = 5, kStreamCapacity = 6;

// AR(1) with unit variance and correlation time tau, clipped to +-3 (bounded).
class BoundedAr1 {
 public:
  BoundedAr1(std::uint64_t seed, double time_step, double tau)
      : random_(seed), a_(std::exp(-time_step / tau)), b_(std::sqrt(1.0 - a_ * a_)), z_(random_.Normal()) {}
  double Next() {
    const double out = std::clamp(z_, -3.0, 3.0);
    z_ = a_ * z_ + b_ * random_.Normal();
    return out;
  }

 private:
  Random random_;
  double a_, b_, z_;
};

}  // namespace

constexpr io::EnumName<InputKnowledge> kInputKnowledgeNames[] = {
    {InputKnowledge::kTrue, "true"}, {InputKnowledge::kMeasured, "measured"},
    {InputKnowledge::kNominal, "nominal"}};

std::string ToString(InputKnowledge k) { return io::NameOf(k, kInputKnowledgeNames); }

std::string ToString(SplitKnowledge k) { return k == SplitKnowledge::kKnown ? "known" : "nominal"; }

SensorSchedule ScheduleOf(const Scenario& scenario) {
  SensorSchedule s;
  const int p = scenario.sensors.NumSensors();
  if (!scenario.estimation.present || scenario.estimation.sensor_periods_s.empty()) {
    s.period_steps.assign(p, 1);
    return s;
  }
  s.period_steps = PeriodsInSteps(scenario.estimation.sensor_periods_s, scenario.network.time_step, scenario.source,
                                  "estimation.sensor_periods_s");
  s.Validate(p, scenario.source, "estimation.sensor_periods_s");
  return s;
}

Scenario WithSensorLayout(const Scenario& scenario, const SensorLayout& layout) {
  layout.Validate(scenario.network, "layout");
  Scenario out = scenario;
  out.sensors = layout;
  const std::vector<double>& old = scenario.estimation.sensor_periods_s;
  if (!old.empty()) out.estimation.sensor_periods_s = PeriodsOfLayout(scenario, layout);
  // The scenario's text with the layout: files count from 1 (docs/file-formats.md).
  if (!scenario.json_text.empty()) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(scenario.json_text);
    nlohmann::ordered_json& sensors = j["sensors"];
    sensors["sections"] = OneBased(layout.sections);
    sensors["on_ramps"] = OneBased(layout.on_ramps);
    sensors["off_ramps"] = OneBased(layout.off_ramps);
    if (!old.empty()) j["estimation"]["sensor_periods_s"] = out.estimation.sensor_periods_s;
    out.json_text = j.dump(2) + "\n";
  }
  return out;
}

std::vector<double> PeriodsOfLayout(const Scenario& scenario, const SensorLayout& layout) {
  const std::vector<double>& old = scenario.estimation.sensor_periods_s;
  if (old.empty()) return {};
  // Period of each site of the old layout, and the longest per kind, in C's row order
  // (sections, on-ramps, off-ramps).
  const SensorLayout& own = scenario.sensors;
  const std::vector<const std::vector<int>*> old_kinds = {&own.sections, &own.on_ramps, &own.off_ramps};
  const std::vector<const std::vector<int>*> new_kinds = {&layout.sections, &layout.on_ramps, &layout.off_ramps};
  const double longest = *std::max_element(old.begin(), old.end());
  std::vector<double> periods;
  size_t offset = 0;
  for (size_t kind = 0; kind < 3; ++kind) {
    const std::vector<int>& sites = *old_kinds[kind];
    double kind_longest = 0.0;
    for (size_t i = 0; i < sites.size(); ++i) kind_longest = std::max(kind_longest, old[offset + i]);
    for (int site : *new_kinds[kind]) {
      const auto it = std::find(sites.begin(), sites.end(), site);
      periods.push_back(it != sites.end() ? old[offset + (it - sites.begin())]
                                          : (sites.empty() ? longest : kind_longest));
    }
    offset += sites.size();
  }
  return periods;
}

ProtocolRun SimulateProtocol(const Scenario& scenario_in, std::uint64_t seed, bool paper_setting) {
  Scenario scenario = scenario_in;
  scenario.seed = seed;
  const Network& net = scenario.network;
  const ActmModel model(net);
  ProtocolRun run;
  run.seed = seed;
  const int n = net.NumStates(), K = scenario.steps;
  if (!scenario.estimation.present || paper_setting) {
    run.truth = Simulate(scenario);
    run.estimator_inputs = run.truth.inputs;
    run.readings = run.truth.measurements;
    run.schedule.period_steps.assign(scenario.sensors.NumSensors(), 1);
    run.disturbance = Eigen::MatrixXd::Zero(n, K);
    return run;
  }
  const EstimationProtocol& e = scenario.estimation;
  const double T = net.time_step;
  const double tau = scenario.input_source == InputSource::kGenerator ? scenario.generator.correlation_time_seconds : 60.0;

  // True inputs: the scenario's profile, f_out with capacity fluctuations, beta varying.
  InputProfile truth_in = scenario.BuildInputProfile();
  const InputProfile base = truth_in;
  BoundedAr1 capacity(DeriveSeed(seed, kStreamCapacity), T, tau);
  std::vector<BoundedAr1> split;
  for (int l = 0; l < net.NumOffRamps(); ++l) split.emplace_back(DeriveSeed(DeriveSeed(seed, kStreamSplit), l), T, tau);
  for (int k = 0; k < K; ++k) {
    truth_in.u(1, k) = std::max(0.0, base.u(1, k) * (1.0 + e.capacity_fluctuation_relative * capacity.Next()));
    for (int l = 0; l < net.NumOffRamps(); ++l)
      truth_in.beta(l, k) =
          std::clamp(base.beta(l, k) * (1.0 + e.split_ratio_variation_relative * split[l].Next()), 0.0, 1.0);
  }

  // Truth with the bounded process disturbance.
  run.truth.inputs = truth_in;
  run.truth.states.resize(n, K + 1);
  run.truth.states.col(0) = scenario.initial_state;
  run.truth.boundary_inflow.resize(K);
  run.truth.boundary_outflow.resize(K);
  run.disturbance.resize(n, K);
  const Eigen::VectorXd jam = net.JamDensities();
  Random dist(DeriveSeed(seed, kStreamDisturbance));
  StepInputs step;
  Eigen::VectorXd next(n);
  for (int k = 0; k < K; ++k) {
    truth_in.Get(k, &step);
    model.Step(run.truth.states.col(k), step, next, &run.truth.boundary_inflow[k], &run.truth.boundary_outflow[k]);
    for (int j = 0; j < n; ++j) {
      const double d = e.process_disturbance_veh_per_m * (2.0 * dist.Uniform() - 1.0);
      run.disturbance(j, k) = d;
      run.max_disturbance = std::max(run.max_disturbance, std::fabs(d));
      next[j] = std::clamp(next[j] + d, 0.0, jam[j]);
    }
    run.truth.states.col(k + 1) = next;
  }

  // Readings: C x + w every step, then the causal aggregate per sensor period.
  const int p = scenario.sensors.NumSensors();
  const std::vector<int> idx = scenario.sensors.StateIndices(net);
  Random noise(DeriveSeed(seed, 2));
  run.truth.measurements.resize(p, K + 1);
  run.truth.noise.resize(p, K + 1);
  run.schedule = ScheduleOf(scenario);
  for (int k = 0; k <= K; ++k)
    for (int i = 0; i < p; ++i) {
      // The noise is of one reading: an aggregate of P steps gets N(0, sigma^2), not sigma^2 / P.
      run.truth.noise(i, k) = 0.0;
      run.truth.measurements(i, k) = run.truth.states(idx[i], k);
    }
  run.readings = AggregateCausal(run.truth.measurements, run.schedule);
  for (int k = 0; k <= K; ++k)
    for (int i = 0; i < p; ++i) {
      const double w = e.measurement_noise_std_veh_per_m * noise.Normal();
      run.truth.noise(i, k) = w;
      run.truth.measurements(i, k) += w;
      if (!std::isnan(run.readings(i, k))) run.readings(i, k) += w;
    }

  // What the estimators are given.
  InputProfile est = truth_in;
  if (e.inputs == InputKnowledge::kNominal) {
    ProfileGeneratorSpec spec = scenario.generator;
    spec.relative_variation = 0.0;
    est = scenario.input_source == InputSource::kGenerator
              ? GenerateInputProfile(net, spec, scenario.split_ratio, scenario.xi, K, seed)
              : base;
  } else if (e.inputs == InputKnowledge::kMeasured) {
    Random err(DeriveSeed(seed, kStreamInputError));
    const int m = net.NumInputs();
    Eigen::VectorXd bias(m);
    for (int r = 0; r < m; ++r) bias[r] = e.demand_bias_relative * (2.0 * err.Uniform() - 1.0);
    for (int k = 0; k < K; ++k)
      for (int r = 0; r < m; ++r) {
        if (r == 1) continue;  // f_out: a capacity, not a measured demand (below)
        est.u(r, k) = std::max(0.0, truth_in.u(r, k) * (1.0 + bias[r] + e.demand_noise_relative * err.Normal()));
      }
  }
  est.u.row(1) = base.u.row(1);  // the nominal downstream capacity, without fluctuations
  if (e.split_ratios == SplitKnowledge::kNominal) est.beta = base.beta;
  else est.beta = truth_in.beta;
  est.Validate(net, "estimator inputs");
  run.estimator_inputs = est;
  return run;
}

}  // namespace rampart::model
