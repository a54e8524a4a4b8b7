// The offline design of a gain scheduled on the regime (docs/decisions.md, "A gain
// scheduled on the regime"; model/gain_schedule.h): from training runs, the classes of
// congested sections the truth visits and, per class, the steady-state Kalman gain of the
// class's mean Jacobian with Q = q I, R = r I and a reading every H steps.
#pragma once

#include <string>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/gain_file.h"
#include "rampart/model/gain_schedule.h"
#include "rampart/verify/estimation_study.h"

namespace rampart::verify {

struct GainScheduleOptions {
  double process_noise_variance = 1e-6;      ///< q [(veh/m)^2 per step]
  double measurement_noise_variance = 1e-5;  ///< r [(veh/m)^2]
  int correction_interval_steps = 1;         ///< H [steps]
  int kalman_rows_margin = -1;               ///< model::GainSchedule::kalman_rows_margin
  double key_threshold_fraction = 0.0;       ///< model::GainSchedule::key_threshold_fraction
  /// A class is designed when the training truth spends at least this many steps in it
  /// (0: H steps, one correction interval).
  int min_class_steps = 0;
  double jacobian_step_veh_per_m = 1e-6;  ///< central-difference step of dF/dx
  bool IsValid(std::string* error) const;
};

/// Procedure (docs/decisions.md, "A gain scheduled on the regime"):
///   1. at every step k < K of every run, the truth's key: the sections i with
///      x_i[k] > t_i (model::ScheduleKeyThresholds of the region's upper bound, the jam
///      densities and key_threshold_fraction); steps with an empty key are L0's, left out;
///   2. per key, J = the mean over its steps of dF/dx at (x[k], u^[k]) (the estimators'
///      inputs; central differences);
///   3. keys with at least min_class_steps steps are designed, most frequent first (ties: the
///      smaller key), each with model::ScheduledClassGain (gains.L, gains.C, q, r, H); a key whose
///      Riccati iteration does not settle is left out and named in `notes`.
/// The result may have no class (then it is not present()). Throws std::invalid_argument on
/// invalid options or runs that do not fit the model and the gain file.
model::GainSchedule DesignGainSchedule(const model::ActmModel& model, const model::GainFile& gains,
                                       const std::vector<TrainingRun>& runs, const GainScheduleOptions& options,
                                       std::vector<std::string>* notes = nullptr);

}  // namespace rampart::verify
