// The `--sensor-periods`-style options of the CLI (estimate, design --weights-periods):
// periods in seconds, one for every sensor or one per sensor, applied to per-step
// readings with the causal alignment rule of model/multirate.h.
#pragma once

#include <string>
#include <vector>

#include "rampart/model/multirate.h"
#include "rampart/verify/replay.h"

namespace rampart::cli {

/// The schedule of `periods_s` (empty: every sensor every step) for `num_sensors`
/// sensors; when not every step, `series->y` becomes the causal multi-rate readings
/// (AggregateCausal). Throws rampart::InputError naming `option`.
inline model::SensorSchedule ApplySensorPeriods(const std::vector<double>& periods_s, int num_sensors,
                                                double time_step, const std::string& option,
                                                verify::MeasurementSeries* series) {
  model::SensorSchedule schedule;
  schedule.period_steps.assign(num_sensors, 1);
  if (periods_s.empty()) return schedule;
  std::vector<double> periods = periods_s;
  if (periods.size() == 1) periods.assign(num_sensors, periods[0]);
  schedule.period_steps = model::PeriodsInSteps(periods, time_step, option, option);
  schedule.Validate(num_sensors, option, option);
  series->y = model::AggregateCausal(series->y, schedule);
  return schedule;
}

}  // namespace rampart::cli
