// Station CSV (PeMS-style, per lane) -> the measurement CSV of a scenario
// (include/rampart/model/pems_import.h, docs/file-formats.md "Station CSV").
#include "rampart/model/pems_import.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "rampart/model/csv_table.h"
#include "rampart/model/input_error.h"
#include "rampart/model/loop_density.h"
#include "rampart/model/one_based.h"
#include "rampart/model/output.h"

namespace rampart::model {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMetresPerMile = 1609.344;
constexpr double kMetresPerSecondPerMph = 0.44704;

bool OnGrid(double t, double T) { return std::fabs(t / T - std::round(t / T)) <= 1e-6 * std::max(1.0, t / T); }

// One station reading: per-lane density [veh/m] of its healthy lanes, aggregated.
struct StationReading {
  double time = 0.0;      // start of the interval [s]
  double density = kNaN;  // lanes x mean over healthy lanes [veh/m]
  bool flagged = false;   // every present lane unhealthy
};

struct Station {
  std::string id, type;
  double position = 0.0;  // metres from the upstream end of section 1
  int state = -1;
  int line = 0;
  std::vector<StationReading> readings;
};

struct StationLaneCols {
  int flow = -1, occupancy = -1, speed = -1, observed = -1;
};

// The columns of a station CSV (docs/file-formats.md, "Station CSV").
struct StationCsvColumns {
  int time = -1, station = -1, type = -1, postmile = -1;
  double unit = kMetresPerMile;  // metres per postmile unit
  std::vector<StationLaneCols> lanes;
};

StationCsvColumns FindStationColumns(const CsvTable& t, const std::string& path) {
  auto need = [&](const std::string& name) {
    const int c = t.Column(name);
    if (c < 0) throw InputError(path, "header", fmt::format("a column '{}'", name), "none");
    return c;
  };
  StationCsvColumns c;
  c.time = need("time_s");
  c.station = need("station");
  c.type = need("type");
  c.postmile = t.Column("postmile_mi");
  c.unit = kMetresPerMile;
  if (c.postmile < 0) {
    c.postmile = t.Column("postmile_km");
    c.unit = 1000.0;
  }
  if (c.postmile < 0) throw InputError(path, "header", "a column 'postmile_mi' or 'postmile_km'", "neither");
  std::vector<StationLaneCols>& lanes = c.lanes;
  for (int n = 1;; ++n) {
    StationLaneCols l;
    l.flow = t.Column(fmt::format("lane_{}_flow", n));
    l.occupancy = t.Column(fmt::format("lane_{}_occupancy", n));
    l.speed = t.Column(fmt::format("lane_{}_speed_mph", n));
    l.observed = t.Column(fmt::format("lane_{}_observed", n));
    if (l.flow < 0 && l.occupancy < 0 && l.speed < 0) break;
    if (l.occupancy < 0 && (l.flow < 0 || l.speed < 0))
      throw InputError(path, "header", fmt::format("lane_{0}_occupancy, or lane_{0}_flow and lane_{0}_speed_mph", n),
                       "neither");
    lanes.push_back(l);
  }
  if (lanes.empty()) throw InputError(path, "header", "per-lane columns lane_1_occupancy (or flow and speed) ...", "none");

  return c;
}

// Every row into its station (id, type, position) and the rows of each station.
void GroupStationRows(const CsvTable& t, const StationCsvColumns& c, const StationImportOptions& o, double T,
                      std::map<std::string, Station>* stations,
                      std::map<std::string, std::vector<std::pair<double, int>>>* rows_of, StationImportSummary* s) {
  const std::string& path = o.data_path;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const int row = static_cast<int>(r);
    const std::string where = fmt::format("line {}", t.line_numbers[r]);
    const std::string id = t.rows[r][c.station];
    const double time = t.Number(row, c.time);
    if (!std::isfinite(time) || time < 0 || !OnGrid(time, T))
      throw InputError(path, where + ", column 'time_s'", fmt::format("a time >= 0 on the step grid (T = {} s)", T),
                       t.rows[r][c.time].empty() ? "an empty cell" : t.rows[r][c.time]);
    Station& st = (*stations)[id];
    if (st.id.empty()) {
      st.id = id;
      st.line = t.line_numbers[r];
      st.type = t.rows[r][c.type];
      const double pm = t.Number(row, c.postmile);
      if (!std::isfinite(pm)) throw InputError(path, where + ", column 'postmile'", "a number", "nan");
      st.position = (o.postmiles_decrease ? o.postmile_origin - pm : pm - o.postmile_origin) * c.unit;
      if (st.type != "ML" && st.type != "OR" && st.type != "FR")
        throw InputError(path, where + ", column 'type'", "ML (mainline), OR (on-ramp) or FR (off-ramp)", st.type);
    }
    (*rows_of)[id].push_back({time, row});
    ++s->rows;
  }
  if (stations->empty()) throw InputError(path, "rows", "station readings", "none");

}

