// Training runs on disk, read once at the edge for the commands that tune on them
// (`rampart tune-observer --training`, `rampart estimate --baselines --training`, the noise
// weights of `design --weights-from DIR`): one reader, one check of the directories.
#pragma once

#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/model/multirate.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/replay.h"
#include "sensor_periods.h"

namespace rampart::cli {

/// A training run on disk (states.csv = truth, inputs.csv = the estimators' inputs,
/// measurements.csv), read with the readers of `rampart estimate` (`read`: the same range
/// check and occupancy conversion), the readings aggregated causally over `periods_s`
/// (empty: every step; `option` names them). Throws rampart::InputError naming the file.
struct TrainingDirectory {
  verify::MeasurementSeries m;
  model::SensorSchedule schedule;
  model::InputProfile inputs;
  Eigen::MatrixXd truth;  ///< n x (K + 1)
  int steps = 0;          ///< K
};
inline TrainingDirectory ReadTrainingDirectory(const std::string& directory, const model::Scenario& s,
                                               const std::vector<double>& periods_s, const std::string& option,
                                               const std::string& dir_option,
                                               const verify::MeasurementReadOptions& read = {}) {
  namespace fs = std::filesystem;
  const fs::path dir = directory;
  if (!fs::is_directory(dir))
    throw InputError(dir_option, "", "a training directory", directory + " (not a directory)");
  for (const char* f : {"states.csv", "inputs.csv", "measurements.csv"})
    if (!fs::is_regular_file(dir / f))
      throw InputError((dir / f).string(), "", "the training run's " + std::string(f), "no such file");
  const model::Network& net = s.network;
  TrainingDirectory t;
  const std::string measurements = (dir / "measurements.csv").string();
  t.m = verify::ReadMeasurementCsv(measurements, net, s.sensors, read);
  for (const std::string& w : t.m.warnings) std::cerr << "rampart: warning: " << w << "\n";
  t.schedule = ApplySensorPeriods(periods_s, s.sensors.NumSensors(), net.time_step, option, &t.m);
  t.steps = t.m.last_step;
  if (t.steps < 1) throw InputError(measurements, "rows", "measurements for at least two steps", "one");
  t.inputs = verify::ReadInputCsvWithUnits((dir / "inputs.csv").string(), net, t.steps, s.split_ratio, s.xi);
  t.truth = verify::ReadStatesCsv((dir / "states.csv").string(), net);
  if (t.truth.cols() < t.steps + 1)
    throw InputError((dir / "states.csv").string(), "rows",
                     fmt::format("at least {} states (steps 0..{})", t.steps + 1, t.steps), std::to_string(t.truth.cols()));
  t.truth.conservativeResize(Eigen::NoChange, t.steps + 1);
  return t;
}

/// Every `--training DIR` (`option`) is a directory, and no two name the same one. Throws
/// rampart::InputError.
inline void CheckTrainingDirectories(const std::vector<std::string>& dirs, const std::string& option) {
  std::set<std::string> seen;
  for (const std::string& d : dirs) {
    if (!std::filesystem::is_directory(d))
      throw InputError(option, "", "a training directory (states.csv, inputs.csv, measurements.csv)",
                       d + " (not a directory)");
    if (!seen.insert(std::filesystem::weakly_canonical(d).string()).second)
      throw InputError(option, "", "distinct training directories", d + " twice");
  }
}

/// A training directory as the estimators see it: its readings on the sensor geometry of
/// its schedule (reading lags of the causal aggregation), `x0` the initial estimate.
inline verify::TrainingRun LoadTrainingRun(const std::string& directory, const model::Scenario& s,
                                           const std::vector<double>& periods_s, const std::string& periods_option,
                                           const std::string& dir_option, const Eigen::VectorXd& x0,
                                           const verify::MeasurementReadOptions& read = {}) {
  TrainingDirectory dir = ReadTrainingDirectory(directory, s, periods_s, periods_option, dir_option, read);
  verify::TrainingRun t;
  t.name = directory;
  t.inputs = std::move(dir.inputs);
  t.readings = std::move(dir.m.y);
  t.truth = std::move(dir.truth);
  t.x0 = x0;
  t.geometry = verify::GeometryOf(s, dir.schedule, false);
  return t;
}

}  // namespace rampart::cli
