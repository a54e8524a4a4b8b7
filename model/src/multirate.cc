// Multi-rate causal alignment of sensor readings (include/rampart/model/multirate.h).
#include "rampart/model/multirate.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>

#include "rampart/model/input_error.h"

namespace rampart::model {

bool SensorSchedule::IsEveryStep() const {
  for (int i = 0; i < NumSensors(); ++i)
    if (period_steps[i] != 1 || Offset(i) != 0) return false;
  return true;
}

long long SensorSchedule::Hyperperiod(long long cap) const {
  long long h = 1;
  for (int p : period_steps) {
    h = std::lcm(h, static_cast<long long>(p));
    if (h > cap) return cap + 1;
  }
  return h;
}

std::vector<std::vector<bool>> SensorSchedule::ArrivalPatterns() const {
  const int p = NumSensors();
  const long long h = Hyperperiod();
  if (h > 1000000) throw std::invalid_argument("sensor schedule: hyperperiod above 1e6 steps");
  int start = 1;
  for (int i = 0; i < p; ++i) start = std::max(start, Offset(i) + 1);
  std::set<std::vector<bool>> seen;
  std::vector<bool> mask(p);
  for (long long k = start; k < start + h; ++k) {
    for (int i = 0; i < p; ++i) mask[i] = Arrives(i, static_cast<int>(k));
    seen.insert(mask);
  }
  return {seen.begin(), seen.end()};
}

void SensorSchedule::Validate(int num_sensors, const std::string& source, const std::string& field) const {
  if (NumSensors() != num_sensors)
    throw InputError(source, field, fmt::format("{} periods (one per sensor)", num_sensors),
                     std::to_string(NumSensors()));
  if (!offset_steps.empty() && static_cast<int>(offset_steps.size()) != num_sensors)
    throw InputError(source, field + " offsets", fmt::format("{} offsets", num_sensors),
                     std::to_string(offset_steps.size()));
  for (int i = 0; i < num_sensors; ++i) {
    if (period_steps[i] < 1)
      throw InputError(source, fmt::format("{}[{}]", field, i + 1), "a period of at least one step",
                       std::to_string(period_steps[i]));
    if (Offset(i) < 0 || Offset(i) >= period_steps[i])
      throw InputError(source, fmt::format("{} offset [{}]", field, i + 1),
                       fmt::format("an offset in 0..{} steps", period_steps[i] - 1), std::to_string(Offset(i)));
  }
}

std::vector<int> PeriodsInSteps(const std::vector<double>& periods_seconds, double time_step,
                                const std::string& source, const std::string& field) {
  std::vector<int> out;
  out.reserve(periods_seconds.size());
  for (size_t i = 0; i < periods_seconds.size(); ++i) {
    const double s = periods_seconds[i];
    const std::string name = fmt::format("{}[{}]", field, i + 1);
    if (!std::isfinite(s) || s <= 0.0)
      throw InputError(source, name, "a positive period [s]", fmt::format("{}", s));
    const double steps = s / time_step;
    const double rounded = std::round(steps);
    if (rounded < 1.0 || std::fabs(steps - rounded) > 1e-9 * std::max(1.0, rounded) || rounded > 1e8)
      throw InputError(source, name, fmt::format("a whole multiple of the step T = {} s", time_step),
                       fmt::format("{} s ({} steps)", s, steps));
    out.push_back(static_cast<int>(rounded));
  }
  return out;
}

int UsableStep(double interval_end_seconds, double time_step) {
  if (!std::isfinite(interval_end_seconds) || interval_end_seconds < 0.0 || !(time_step > 0.0))
    throw std::invalid_argument(fmt::format("UsableStep: interval end {} s, T = {} s", interval_end_seconds, time_step));
  const double k = interval_end_seconds / time_step;
  const double below = std::floor(k);
  return static_cast<int>(k - below <= 1e-9 ? below : below + 1.0);
}

Eigen::MatrixXd AlignCausal(const std::vector<IntervalReading>& readings, int num_sensors, int last_step,
                            double time_step, const std::string& source) {
  Eigen::MatrixXd out =
      Eigen::MatrixXd::Constant(num_sensors, last_step + 1, std::numeric_limits<double>::quiet_NaN());
  for (size_t r = 0; r < readings.size(); ++r) {
    const IntervalReading& x = readings[r];
    const std::string field = fmt::format("reading {}", r + 1);
    if (x.sensor < 0 || x.sensor >= num_sensors)
      throw InputError(source, field, fmt::format("a sensor in 1..{}", num_sensors), std::to_string(x.sensor + 1));
    if (!std::isfinite(x.start_seconds) || !std::isfinite(x.end_seconds) || x.end_seconds < x.start_seconds ||
        x.start_seconds < 0.0)
      throw InputError(source, field, "an interval 0 <= start <= end [s]",
                       fmt::format("[{}, {}]", x.start_seconds, x.end_seconds));
    const int k = UsableStep(x.end_seconds, time_step);
    if (k > last_step)
      throw InputError(source, field,
                       fmt::format("a reading usable by the horizon, step {} ({} s)", last_step, last_step * time_step),
                       fmt::format("a reading after the horizon (interval ends at {} s, usable at step {})",
                                   x.end_seconds, k));
    out(x.sensor, k) = x.value;
  }
  return out;
}

Eigen::MatrixXd AggregateCausal(const Eigen::Ref<const Eigen::MatrixXd>& per_step, const SensorSchedule& schedule) {
  const int p = static_cast<int>(per_step.rows()), cols = static_cast<int>(per_step.cols());
  if (schedule.NumSensors() != p)
    throw std::invalid_argument(
        fmt::format("AggregateCausal: schedule of {} sensors for {} rows", schedule.NumSensors(), p));
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(p, cols, std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < p; ++i) {
    const int period = schedule.period_steps[i];
    for (int k = 1; k < cols; ++k) {
      if (!schedule.Arrives(i, k)) continue;
      double sum = 0.0;
      int count = 0;
      for (int j = k - period; j < k; ++j) {
        if (j < 0 || std::isnan(per_step(i, j))) continue;
        sum += per_step(i, j);
        ++count;
      }
      if (count > 0) out(i, k) = sum / count;
    }
  }
  return out;
}

}  // namespace rampart::model