// The readings of one station with period `period`: lanes aggregated with their health.
void ReadStationReadings(const CsvTable& t, const std::vector<StationLaneCols>& lanes, const StationImportOptions& o,
                         double period, const std::vector<std::pair<double, int>>& rows, Station* station,
                         StationImportSummary* s) {
  const std::string& path = o.data_path;
  Station& st = *station;
  for (const auto& [time, row] : rows) {
    const std::string where = fmt::format("line {}", t.line_numbers[row]);
    StationReading reading;
    reading.time = time;
    double sum = 0.0;
    int healthy = 0, present = 0;
    for (size_t n = 0; n < lanes.size(); ++n) {
      const StationLaneCols& l = lanes[n];
      double rho = kNaN;
      bool saturated = false;
      const double occ = l.occupancy >= 0 ? t.Number(row, l.occupancy) : kNaN;
      if (std::isfinite(occ)) {
        if (occ < 0 || occ > 1)
          throw InputError(path, fmt::format("{}, column 'lane_{}_occupancy'", where, n + 1),
                           "an occupancy as a fraction in [0, 1]", t.rows[row][l.occupancy]);
        rho = LoopDensity(100.0 * occ, o.effective_vehicle_length_m, o.jam_spacing_m);
        saturated = LoopSaturated(100.0 * occ, o.effective_vehicle_length_m, o.jam_spacing_m);
      } else if (l.flow >= 0 && l.speed >= 0) {
        // Vehicles per interval over speed: density = (q / P) / v.
        const double q = t.Number(row, l.flow), v = t.Number(row, l.speed) * kMetresPerSecondPerMph;
        if (std::isfinite(q) && std::isfinite(v) && v > 0) {
          rho = q / period / v;
          ++s->lanes_from_flow_speed;
        }
      }
      if (!std::isfinite(rho)) {
        ++s->lanes_missing;
        continue;
      }
      ++present;
      ++s->lane_readings;
      const double observed = l.observed >= 0 ? t.Number(row, l.observed) : 100.0;
      if (!(observed >= o.min_observed_percent)) {
        ++s->lanes_unhealthy;
        continue;
      }
      sum += rho;
      ++healthy;
      if (saturated) ++s->lanes_saturated;
    }
    if (present == 0) {
      ++s->station_readings_missing;
    } else if (healthy == 0) {
      ++s->station_readings_flagged;
      reading.flagged = true;
    } else {
      reading.density = sum / healthy;
    }
    st.readings.push_back(reading);
  }
}

// The cell a station measures: its section by position, or the nearest ramp of its type.
void PlaceStation(const Network& net, const std::vector<double>& start, const std::string& path,
                  const std::string& id, Station* station) {
  const int N = net.num_sections, NI = net.NumOnRamps();
  Station& st = *station;
  // Cells.
  const double x = st.position;
  if (x < -1e-6 || x > start[N] + 1e-6)
    throw InputError(path, fmt::format("line {}, station '{}'", st.line, id),
                     fmt::format("a postmile inside the corridor (0..{:.0f} m from --postmile-origin)", start[N]),
                     fmt::format("{:.0f} m", x));
  int section = 0;
  while (section + 1 < N && start[section + 1] <= x) ++section;
  if (st.type == "ML") {
    st.state = section;
  } else {
    const std::vector<int>& ramps = st.type == "OR" ? net.on_ramp_sections : net.off_ramp_sections;
    double best = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < ramps.size(); ++j) {
      const double at = st.type == "OR" ? start[ramps[j]] : start[ramps[j] + 1];
      if (std::fabs(at - x) < best) {
        best = std::fabs(at - x);
        st.state = st.type == "OR" ? N + static_cast<int>(j) : N + NI + static_cast<int>(j);
      }
    }
    if (st.state < 0)
      throw InputError(path, fmt::format("line {}, station '{}'", st.line, id),
                       fmt::format("a {} of the scenario", st.type == "OR" ? "on-ramp" : "off-ramp"), "none");
  }
}

