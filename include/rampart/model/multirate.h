// Multi-rate, causal sensor readings on the model's step grid (docs/file-formats.md,
// "Sensor periods"; docs/lmi-derivations.md, "Multi-rate corrections").
//
// A sensor with period P (seconds, a multiple of the step T) reports one aggregate per
// interval [t0, t0 + P): the mean over the states x[t0/T], ..., x[(t0 + P)/T - 1].
// That reading is usable from the step after its interval ends, step k = (t0 + P)/T:
// the estimate x^[k + 1] may use it, x^[k] may not. Between readings a sensor gives
// nothing (NaN on the grid), and the observer and the filters correct with it only at
// the step its new reading arrives. This is the one alignment rule of rampart: the
// simulated protocol (verify/estimation_study.h) and detector-data import both call it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rampart::model {

/// Periods of the sensors (in row order of C), in steps (>= 1), with the phase of
/// each: interval j of sensor i covers steps offset_i + j P_i .. offset_i + (j+1) P_i - 1.
struct SensorSchedule {
  std::vector<int> period_steps;
  std::vector<int> offset_steps;  ///< empty means 0 for every sensor; else 0 <= offset < period

  int NumSensors() const { return static_cast<int>(period_steps.size()); }
  int Offset(int sensor) const { return offset_steps.empty() ? 0 : offset_steps[sensor]; }
  /// True when sensor i's reading of the interval ending at step k - 1 arrives at step k.
  bool Arrives(int sensor, int k) const {
    const int s = k - Offset(sensor);
    return s > 0 && s % period_steps[sensor] == 0;
  }
  /// True when every sensor reads at every step (P = 1, offset 0): the paper's setting.
  bool IsEveryStep() const;
  /// Least common multiple of the periods (the schedule repeats with it), capped at
  /// `cap` (returns cap + 1 when the true value is larger).
  long long Hyperperiod(long long cap = 1000000) const;
  /// The distinct sets of sensors whose reading arrives at one step, over one
  /// hyperperiod after the first arrival: each entry has p flags. Includes the empty
  /// set when some step has no arrival.
  std::vector<std::vector<bool>> ArrivalPatterns() const;
  /// Throws rampart::InputError naming `source` and `field[i]` for a period < 1 or a
  /// bad offset, or a size other than `num_sensors`.
  void Validate(int num_sensors, const std::string& source, const std::string& field) const;
};

/// Periods given in seconds to steps. Throws rampart::InputError naming `source` and
/// "field[i]" (1-based) when a period is not finite, not positive, or not a whole
/// multiple of `time_step_seconds` (relative tolerance 1e-9).
std::vector<int> PeriodsInSteps(const std::vector<double>& periods_seconds, double time_step_seconds,
                                const std::string& source, const std::string& field);

/// The step from which a reading whose interval ends at `interval_end_seconds` is
/// usable: the first k with k T >= interval_end (an end on the grid, t = k T, gives k;
/// an end between grid points is rounded up, 1e-9 T tolerance). Throws
/// std::invalid_argument for a negative or non-finite time.
int UsableStep(double interval_end_seconds, double time_step_seconds);

/// One time-stamped aggregate of one sensor: the mean over [start_seconds, end_seconds).
struct IntervalReading {
  int sensor = 0;  ///< row of C, 0-based
  double start_seconds = 0.0;
  double end_seconds = 0.0;
  double value = 0.0;  ///< NaN for a missing reading (kept NaN on the grid)
};

/// Places readings on the grid 0..last_step causally: out(sensor, UsableStep(end)) =
/// value, NaN elsewhere (p x (last_step + 1)). A later reading arriving at the same
/// step as an earlier one of the same sensor replaces it. Throws rampart::InputError
/// naming `source` for a sensor out of range, an interval with end < start, or a
/// reading usable after `last_step` ("readings after the horizon").
Eigen::MatrixXd AlignCausal(const std::vector<IntervalReading>& readings, int num_sensors, int last_step,
                            double time_step_seconds, const std::string& source);

/// Aggregates per-step values (p x (K + 1), column k at time k T, e.g. C x[k] from a
/// simulation or a SUMO loop's 1 s data) into the causal multi-rate series: column k is
/// the mean of the interval that ended at step k - 1 for every sensor that arrives at
/// k (SensorSchedule::Arrives), NaN otherwise. NaN inputs inside an interval are left
/// out of its mean; an interval with no number gives NaN. Throws std::invalid_argument
/// when the schedule has another number of sensors than `per_step` has rows.
Eigen::MatrixXd AggregateCausal(const Eigen::Ref<const Eigen::MatrixXd>& per_step, const SensorSchedule& schedule);

}  // namespace rampart::model
