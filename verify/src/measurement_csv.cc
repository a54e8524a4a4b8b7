// Measurement replay's readers: measurements, inputs with units and truths from CSV files
// (include/rampart/verify/replay.h, docs/file-formats.md "Measurement CSV"). Apart from
// replay.cc so that the fuzz harness tests/fuzz/measurement_fuzz.cc builds them with
// rampart::model alone.
#include "rampart/verify/replay.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/io/csv.h"
#include "rampart/model/csv_table.h"
#include "rampart/model/input_error.h"
#include "rampart/model/limits.h"
#include "rampart/model/loop_density.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/io/enum_names.h"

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

}  // namespace

constexpr io::EnumName<SkipReason> kSkipReasonNames[] = {
    {SkipReason::kUsed, "used"}, {SkipReason::kMissingValue, "missing_value"},
    {SkipReason::kMissingColumn, "missing_column"}, {SkipReason::kOutOfRange, "out_of_range"},
    {SkipReason::kFlagged, "flagged"}, {SkipReason::kNoRow, "no_row"}};

std::string ToString(SkipReason reason) { return io::NameOf(reason, kSkipReasonNames); }

std::vector<std::vector<std::int64_t>> MeasurementSeries::Counts() const {
  std::vector<std::vector<std::int64_t>> c(reason.rows(), std::vector<std::int64_t>(kNumSkipReasons, 0));
  for (int i = 0; i < reason.rows(); ++i)
    for (int k = 0; k < reason.cols(); ++k) ++c[i][reason(i, k)];
  return c;
}

bool MeasurementReadOptions::IsValid(std::string* error) const {
  return model::LoopOptionsValid(effective_vehicle_length_m, jam_spacing_m, error);
}

namespace {

// The sensors whose state no reading corrects: no column in the file, or more than half of
// the file's rows outside [0, rho_m] (a saturated detector or a wrong unit, L_eff or jam
// density, not scattered dirty data). `largest[i]`: sensor i's largest out-of-range value.
void AddSensorWarnings(const std::string& path, const model::Network& net, const model::SensorLayout& layout,
                       std::int64_t rows, const std::vector<double>& largest, const MeasurementReadOptions& options,
                       MeasurementSeries* m) {
  const std::vector<int> states = layout.StateIndices(net);
  const Eigen::VectorXd jam = net.JamDensities();
  const std::vector<std::vector<std::int64_t>> counts = m->Counts();
  const auto out = static_cast<size_t>(SkipReason::kOutOfRange);
  for (size_t i = 0; i < m->columns.size(); ++i) {
    const int sensor = static_cast<int>(i);
    if (m->columns[i].empty())
      m->warnings.push_back(fmt::format("{}: no column for sensor {} ({}): its correction is skipped at every step",
                                        path, i + 1, layout.SensorName(net, sensor)));
    else if (2 * counts[i][out] > rows)
      m->warnings.push_back(fmt::format(
          "{}: sensor {} ({}): {} of {} readings outside [0, rho_m = {:.4g}] veh/m (largest {:.4g}) are skipped, so "
          "its state is corrected by almost no reading; check the unit, the effective vehicle length ({} m for "
          "occupancies) and the jam density (--no-range-check keeps them)",
          path, i + 1, layout.SensorName(net, sensor), counts[i][out], rows, jam[states[i]], largest[i],
          options.effective_vehicle_length_m));
  }
  std::int64_t saturated = 0;
  for (std::int64_t c : m->saturated) saturated += c;
  if (saturated > 0)
    m->warnings.push_back(fmt::format(
        "{}: {} occupancy readings above the standing-queue density 1 / {} m per lane capped to it (a vehicle "
        "standing on the loop; --jam-spacing)",
        path, saturated, options.jam_spacing_m));
}

// A reading as a density: raw * factor, or for an occupancy column of `lanes` lanes each
// lane's share as model::LoopDensity reads one loop (*saturated: it was capped).
double ReadingDensity(double raw, double factor, double lanes, const MeasurementReadOptions& options,
                      bool* saturated) {
  if (lanes <= 0.0) return raw * factor;
  *saturated = model::LoopSaturated(raw, options.effective_vehicle_length_m, options.jam_spacing_m);
  return lanes * model::LoopDensity(raw, options.effective_vehicle_length_m, options.jam_spacing_m);
}

}  // namespace

MeasurementSeries ReadMeasurementCsv(const std::string& path, const model::Network& net,
                                     const model::SensorLayout& layout,
                                     const MeasurementReadOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("measurement options", "", error);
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
  m.saturated.assign(p, 0);
  std::vector<int> col_of(p, -1), flag_of(p, -1);
  std::vector<double> factor(p, 1.0);
  std::vector<double> lanes_of(p, 0.0);  // > 0: an occupancy column of this many lanes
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
      else if (unit == "%" || unit == "percent") lanes_of[sensor] = lanes;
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
  // Rows: steps on the grid, strictly increasing.
  if (t.rows.empty()) throw InputError(path, "rows", "at least one measurement row", "none");
  const std::vector<std::int64_t> row_step = io::RowSteps(t, rules);
  const int K = static_cast<int>(row_step.back());
  m.last_step = K;
  m.y = Eigen::MatrixXd::Constant(p, K + 1, kNaN);
  m.reason.setConstant(p, K + 1, static_cast<std::uint8_t>(SkipReason::kNoRow));
  const Eigen::VectorXd jam = net.JamDensities();
  std::vector<double> largest(p, -std::numeric_limits<double>::infinity());  // out of range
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
      bool saturated = false;
      const double v = ReadingDensity(raw, factor[i], lanes_of[i], options, &saturated);
      if (options.range_check && (v < 0.0 || v > jam[states[i]])) {
        m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kOutOfRange);
        largest[i] = std::max(largest[i], v);
        continue;
      }
      m.y(i, k) = v;
      m.reason(i, k) = static_cast<std::uint8_t>(SkipReason::kUsed);
      m.saturated[i] += saturated ? 1 : 0;
    }
  }
  AddSensorWarnings(path, net, layout, static_cast<std::int64_t>(t.rows.size()), largest, options, &m);
  return m;
}

model::InputProfile ReadInputCsvWithUnits(const std::string& path, const model::Network& net, int steps,
                                          const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  return model::ReadInputProfileCsv(path, net, steps, beta, xi);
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

}  // namespace rampart::verify