// measurements.csv: per step the latest complete reading of each sensor's station, held
// for two of its periods.
std::string StationMeasurementCsv(const Network& net, int K, const std::string& path, const StationImportOptions& o,
                                  const std::vector<const Station*>& by_sensor,
                                  const std::map<std::string, double>& period_of) {
  const double T = net.time_step;
  const int N = net.num_sections, NI = net.NumOnRamps();
  std::vector<std::string> names;
  for (const Station* st : by_sensor) {
    const int j = st->state;
    names.push_back(j < N ? fmt::format("section_{}", j + 1)
                    : j < N + NI ? fmt::format("on_ramp_{}", j - N + 1)
                                 : fmt::format("off_ramp_{}", j - N - NI + 1));
  }
  std::string csv = fmt::format(
      "# stations from {}: density = lanes x mean over healthy lanes of occupancy / {} m (or flow / speed); a "
      "reading of [t, t + P) is used from t + P on, held until the next\n# units: ",
      path, o.effective_vehicle_length_m);
  for (size_t k = 0; k < names.size(); ++k) csv += (k ? ", " : "") + names[k] + "=veh/m";
  csv += "\nstep,time_s";
  for (const std::string& n : names) csv += "," + n + "," + n + "_flag";
  csv += "\n";
  std::vector<double> periods;
  for (const Station* st : by_sensor) periods.push_back(period_of.at(st->id));
  for (int k = 0; k <= K; ++k) {
    csv += fmt::format("{},{:.17g}", k, k * T);
    for (size_t q = 0; q < by_sensor.size(); ++q) {
      const Station* st = by_sensor[q];
      const double P = periods[q];
      // Latest reading whose interval [t, t + P) ended by k T.
      const StationReading* latest = nullptr;
      for (const StationReading& r : st->readings)
        if (r.time + P <= k * T + 1e-9) latest = &r;
      if (!latest || k * T - (latest->time + P) >= 2 * P - 1e-9) {
        csv += ",nan,0";
        continue;
      }
      const int j = st->state;
      const double lanes = j < N ? net.Lanes(j) : 1.0;
      if (latest->flagged) csv += ",0,1";
      else if (!std::isfinite(latest->density)) csv += ",nan,0";
      else csv += fmt::format(",{:.17g},0", lanes * latest->density);
    }
    csv += "\n";
  }

  return csv;
}

// The scenario with the imported sensor layout.
nlohmann::ordered_json StationScenarioJson(const Scenario& scenario, const SensorLayout& layout) {
  nlohmann::ordered_json sc = nlohmann::ordered_json::parse(scenario.json_text);
  nlohmann::ordered_json sens = sc["sensors"];
  sens["sections"] = OneBased(layout.sections);
  sens["on_ramps"] = OneBased(layout.on_ramps);
  sens["off_ramps"] = OneBased(layout.off_ramps);
  sc["sensors"] = sens;
  // The sensor layout changed: per-sensor periods of an estimation protocol no longer fit.
  if (sc.contains("estimation") && sc["estimation"].contains("sensor_periods_s"))
    sc["estimation"].erase("sensor_periods_s");
  if (scenario.input_source == InputSource::kCsv)
    sc["inputs"] = {{"csv", std::filesystem::absolute(scenario.input_csv).string()}};
  return sc;
}

// stations.json: what was read, per station, and what was dropped.
nlohmann::ordered_json StationReport(const Network& net, const std::string& path,
                                     const std::map<std::string, Station>& stations, const StationImportSummary& s) {
  nlohmann::ordered_json rep;
  rep["format"] = "rampart-station-import";
  rep["format_version"] = 1;
  rep["data"] = path;
  rep["rows"] = s.rows;
  rep["period_s"] = s.period_s;
  nlohmann::ordered_json sj = nlohmann::ordered_json::array();
  for (const auto& [id, st] : stations)
    sj.push_back({{"station", id}, {"type", st.type}, {"position_m", st.position}, {"cell", net.StateName(st.state)},
                  {"readings", st.readings.size()}});
  rep["stations"] = sj;
  rep["dropped"] = {{"lanes_unhealthy", s.lanes_unhealthy},
                    {"lanes_missing", s.lanes_missing},
                    {"station_readings_flagged", s.station_readings_flagged},
                    {"station_readings_missing", s.station_readings_missing}};
  rep["lane_readings"] = s.lane_readings;
  rep["lanes_saturated"] = s.lanes_saturated;
  rep["lanes_from_flow_speed"] = s.lanes_from_flow_speed;
  return rep;
}

}  // namespace

