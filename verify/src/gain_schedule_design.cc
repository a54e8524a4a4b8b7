// The offline design of a regime-scheduled gain (include/rampart/verify/gain_schedule_design.h).
#include "rampart/verify/gain_schedule_design.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

namespace rampart::verify {

bool GainScheduleOptions::IsValid(std::string* error) const {
  std::string e;
  if (!(process_noise_variance > 0.0) || !std::isfinite(process_noise_variance))
    e = "process_noise_variance must be a finite number > 0";
  else if (!(measurement_noise_variance > 0.0) || !std::isfinite(measurement_noise_variance))
    e = "measurement_noise_variance must be a finite number > 0";
  else if (correction_interval_steps < 1)
    e = "correction_interval_steps must be >= 1";
  else if (min_class_steps < 0)
    e = "min_class_steps must be >= 0";
  else if (!(key_threshold_fraction >= 0.0 && key_threshold_fraction < 1.0))
    e = "key_threshold_fraction must be in [0, 1)";
  else if (!(jacobian_step_veh_per_m > 0.0))
    e = "jacobian_step_veh_per_m must be > 0";
  if (error) *error = e;
  return e.empty();
}

namespace {

struct KeyData {
  std::vector<int> sections;
  std::int64_t steps = 0;
  Eigen::MatrixXd jacobian_sum;
};

}  // namespace

model::GainSchedule DesignGainSchedule(const model::ActmModel& model, const model::GainFile& gains,
                                       const std::vector<TrainingRun>& runs, const GainScheduleOptions& options,
                                       std::vector<std::string>* notes) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("DesignGainSchedule: " + error);
  const model::Network& net = model.network();
  const int n = model.num_states(), N = net.num_sections;
  if (N > 64) throw std::invalid_argument("DesignGainSchedule: a schedule's key covers at most 64 sections");
  if (gains.region.upper.size() != n || gains.C.cols() != n)
    throw std::invalid_argument("DesignGainSchedule: the gain file does not fit the model");
  const double h = options.jacobian_step_veh_per_m;
  const Eigen::VectorXd thresholds =
      model::ScheduleKeyThresholds(gains.region.upper, net.JamDensities(), options.key_threshold_fraction, N);
  std::map<std::uint64_t, KeyData> keys;
  Eigen::VectorXd x(n), plus(n), minus(n);
  model::StepInputs step;
  for (const TrainingRun& run : runs) {
    if (run.truth.rows() != n) throw std::invalid_argument("DesignGainSchedule: a training truth of the wrong size");
    const int K = static_cast<int>(run.truth.cols()) - 1;
    for (int k = 0; k < K && k < run.inputs.NumSteps(); ++k) {
      std::uint64_t key = 0;
      for (int i = 0; i < N; ++i)
        if (run.truth(i, k) > thresholds[i]) key |= std::uint64_t{1} << i;
      if (key == 0) continue;
      KeyData& d = keys[key];
      if (d.steps == 0) {
        d.jacobian_sum = Eigen::MatrixXd::Zero(n, n);
        for (int i = 0; i < N; ++i)
          if (key >> i & 1) d.sections.push_back(i + 1);
      }
      ++d.steps;
      run.inputs.Get(k, &step);
      x = run.truth.col(k);
      for (int j = 0; j < n; ++j) {
        const double xj = x[j];
        x[j] = xj + h;
        model.Step(x, step, plus);
        x[j] = xj - h;
        model.Step(x, step, minus);
        x[j] = xj;
        d.jacobian_sum.col(j) += (plus - minus) / (2.0 * h);
      }
    }
  }
  const std::int64_t min_steps = options.min_class_steps > 0 ? options.min_class_steps : options.correction_interval_steps;
  std::vector<std::pair<std::uint64_t, const KeyData*>> order;
  for (const auto& [key, d] : keys)
    if (d.steps >= min_steps) order.emplace_back(key, &d);
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.second->steps > b.second->steps; });
  model::GainSchedule s;
  s.num_sections = N;
  s.process_noise_variance = options.process_noise_variance;
  s.measurement_noise_variance = options.measurement_noise_variance;
  s.correction_interval_steps = options.correction_interval_steps;
  s.kalman_rows_margin = options.kalman_rows_margin;
  s.key_threshold_fraction = options.key_threshold_fraction;
  s.key_thresholds = thresholds;
  s.procedure = fmt::format(
      "per class of congested sections (above rho_c + {:g} (rho_m - rho_c)) of the training truth with at least {} steps: the mean central-difference "
      "Jacobian of the ACTM step, and its steady-state Kalman gain with Q = {:.0e} I, R = {:.0e} I, a reading every "
      "{} steps; {}",
      options.key_threshold_fraction, min_steps, options.process_noise_variance, options.measurement_noise_variance, options.correction_interval_steps,
      options.kalman_rows_margin < 0
          ? std::string("every row")
          : fmt::format("its rows on the queue's tail (the most upstream congested section and {} on either side), "
                        "L0's elsewhere",
                        options.kalman_rows_margin));
  for (const TrainingRun& run : runs) s.training_runs.push_back(run.name);
  for (const auto& [key, d] : order) {
    model::GainSchedule::Class c;
    c.congested_sections = d->sections;
    c.training_steps = d->steps;
    c.jacobian = d->jacobian_sum / static_cast<double>(d->steps);
    if (!model::ScheduledClassGain(s, c, gains.L, gains.C, &c.L)) {
      if (notes) notes->push_back(fmt::format("class {:#x} ({} steps): the Riccati iteration did not settle; left out", key, d->steps));
      continue;
    }
    s.classes.push_back(std::move(c));
  }
  if (notes)
    notes->push_back(fmt::format("{} keys with a congested section in the training truth, {} with >= {} steps, {} designed",
                                 keys.size(), order.size(), min_steps, s.classes.size()));
  return s;
}

}  // namespace rampart::verify
