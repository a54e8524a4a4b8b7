// Measurement replay: observer and UKF on measurements from files
// (include/rampart/verify/replay.h, docs/file-formats.md "Measurement CSV").
#include "rampart/verify/replay.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/io/csv.h"
#include "rampart/model/csv_table.h"
#include "rampart/model/scenario.h"
#include "rampart/model/input_error.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/metrics.h"
#include "rampart/model/limits.h"

namespace rampart::verify {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Cell names a sensor column may use: "y<k>_section_<i>" (as rampart simulate writes)
// or "section_<i>", "on_ramp_<j>", "off_ramp_<l>" (1-based).
std::vector<std::string> CellNames(const model::Network& net, const model::SensorLayout& layout) {
  std::vector<std::string> names;
  for (int i : layout.sections) names.push_back(fmt::format("section_{}", i + 1));
  for (int j : layout.on_ramps) names.push_back(fmt::format("on_ramp_{}", j + 1));
  for (int l : layout.off_ramps) names.push_back(fmt::format("off_ramp_{}", l + 1));
  return names;
}

// Strips a "y<k>_" prefix.
std::string CellPart(const std::string& column) {
  if (column.size() > 2 && column[0] == 'y' && std::isdigit(static_cast<unsigned char>(column[1]))) {
    size_t j = 1;
    while (j < column.size() && std::isdigit(static_cast<unsigned char>(column[j]))) ++j;
    if (j < column.size() && column[j] == '_') return column.substr(j + 1);
  }
  return column;
}

bool LooksLikeCell(const std::string& cell) {
  for (const char* prefix : {"section_", "on_ramp_", "off_ramp_"})
    if (cell.rfind(prefix, 0) == 0 && cell.size() > std::string(prefix).size()) return true;
  return false;
}

void Accumulate(UnscentedKalmanFilter::Summary* total, const UnscentedKalmanFilter::Summary& s) {
  total->corrections += s.corrections;
  total->predictions += s.predictions;
  total->cholesky_failures += s.cholesky_failures;
  total->jitter_retries += s.jitter_retries;
  total->eigenvalue_repairs += s.eigenvalue_repairs;
  total->max_jitter = std::max(total->max_jitter, s.max_jitter);
  total->clamped_components += s.clamped_components;
  total->non_finite_resets += s.non_finite_resets;
  total->seconds += s.seconds;
}

void CheckRun(const model::ActmModel& model, const std::vector<int>& sensor_states,
              const model::InputProfile& inputs, const Eigen::Ref<const Eigen::MatrixXd>& y,
              const Eigen::Ref<const Eigen::VectorXd>& x0, const char* who) {
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  if (y.rows() != p) throw std::invalid_argument(fmt::format("{}: y has {} rows, expected p = {}", who, y.rows(), p));
  if (y.cols() < 1) throw std::invalid_argument(fmt::format("{}: no measurement step", who));
  if (inputs.NumSteps() < y.cols() - 1)
    throw std::invalid_argument(fmt::format("{}: {} input steps for {} measurement steps", who, inputs.NumSteps(), y.cols()));
  if (x0.size() != n) throw std::invalid_argument(fmt::format("{}: initial estimate of size {}, expected {}", who, x0.size(), n));
  for (int s : sensor_states)
    if (s < 0 || s >= n) throw std::invalid_argument(fmt::format("{}: sensor state {} out of range", who, s));
}

}  // namespace

std::string ToString(SkipReason reason) {
  switch (reason) {
    case SkipReason::kUsed: return "used";
    case SkipReason::kMissingValue: return "missing_value";
    case SkipReason::kMissingColumn: return "missing_column";
    case SkipReason::kOutOfRange: return "out_of_range";
    case SkipReason::kFlagged: return "flagged";
    case SkipReason::kNoRow: return "no_row";
  }
  return "unknown";
}

std::vector<std::vector<std::int64_t>> MeasurementSeries::Counts() const {
  std::vector<std::vector<std::int64_t>> c(reason.rows(), std::vector<std::int64_t>(kNumSkipReasons, 0));
  for (int i = 0; i < reason.rows(); ++i)
    for (int k = 0; k < reason.cols(); ++k) ++c[i][reason(i, k)];
  return c;
}

