// The `schedule` object of a gain file (docs/file-formats.md, "gain file"), internal to the
// gain-file reader and encoders (model/src/gain_file.cc).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "rampart/model/gain_schedule.h"
#include "rampart/model/mat5.h"

namespace rampart::model {

/// A matrix as an array of rows (the gain file's matrix encoding, used by gain_file.cc too).
nlohmann::json GainMatrixToJson(const Eigen::MatrixXd& m);
/// Reads that encoding: every row's shape is checked before the allocation, every entry
/// must be finite, and a `rows` x `cols` matrix is required (-1: any). Throws
/// rampart::InputError naming `path` and `field` ("L[2][3]"). Defined in gain_file.cc.
Eigen::MatrixXd GainMatrixFromJson(const std::string& path, const nlohmann::json& value, const std::string& field,
                                   int rows, int cols);
nlohmann::json GainScheduleToJson(const GainSchedule& schedule);
/// Reads and validates `schedule` of a gain file with n states and p sensors; throws
/// rampart::InputError naming `path` and the field ("schedule.classes[2].L").
GainSchedule ParseGainSchedule(const std::string& path, const nlohmann::json& value, int n, int p);
/// The schedule in a .mat file: schedule_congested (classes x N, 1 where congested),
/// schedule_L (n x p classes: class c's gain in columns c p + 1 .. (c + 1) p), schedule_q,
/// schedule_r, schedule_interval_steps.
void AddGainScheduleMat(const GainSchedule& schedule, Mat5Writer* writer);

}  // namespace rampart::model