bool StationImportOptions::IsValid(std::string* error) const {
  if (data_path.empty()) {
    if (error) *error = "--data: a station CSV is required";
    return false;
  }
  if (!LoopOptionsValid(effective_vehicle_length_m, jam_spacing_m, error)) return false;
  if (!(min_observed_percent >= 0.0 && min_observed_percent <= 100.0)) {
    if (error) *error = fmt::format("--min-observed: expected a percentage in [0, 100], got {}", min_observed_percent);
    return false;
  }
  if (!std::isfinite(postmile_origin)) {
    if (error) *error = "--postmile-origin: expected a finite number";
    return false;
  }
  return true;
}

std::string StationImportSummary::BriefReport() const {
  const std::string lanes = fmt::format(
      "{} lane readings: {} unhealthy and {} missing dropped, {} from flow / speed, {} capped at the standing-queue "
      "density", lane_readings, lanes_unhealthy, lanes_missing, lanes_from_flow_speed, lanes_saturated);
  return fmt::format("{} rows, {} stations on {} sensors, period {} s; {}; station readings: {} flagged (no healthy "
                     "lane), {} missing (no lane)",
                     rows, stations, sensors, period_s, lanes, station_readings_flagged, station_readings_missing);
}

StationImportSummary ImportStations(const Scenario& scenario, const StationImportOptions& o,
                                    const std::filesystem::path& out_dir) {
  std::string error;
  if (!o.IsValid(&error)) throw InputError("import stations options", "", error);
  const Network& net = scenario.network;
  const double T = net.time_step;
  const int N = net.num_sections, NI = net.NumOnRamps();
  const std::string& path = o.data_path;
  const CsvTable t = ReadCsvTable(path);
  const StationCsvColumns columns = FindStationColumns(t, path);

  // Cell positions along the corridor.
  std::vector<double> start(N + 1, 0.0);
  for (int i = 0; i < N; ++i) start[i + 1] = start[i] + net.Length(i);

  StationImportSummary s;
  std::map<std::string, Station> stations;
  std::map<std::string, std::vector<std::pair<double, int>>> rows_of;  // station -> (time, row)
  GroupStationRows(t, columns, o, T, &stations, &rows_of, &s);

  // Each station its own period; then its readings, lanes aggregated with their health.
  std::map<int, std::string> owner;
  std::map<std::string, double> period_of;
  for (auto& [id, st] : stations) {
    std::vector<std::pair<double, int>>& rows = rows_of[id];
    std::sort(rows.begin(), rows.end());
    double period = std::numeric_limits<double>::infinity();
    for (size_t k = 1; k < rows.size(); ++k) {
      const double d = rows[k].first - rows[k - 1].first;
      if (d <= 0)
        throw InputError(path, fmt::format("line {}, station '{}'", t.line_numbers[rows[k].second], id),
                         "one reading per station and time", fmt::format("a second one at {} s", rows[k].first));
      period = std::min(period, d);
    }
    if (!std::isfinite(period)) period = T;
    if (!OnGrid(period, T))
      throw InputError(path, fmt::format("station '{}'", id), fmt::format("a period that is a multiple of T = {} s", T),
                       fmt::format("{} s", period));
    period_of[id] = period;
    s.period_s = std::max(s.period_s, period);
    ReadStationReadings(t, columns.lanes, o, period, rows, &st, &s);
    PlaceStation(net, start, path, id, &st);
    const auto [it, fresh] = owner.emplace(st.state, id);
    if (!fresh)
      throw InputError(path, fmt::format("line {}, station '{}'", st.line, id),
                       fmt::format("one station per cell ('{}' measures {} already)", it->second, net.StateName(st.state)),
                       "overlapping stations");
  }

  // Sensors in the scenario's order (sections, on-ramps, off-ramps) and the causal grid.
  SensorLayout layout;
  std::vector<const Station*> by_sensor;
  for (const auto& [state, id] : owner) {
    if (state < N) layout.sections.push_back(state);
    else if (state < N + NI) layout.on_ramps.push_back(state - N);
    else layout.off_ramps.push_back(state - N - NI);
    by_sensor.push_back(&stations.at(id));
  }
  s.stations = static_cast<int>(stations.size());
  s.sensors = static_cast<int>(by_sensor.size());
  const std::string csv = StationMeasurementCsv(net, scenario.steps, path, o, by_sensor, period_of);
  const nlohmann::ordered_json sc = StationScenarioJson(scenario, layout);
  const nlohmann::ordered_json rep = StationReport(net, path, stations, s);
  WriteFileAtomically(out_dir / "measurements.csv", csv);
  WriteFileAtomically(out_dir / "scenario.json", sc.dump(2) + "\n");
  WriteFileAtomically(out_dir / "stations.json", rep.dump(2) + "\n");
  return s;
}

}  // namespace rampart::model