bool MeasurementReadOptions::IsValid(std::string* error) const {
  if (!(effective_vehicle_length_m > 0.0) || !std::isfinite(effective_vehicle_length_m)) {
    if (error) *error = fmt::format("effective vehicle length: expected > 0 m, got {}", effective_vehicle_length_m);
    return false;
  }
  return true;
}

MeasurementSeries ReadMeasurementCsv(const std::string& path, const model::Network& net,
                                     const model::SensorLayout& layout,
                                     const MeasurementReadOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("--effective-vehicle-length", "", error);
  const model::CsvTable t = model::ReadCsvTable(path);
  const int p = layout.NumSensors();
  const std::vector<int> states = layout.StateIndices(net);
  const std::vector<std::string> cells = CellNames(net, layout);
  const double T = net.time_step;

  // Time columns (io::RowSteps, the rules of every time series), within the horizon a run
  // of this network may have (model::MaxSteps), checked before anything is allocated.
  io::TimeColumnRules rules;
  rules.period_s = T;
  rules.required = true;
  rules.max_step = model::MaxSteps(net, p);
  rules.horizon_name = "the horizon limit";
  const int time_col = t.Column("time_s");
  const int step_col = t.Column("step");
  if (time_col < 0 && step_col < 0)
    throw InputError(path, "header", "a 'time_s' or 'step' column", "neither");

  // Sensor columns: every column other than time/step/flags must be a sensor.
  MeasurementSeries m;
  m.columns.assign(p, "");
  m.units.assign(p, "veh/m");
  std::vector<int> col_of(p, -1), flag_of(p, -1);
  std::vector<double> factor(p, 1.0);
  for (size_t c = 0; c < t.header.size(); ++c) {
    const std::string& name = t.header[c];
    if (static_cast<int>(c) == time_col || static_cast<int>(c) == step_col) continue;
    if (name.size() > 5 && name.compare(name.size() - 5, 5, "_flag") == 0) continue;  // matched below
    const std::string cell = CellPart(name);
    int sensor = -1;
    for (int i = 0; i < p; ++i)
      if (cells[i] == cell) sensor = i;
    if (sensor < 0) {
      const std::string what = LooksLikeCell(cell) ? "a sensor of the scenario (" : "a sensor column (";
      std::string list;
      for (const std::string& s : cells) list += (list.empty() ? "" : ", ") + s;
      throw InputError(path, fmt::format("header, column '{}'", name),
                       what + list + ")", LooksLikeCell(cell) ? "a cell without a sensor" : "an unknown column");
    }
    if (col_of[sensor] >= 0)
      throw InputError(path, fmt::format("header, column '{}'", name), "one column per sensor",
                       fmt::format("a second column for {}", cells[sensor]));
    col_of[sensor] = static_cast<int>(c);
    m.columns[sensor] = name;
    const auto u = t.units.find(name);
    if (u != t.units.end()) {
      const std::string& unit = u->second;
      const int state = states[sensor];
      const double lanes = state < net.num_sections ? net.Lanes(state) : 1.0;
      if (unit == "veh/m") factor[sensor] = 1.0;
      else if (unit == "veh/km") factor[sensor] = 1e-3;
      else if (unit == "%" || unit == "percent") factor[sensor] = lanes / (100.0 * options.effective_vehicle_length_m);
      else
        throw InputError(path, fmt::format("units of '{}'", name), "veh/m, veh/km, % or percent", "'" + unit + "'");
      m.units[sensor] = unit;
    }
    const int flag = t.Column(name + "_flag");
    if (flag >= 0) flag_of[sensor] = flag;
  }
  for (size_t c = 0; c < t.header.size(); ++c) {
    const std::string& name = t.header[c];
    if (name.size() > 5 && name.compare(name.size() - 5, 5, "_flag") == 0) {
      const std::string base = name.substr(0, name.size() - 5);
      bool found = false;
      for (int i = 0; i < p; ++i) found = found || m.columns[i] == base;
      if (!found)
        throw InputError(path, fmt::format("header, column '{}'", name), "a flag column '<sensor column>_flag'",
                         fmt::format("no column '{}'", base));
    }
  }
  for (int i = 0; i < p; ++i)
    if (col_of[i] < 0)
      m.warnings.push_back(fmt::format("{}: no column for sensor {} ({}): its correction is skipped at every step",
                                       path, i + 1, layout.SensorName(net, i)));

  // Rows: steps on the grid, strictly increasing.
  if (t.rows.empty()) throw InputError(path, "rows", "at least one measurement row", "none");
  const std::vector<std::int64_t> row_step = io::RowSteps(t, rules);
  const int previous = static_cast<int>(row_step.back());
  const int K = previous;
  m.last_step = K;
  m.y = Eigen::MatrixXd::Constant(p, K + 1, kNaN);
  m.reason.setConstant(p, K + 1, static_cast<std::uint8_t>(SkipReason::kNoRow));
  const Eigen::VectorXd jam = net.JamDensities();
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const int k = row_step[r];
    for (int i = 0; i < p; ++i) {
      if (col_of[i] < 0) {
        m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kMissingColumn);
        continue;
      }
      const double raw = t.Number(static_cast<int>(r), col_of[i]);
      if (flag_of[i] >= 0) {
        const double flag = t.Number(static_cast<int>(r), flag_of[i]);
        if (std::isfinite(flag) && flag != 0.0) {
          m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kFlagged);
          continue;
        }
      }
      if (!std::isfinite(raw)) {
        m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kMissingValue);
        continue;
      }
      const double v = raw * factor[i];
      if (options.range_check && (v < 0.0 || v > jam[states[i]])) {
        m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kOutOfRange);
        continue;
      }
      m.y(i, k) = v;
      m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kUsed);
    }
  }
  return m;
}

model::InputProfile ReadInputCsvWithUnits(const std::string& path, const model::Network& net, int steps,
                                          const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  return model::ReadInputProfileCsv(path, net, steps, beta, xi);
}

ReplayRun ReplayObserver(const model::ActmModel& model, const Eigen::Ref<const Eigen::MatrixXd>& L,
                         const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                         const Eigen::Ref<const Eigen::MatrixXd>& y,
                         const Eigen::Ref<const Eigen::VectorXd>& xhat0, PNormBoxProjector* projector) {
  CheckRun(model, sensor_states, inputs, y, xhat0, "ReplayObserver");
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  if (L.rows() != n || L.cols() != p)
    throw std::invalid_argument(fmt::format("ReplayObserver: L is {} x {}, expected {} x {}", L.rows(), L.cols(), n, p));
  const int K = static_cast<int>(y.cols()) - 1;
  ReplayRun run;
  run.estimates.resize(n, K + 1);
  run.estimates.col(0) = xhat0;
  Eigen::VectorXd xhat = xhat0, next(n), innovation(p);
  std::vector<int> arrived(p);
  model::StepInputs step;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < K; ++k) {
    inputs.Get(k, &step);
    // Only the columns of L of the sensors whose reading arrived are applied: with
    // multi-rate readings most steps have none (no allocation in the loop).
    int num_arrived = 0;
    for (int i = 0; i < p; ++i) {
      const double yi = y(i, k);
      if (std::isnan(yi)) {
        ++run.skipped;
      } else {
        innovation[i] = yi - xhat[sensor_states[i]];
        arrived[num_arrived++] = i;
        ++run.corrections;
      }
    }
    model.Step(xhat, step, next);
    if (num_arrived == p) {
      next.noalias() += L * innovation;
    } else {
      for (int a = 0; a < num_arrived; ++a) next.noalias() += L.col(arrived[a]) * innovation[arrived[a]];
    }
    if (projector) projector->Project(next);
    xhat.swap(next);
    run.estimates.col(k + 1) = xhat;
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

ReplayRun ReplayUkf(const model::ActmModel& model, const UnscentedKalmanFilter::Options& options,
                    const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                    const Eigen::Ref<const Eigen::MatrixXd>& y, const Eigen::Ref<const Eigen::VectorXd>& x0) {
  CheckRun(model, sensor_states, inputs, y, x0, "ReplayUkf");
  const int n = model.num_states(), p = static_cast<int>(sensor_states.size());
  const int K = static_cast<int>(y.cols()) - 1;
  auto c_of = [&](const std::vector<int>& rows) {
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<int>(rows.size()), n);
    for (size_t r = 0; r < rows.size(); ++r) C(static_cast<int>(r), sensor_states[rows[r]]) = 1.0;
    return C;
  };
  auto options_of = [&](const std::vector<int>& rows) {
    UnscentedKalmanFilter::Options o = options;
    if (o.measurement_noise.size() != 0) {
      Eigen::MatrixXd R(rows.size(), rows.size());
      for (size_t a = 0; a < rows.size(); ++a)
        for (size_t b = 0; b < rows.size(); ++b) R(a, b) = options.measurement_noise(rows[a], rows[b]);
      o.measurement_noise = R;
    }
    return o;
  };
  std::vector<int> all(p);
  for (int i = 0; i < p; ++i) all[i] = i;
  UnscentedKalmanFilter filter(c_of(all), options_of(all));
  filter.Initialize(x0);
  // Filters on subsets of the sensors, made on first use (key: the valid rows).
  std::map<std::vector<int>, std::unique_ptr<UnscentedKalmanFilter>> partial;
  ReplayRun run;
  run.estimates.resize(n, K + 1);
  run.estimates.col(0) = filter.state();
  model::StepInputs step;
  Eigen::VectorXd ysub;
  std::vector<int> rows;
  const UnscentedKalmanFilter::ProcessFunction process =
      [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> x_next) { model.Step(x, step, x_next); };
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < K; ++k) {
    inputs.Get(k, &step);
    rows.clear();
    for (int i = 0; i < p; ++i)
      if (!std::isnan(y(i, k))) rows.push_back(i);
    run.corrections += static_cast<std::int64_t>(rows.size());
    run.skipped += p - static_cast<std::int64_t>(rows.size());
    if (static_cast<int>(rows.size()) == p) {
      filter.Correct(y.col(k));
    } else if (!rows.empty()) {
      auto& sub = partial[rows];
      if (!sub) sub = std::make_unique<UnscentedKalmanFilter>(c_of(rows), options_of(rows));
      ysub.resize(static_cast<int>(rows.size()));
      for (size_t r = 0; r < rows.size(); ++r) ysub[static_cast<int>(r)] = y(rows[r], k);
      sub->Initialize(filter.state(), filter.covariance());
      sub->Correct(ysub);
      Accumulate(&run.ukf, sub->summary());
      Accumulate(&run.ukf, filter.summary());  // Initialize resets the counters
      filter.Initialize(sub->state(), sub->covariance());
    }
    filter.Predict(process);
    run.estimates.col(k + 1) = filter.state();
  }
  Accumulate(&run.ukf, filter.summary());
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

ErrorReport CompareWithTruth(const Eigen::Ref<const Eigen::MatrixXd>& estimates,
                             const Eigen::Ref<const Eigen::MatrixXd>& truth, int num_sections) {
  const int cols = static_cast<int>(std::min(estimates.cols(), truth.cols()));
  if (estimates.rows() != truth.rows() || cols < 2)
    throw std::invalid_argument(fmt::format("CompareWithTruth: estimates {} x {}, truth {} x {}", estimates.rows(),
                                            estimates.cols(), truth.rows(), truth.cols()));
  // e[k] for k = 1..K (the paper's sum starts at k = 1).
  const Eigen::MatrixXd errors = truth.middleCols(1, cols - 1) - estimates.middleCols(1, cols - 1);
  ErrorReport r;
  r.per_state_rms = PerStateRms(errors);
  r.paper_rmse = PaperRmse(errors);
  r.sections_rmse = r.per_state_rms.head(num_sections).sum();
  return r;
}

Eigen::MatrixXd ReadStatesCsv(const std::string& path, const model::Network& net) {
  const model::CsvTable t = model::ReadCsvTable(path);
  // A truth has a row for every step from 0 (io::RowSteps: row r is step r).
  io::TimeColumnRules rules;
  rules.period_s = net.time_step;
  rules.consecutive = true;
  io::RowSteps(t, rules);
  const std::vector<std::string> names = model::StateColumnNames(net);
  const int n = net.NumStates();
  Eigen::MatrixXd x(n, static_cast<int>(t.rows.size()));
  for (int j = 0; j < n; ++j) {
    const int c = t.Column(names[2 + j]);
    if (c < 0) throw InputError(path, "header", fmt::format("a column '{}'", names[2 + j]), "none");
    for (int k = 0; k < x.cols(); ++k) {
      x(j, k) = t.Number(k, c);
      // A ground truth has no missing values (a NaN would make every error NaN).
      if (!std::isfinite(x(j, k)))
        throw InputError(path, fmt::format("line {}, column '{}'", t.line_numbers[k], names[2 + j]),
                         "a finite density [veh/m]", t.rows[k][c].empty() ? "an empty cell" : t.rows[k][c]);
    }
  }
  return x;
}

std::string ReplaySummaryJson(const model::Scenario& scenario, const MeasurementSeries& m,
                              const std::string& measurements_path, const ReplayRun* observer,
                              const ReplayRun* ukf, const ErrorReport* observer_error,
                              const ErrorReport* ukf_error) {
  const model::Network& net = scenario.network;
  nlohmann::ordered_json j;
  j["format"] = "rampart-estimate-summary";
  j["format_version"] = 1;
  j["scenario"] = scenario.name;
  j["measurements"] = measurements_path;
  j["steps"] = m.last_step;
  j["time_step_s"] = net.time_step;
  const auto counts = m.Counts();
  nlohmann::ordered_json sensors = nlohmann::ordered_json::array();
  std::vector<std::int64_t> totals(kNumSkipReasons, 0);
  // Readings of steps 0..K-1 feed a correction; the last row (step K) only ends the horizon.
  for (int i = 0; i < m.y.rows(); ++i) {
    nlohmann::ordered_json s;
    s["sensor"] = i + 1;
    s["name"] = scenario.sensors.SensorName(net, i);
    s["column"] = m.columns[i];
    s["unit"] = m.units[i];
    nlohmann::ordered_json by;
    for (int r = 0; r < kNumSkipReasons; ++r) {
      by[ToString(static_cast<SkipReason>(r))] = counts[i][r];
      totals[r] += counts[i][r];
    }
    s["readings"] = by;
    sensors.push_back(s);
  }
  nlohmann::ordered_json tot;
  std::int64_t skipped = 0;
  for (int r = 0; r < kNumSkipReasons; ++r) {
    tot[ToString(static_cast<SkipReason>(r))] = totals[r];
    if (r != 0) skipped += totals[r];
  }
  j["readings"] = {{"used", totals[0]}, {"skipped", skipped}, {"by_reason", tot}};
  j["sensors"] = sensors;
  auto run_json = [&](const ReplayRun& run, const ErrorReport* err, bool is_ukf) {
    nlohmann::ordered_json r;
    r["corrections_applied"] = run.corrections;
    r["corrections_skipped"] = run.skipped;
    r["seconds"] = run.seconds;
    if (is_ukf)
      r["ukf"] = {{"cholesky_failures", run.ukf.cholesky_failures}, {"jitter_retries", run.ukf.jitter_retries},
                  {"eigenvalue_repairs", run.ukf.eigenvalue_repairs}, {"max_jitter", run.ukf.max_jitter},
                  {"clamped_components", run.ukf.clamped_components}, {"non_finite_resets", run.ukf.non_finite_resets}};
    if (err) {
      r["paper_rmse"] = err->paper_rmse;
      r["sections_rmse"] = err->sections_rmse;
      r["per_state_rms"] = std::vector<double>(err->per_state_rms.data(), err->per_state_rms.data() + err->per_state_rms.size());
    }
    return r;
  };
  if (observer) j["observer"] = run_json(*observer, observer_error, false);
  if (ukf) j["ukf"] = run_json(*ukf, ukf_error, true);
  j["warnings"] = m.warnings;
  return j.dump(2) + "\n";
}

}  // namespace rampart::verify
