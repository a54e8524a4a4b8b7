// SUMO outputs -> rampart files (include/rampart/sumo/sumo.h, docs/sumo.md).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/profiles.h"
#include "rampart/model/simulator.h"
#include "rampart/sumo/run_diagram.h"
#include "rampart/sumo/sumo.h"
#include "sumo_xml.h"

namespace rampart::model {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

bool IsConvertPeriodMultiple(double period, double step) {
  const double r = period / step;
  // The upper bound keeps lround(r) and the per-step loops within int.
  return r >= 1.0 - 1e-9 && r <= 1e9 && std::fabs(r - std::round(r)) < 1e-9 * std::max(1.0, r);
}

// A numeric attribute of a SUMO element: finite and >= 0 (counts, times, speeds), or
// `fallback` when absent.
double AttrOr(const sumo_xml::Tag& t, const char* name, double fallback, const std::string& source) {
  if (!t.attrs.count(name)) return fallback;
  const double v = sumo_xml::Number(t, name, source);
  if (!std::isfinite(v) || v < 0.0)
    throw InputError(source, fmt::format("line {}, <{}> attribute '{}'", t.line, t.name, name),
                     "a finite number >= 0", fmt::format("{}", v));
  return v;
}

// A required attribute: finite and >= 0.
double NonNegative(const sumo_xml::Tag& t, const char* name, const std::string& source) {
  sumo_xml::Text(t, name, source);  // throws when absent
  return AttrOr(t, name, 0.0, source);
}

// bridge.json as rampart sumo export writes it, read with the field path in every error.
struct Bridge {
  int steps = 0;
  double detector_period_s = 0.0;
  std::map<std::string, int> cell_of;       // edge id -> 0-based state
  std::vector<std::string> section_last_edges;
  std::string entry_edge, exit_edge;
  std::vector<std::vector<std::string>> sensor_loops;
  std::map<std::string, std::vector<double>> scenario_inputs;  // name -> one value per step
};

class BridgeReader {
 public:
  explicit BridgeReader(std::string path) : path_(std::move(path)) {}

  const json& At(const json& obj, const std::string& key, const std::string& field) const {
    if (!obj.is_object()) throw InputError(path_, field, "an object", obj.type_name());
    const auto it = obj.find(key);
    if (it == obj.end()) throw InputError(path_, field, "a required field", "nothing (missing)");
    return *it;
  }
  std::string String(const json& v, const std::string& field) const {
    if (!v.is_string()) throw InputError(path_, field, "a string", v.type_name());
    return v.get<std::string>();
  }
  double Finite(const json& v, const std::string& field) const {
    if (!v.is_number()) throw InputError(path_, field, "a number", v.type_name());
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw InputError(path_, field, "a finite number", v.dump());
    return d;
  }
  int Integer(const json& v, const std::string& field, std::int64_t lo, std::int64_t hi) const {
    const bool integral = v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                                    std::floor(v.get<double>()) == v.get<double>());
    const std::string range = fmt::format("an integer in {}..{}", lo, hi);
    if (!integral) throw InputError(path_, field, range, v.is_number() ? v.dump() : v.type_name());
    const double d = v.get<double>();  // exact for the range checked below
    if (d < static_cast<double>(lo) || d > static_cast<double>(hi)) throw InputError(path_, field, range, v.dump());
    return static_cast<int>(d);
  }
  const json& Array(const json& v, const std::string& field, std::int64_t size = -1) const {
    if (!v.is_array()) throw InputError(path_, field, "an array", v.type_name());
    if (size >= 0 && static_cast<std::int64_t>(v.size()) != size)
      throw InputError(path_, field, fmt::format("an array of {} entries", size), fmt::format("{} entries", v.size()));
    return v;
  }
  std::vector<double> Values(const json& obj, const std::string& key, const std::string& parent, int size) const {
    const std::string field = parent + "." + key;
    const json& a = Array(At(obj, key, field), field, size);
    std::vector<double> out(size);
    for (int k = 0; k < size; ++k) out[k] = Finite(a[k], fmt::format("{}[{}]", field, k));
    return out;
  }

 private:
  std::string path_;
};

// Every field ConvertSumoOutputs uses, checked against the scenario it embeds. The step
// count is bounded by the file's own size: scenario_inputs holds one number per step.
Bridge ReadBridge(const json& j, const std::string& path, const Scenario& scenario, size_t file_bytes) {
  const BridgeReader r(path);
  const Network& net = scenario.network;
  const int N = net.num_sections, NI = net.NumOnRamps(), NO = net.NumOffRamps(), n = net.NumStates();
  const double T = net.time_step;
  Bridge b;
  const std::int64_t max_steps = std::max<std::int64_t>(1, std::min<std::int64_t>(100000000, file_bytes / 2));
  b.steps = r.Integer(r.At(j, "steps", "steps"), "steps", 1, max_steps);
  b.detector_period_s = r.Finite(r.At(j, "detector_period_s", "detector_period_s"), "detector_period_s");
  if (!IsConvertPeriodMultiple(b.detector_period_s, T))
    throw InputError(path, "detector_period_s", fmt::format("a positive multiple of T = {} s (at most 1e9 T)", T),
                     fmt::format("{}", b.detector_period_s));
  b.entry_edge = r.String(r.At(j, "entry_edge", "entry_edge"), "entry_edge");
  b.exit_edge = r.String(r.At(j, "exit_edge", "exit_edge"), "exit_edge");

  const json& cells = r.Array(r.At(j, "cells", "cells"), "cells", n);
  std::vector<bool> state_seen(n, false);
  for (size_t c = 0; c < cells.size(); ++c) {
    const std::string field = fmt::format("cells[{}]", c);
    const int state = r.Integer(r.At(cells[c], "state", field + ".state"), field + ".state", 1, n);
    if (state_seen[state - 1])
      throw InputError(path, field + ".state", fmt::format("each state 1..{} once", n), fmt::format("{} again", state));
    state_seen[state - 1] = true;
    const json& edges = r.Array(r.At(cells[c], "edges", field + ".edges"), field + ".edges");
    for (size_t e = 0; e < edges.size(); ++e) {
      const std::string ef = fmt::format("{}.edges[{}]", field, e);
      const std::string id = r.String(edges[e], ef);
      if (!b.cell_of.emplace(id, state - 1).second)
        throw InputError(path, ef, "an edge of one cell only", fmt::format("'{}', already in another cell", id));
    }
  }
  const json& last = r.Array(r.At(j, "section_last_edges", "section_last_edges"), "section_last_edges", N);
  for (int i = 0; i < N; ++i) b.section_last_edges.push_back(r.String(last[i], fmt::format("section_last_edges[{}]", i)));

  const int p = scenario.sensors.NumSensors();
  const json& sensors = r.Array(r.At(j, "sensors", "sensors"), "sensors", p);
  for (int s = 0; s < p; ++s) {
    const std::string field = fmt::format("sensors[{}].loops", s);
    const json& loops = r.Array(r.At(sensors[s], "loops", field), field);
    if (loops.empty()) throw InputError(path, field, "at least one loop", "none");
    std::vector<std::string> ids;
    for (size_t q = 0; q < loops.size(); ++q) ids.push_back(r.String(loops[q], fmt::format("{}[{}]", field, q)));
    b.sensor_loops.push_back(std::move(ids));
  }

  const json& fixed = r.At(j, "scenario_inputs", "scenario_inputs");
  const int K = b.steps;
  b.scenario_inputs["f_out"] = r.Values(fixed, "f_out", "scenario_inputs", K);
  for (int o = 0; o < NO; ++o) {
    for (const char* name : {"fcheck", "beta"}) {
      const std::string key = fmt::format("{}_{}", name, o + 1);
      b.scenario_inputs[key] = r.Values(fixed, key, "scenario_inputs", K);
    }
  }
  for (int i = 0; i < NI; ++i) {
    const std::string key = fmt::format("xi_{}", i + 1);
    b.scenario_inputs[key] = r.Values(fixed, key, "scenario_inputs", K);
  }
  return b;
}

// One conversion, its stages in order (ConvertSumoOutputs): edge data, detector
// intervals, inputs, then the files. The bridge and its scenario are read before.
struct SumoConvertRun {
  SumoConvertRun(const fs::path& sumo_dir_in, const fs::path& out_dir_in, const SumoConvertOptions& options_in,
                 const json& bridge_in, const BridgeReader& reader_in, const Scenario& scenario_in, const Bridge& b_in)
      : sumo_dir(sumo_dir_in), out_dir(out_dir_in), options(options_in), bridge(bridge_in), reader(reader_in),
        scenario(scenario_in), b(b_in) {}

  void ReadEdgeDataCounts();
  void ReadDetectorIntervals();
  void BuildInputs();
  void WriteStateAndSensorFiles();
  /// The calibration's inputs: fd_samples.csv (and the scenario beside it), ramp_samples.csv.
  void WriteCalibrationSamples() {
    WriteFdSamples();
    WriteRampSamples();
  }
  void WriteFdSamples();
  void WriteRampSamples();
  /// summary.json; returns the summary it wrote.
  SumoConvertSummary WriteConversionSummary();

  const fs::path& sumo_dir;
  const fs::path& out_dir;
  const SumoConvertOptions& options;
  const json& bridge;
  const BridgeReader& reader;
  const Scenario& scenario;
  const Bridge& b;
  const Network& net = scenario.network;
  const int N = net.num_sections, NI = net.NumOnRamps(), NO = net.NumOffRamps(), n = net.NumStates();
  const int K = b.steps;
  const double T = net.time_step, l = net.cell_length;
  SumoConvertSummary summary;
  // Per step, from edgedata.xml: vehicles per cell, Edie distance per cell, boundary counts.
  Eigen::MatrixXd vehicles = Eigen::MatrixXd::Zero(n, K), distance = Eigen::MatrixXd::Zero(n, K);
  Eigen::VectorXd entry_left = Eigen::VectorXd::Zero(K), exit_entered = Eigen::VectorXd::Zero(K);
  Eigen::MatrixXd on_departed = Eigen::MatrixXd::Zero(NI, K), off_entered = Eigen::MatrixXd::Zero(NO, K);
  Eigen::MatrixXd off_arrived = Eigen::MatrixXd::Zero(NO, K), section_left = Eigen::MatrixXd::Zero(N, K);
  Eigen::MatrixXd states;
  Eigen::VectorXd inflow, outflow;
  // Per sensor and detector interval, from detectors.xml.
  const double P = b.detector_period_s;
  const int Pk = static_cast<int>(std::lround(P / T));
  const int intervals = (K + Pk - 1) / Pk;
  const int p = static_cast<int>(b.sensor_loops.size());
  std::vector<int> loops_of = std::vector<int>(p, 0);
  Eigen::MatrixXd density = Eigen::MatrixXd::Zero(p, intervals), flow = Eigen::MatrixXd::Zero(p, intervals);
  Eigen::MatrixXd occupancy = Eigen::MatrixXd::Zero(p, intervals);
  InputProfile profile;
};

}  // namespace

bool SumoConvertOptions::IsValid(double time_step, std::string* error) const {
  if (!LoopOptionsValid(effective_vehicle_length_m, jam_spacing_m, error)) return false;
  if (!IsConvertPeriodMultiple(input_period_seconds, time_step)) {
    if (error) *error = fmt::format("input period {} s is not a positive multiple of T = {} s", input_period_seconds, time_step);
    return false;
  }
  if (!IsConvertPeriodMultiple(split_period_seconds, time_step)) {
    if (error) *error = fmt::format("split period {} s is not a positive multiple of T = {} s", split_period_seconds, time_step);
    return false;
  }
  if (!IsConvertPeriodMultiple(calibration_period_seconds, time_step)) {
    if (error)
      *error = fmt::format("calibration period {} s is not a positive multiple of T = {} s", calibration_period_seconds, time_step);
    return false;
  }
  return true;
}

std::string SumoConvertSummary::BriefReport() const {
  return fmt::format(
      "{} steps converted: {:.0f} vehicles entered the cells, {:.0f} left, {:.1f} inside at the end "
      "(conservation error {:.2f} vehicles); {} detector intervals, {} missing readings; max density "
      "{:.4f} veh/m; {} flow-density samples",
      steps, vehicles_entered, vehicles_left, vehicles_final, conservation_error, detector_intervals,
      missing_detector_readings, max_density_veh_per_m, fd_samples);
}

void SumoConvertRun::ReadEdgeDataCounts() {
  // Roles of edges.
  const std::map<std::string, int>& cell_of = b.cell_of;
  std::map<std::string, int> last_piece_of;
  for (int i = 0; i < N; ++i) last_piece_of[b.section_last_edges[i]] = i;
  const std::string& entry = b.entry_edge;
  const std::string& exit = b.exit_edge;

  // --- edgedata.xml: per step, vehicles per cell, Edie distance per cell, boundary counts.
  const std::string ed_path = (sumo_dir / "edgedata.xml").string();
  const std::vector<sumo_xml::Tag> tags = sumo_xml::Scan(sumo_xml::ReadFile(ed_path), ed_path);
  std::vector<bool> seen(K, false);
  int k = -1;
  double duration = T;
  for (const sumo_xml::Tag& t : tags) {
    if (t.name == "interval") {
      const double begin = NonNegative(t, "begin", ed_path), end = NonNegative(t, "end", ed_path);
      duration = end - begin;
      const double step = begin / T;
      // Intervals beyond the horizon are ignored; the bound keeps lround within int.
      if (step >= K - 0.5) {
        k = -1;
        continue;
      }
      k = static_cast<int>(std::lround(step));
      if (std::fabs(begin - k * T) > 1e-6 || std::fabs(duration - T) > 1e-6)
        throw InputError(ed_path, fmt::format("line {}, <interval>", t.line),
                         fmt::format("intervals of T = {} s on the step grid", T),
                         fmt::format("begin {} end {}", begin, end));
      if (seen[k])
        throw InputError(ed_path, fmt::format("line {}, <interval>", t.line), "one interval per step",
                         fmt::format("a second interval beginning at {} s", begin));
      seen[k] = true;
      continue;
    }
    if (t.name != "edge" || k < 0) continue;
    const std::string& id = sumo_xml::Text(t, "id", ed_path);
    const double sampled = AttrOr(t, "sampledSeconds", 0.0, ed_path);
    const double speed = AttrOr(t, "speed", 0.0, ed_path);
    const auto c = cell_of.find(id);
    if (c != cell_of.end()) {
      vehicles(c->second, k) += sampled / duration;
      distance(c->second, k) += sampled * speed;
    }
    if (id == entry) entry_left[k] += AttrOr(t, "left", 0.0, ed_path);
    if (id == exit) exit_entered[k] += AttrOr(t, "entered", 0.0, ed_path);
    const auto lp = last_piece_of.find(id);
    if (lp != last_piece_of.end()) section_left(lp->second, k) += AttrOr(t, "left", 0.0, ed_path);
    if (c != cell_of.end() && c->second >= N && c->second < N + NI && id.rfind("on", 0) == 0)
      on_departed(c->second - N, k) += AttrOr(t, "departed", 0.0, ed_path);
    if (c != cell_of.end() && c->second >= N + NI && id.rfind("off", 0) == 0) {
      off_entered(c->second - N - NI, k) += AttrOr(t, "entered", 0.0, ed_path);
      off_arrived(c->second - N - NI, k) += AttrOr(t, "arrived", 0.0, ed_path);
    }
  }
  for (int s = 0; s < K; ++s)
    if (!seen[s])
      throw InputError(ed_path, "interval", fmt::format("an edgeData interval for every step 0..{}", K - 1),
                       fmt::format("none beginning at {} s", s * T));
  states = vehicles / l;
  summary.max_density_veh_per_m = states.maxCoeff();
  inflow = entry_left + on_departed.colwise().sum().transpose();
  outflow = exit_entered + off_arrived.colwise().sum().transpose();
  summary.vehicles_entered = inflow.sum();
  summary.vehicles_left = outflow.sum();
  summary.vehicles_final = vehicles.col(K - 1).sum();
  summary.conservation_error = std::fabs(summary.vehicles_final - (summary.vehicles_entered - summary.vehicles_left));
}

void SumoConvertRun::ReadDetectorIntervals() {
  // --- detectors.xml: per sensor and interval, density = sum over loops of LoopDensity.
  summary.detector_intervals = intervals;
  std::map<std::string, int> sensor_of_loop;
  for (int s = 0; s < p; ++s)
    for (const std::string& loop : b.sensor_loops[s]) {
      sensor_of_loop[loop] = s;
      ++loops_of[s];
    }
  Eigen::MatrixXi records = Eigen::MatrixXi::Zero(p, intervals);
  if (p > 0) {
    const std::string det_path = (sumo_dir / "detectors.xml").string();
    for (const sumo_xml::Tag& t : sumo_xml::Scan(sumo_xml::ReadFile(det_path), det_path)) {
      if (t.name != "interval") continue;
      const auto s = sensor_of_loop.find(sumo_xml::Text(t, "id", det_path));
      if (s == sensor_of_loop.end()) continue;
      const double slot = NonNegative(t, "begin", det_path) / P;
      if (slot >= intervals - 0.5) continue;
      const int q = static_cast<int>(std::lround(slot));
      const double occ = NonNegative(t, "occupancy", det_path);
      const double rho = LoopDensity(occ, options.effective_vehicle_length_m, options.jam_spacing_m);
      if (LoopSaturated(occ, options.effective_vehicle_length_m, options.jam_spacing_m)) ++summary.saturated_loop_readings;
      density(s->second, q) += rho;
      occupancy(s->second, q) += occ / loops_of[s->second];
      flow(s->second, q) += NonNegative(t, "flow", det_path);
      ++records(s->second, q);
    }
  }
  for (int s = 0; s < p; ++s)
    for (int q = 0; q < intervals; ++q)
      if (records(s, q) < loops_of[s]) {
        ++summary.missing_detector_readings;
        density(s, q) = occupancy(s, q) = flow(s, q) = std::numeric_limits<double>::quiet_NaN();
      }
}

void SumoConvertRun::BuildInputs() {
  // --- Inputs per input period.
  const int Pu = static_cast<int>(std::lround(options.input_period_seconds / T));
  profile.u.resize(net.NumInputs(), K);
  profile.beta.resize(NO, K);
  // No xi rows: xi is a parameter of the model's merge, not something SUMO measured, so
  // inputs.csv has no xi_j columns and the estimators take the scenario's (the one
  // `rampart calibrate --ramp-data` fits from ramp_samples.csv; docs/decisions.md).
  const auto& fixed = b.scenario_inputs;
  for (int s = 0; s < K; ++s) {
    profile.u(1, s) = fixed.at("f_out")[s];
    for (int o = 0; o < NO; ++o) profile.u(2 + NI + o, s) = fixed.at(fmt::format("fcheck_{}", o + 1))[s];
  }
  for (int k0 = 0; k0 < K; k0 += Pu) {
    const int len = std::min(Pu, K - k0);
    const double seconds = len * T;
    profile.u.row(0).segment(k0, len).setConstant(entry_left.segment(k0, len).sum() / seconds);
    for (int j = 0; j < NI; ++j)
      profile.u.row(2 + j).segment(k0, len).setConstant(on_departed.row(j).segment(k0, len).sum() / seconds);
  }
  const int Pb = static_cast<int>(std::lround(options.split_period_seconds / T));
  for (int k0 = 0; k0 < K; k0 += Pb) {
    const int len = std::min(Pb, K - k0);
    for (int o = 0; o < NO; ++o) {
      const double out = section_left.row(net.off_ramp_sections[o]).segment(k0, len).sum();
      const double off = off_entered.row(o).segment(k0, len).sum();
      const double beta = out > 0.0 ? std::min(1.0, off / out) : fixed.at(fmt::format("beta_{}", o + 1))[k0];
      profile.beta.row(o).segment(k0, len).setConstant(beta);
    }
  }
}

void SumoConvertRun::WriteStateAndSensorFiles() {
  // --- Files.
  const std::vector<std::string> state_cols = StateColumnNames(net);
  std::string sc;
  for (size_t c = 0; c < state_cols.size(); ++c) sc += (c ? "," : "") + state_cols[c];
  sc += "\n";
  for (int s = 0; s < K; ++s) {
    sc += fmt::format("{},{:.17g}", s, s * T);
    for (int j = 0; j < n; ++j) sc += fmt::format(",{:.17g}", states(j, s));
    sc += "\n";
  }
  WriteFileAtomically(out_dir / "states.csv", sc);

  const std::vector<std::string> sensor_cols = SensorColumnNames(net, scenario.sensors);
  std::string mc = "# SUMO E1 loops: density = sum over the cell's lanes of min(occupancy / (100 L_eff), 1 / spacing), ";
  mc += fmt::format("L_eff = {} m, jam spacing {} m; each {} s interval held over its steps\n",
                    options.effective_vehicle_length_m, options.jam_spacing_m, P);
  mc += "# units: time_s=s";
  for (size_t c = 2; c < sensor_cols.size(); ++c) mc += ", " + sensor_cols[c] + "=veh/m";
  mc += "\n";
  for (size_t c = 0; c < sensor_cols.size(); ++c) mc += (c ? "," : "") + sensor_cols[c];
  mc += "\n";
  for (int s = 0; s < K; ++s) {
    mc += fmt::format("{},{:.17g}", s, s * T);
    for (int j = 0; j < p; ++j) {
      const double v = density(j, s / Pk);
      mc += std::isfinite(v) ? fmt::format(",{:.17g}", v) : std::string(",nan");
    }
    mc += "\n";
  }
  WriteFileAtomically(out_dir / "measurements.csv", mc);

  std::string raw = "# SUMO E1 loops per sensor and interval: flow summed over lanes, occupancy averaged over lanes\n";
  raw += "interval_begin_s,interval_end_s";
  for (int j = 0; j < p; ++j) {
    const std::string name = sensor_cols[2 + j];
    raw += fmt::format(",{}_flow_veh_per_h,{}_occupancy_percent,{}_lanes", name, name, name);
  }
  raw += "\n";
  for (int q = 0; q < intervals; ++q) {
    raw += fmt::format("{:.6g},{:.6g}", q * P, std::min(K * T, (q + 1) * P));
    for (int j = 0; j < p; ++j) raw += fmt::format(",{:.6g},{:.6g},{}", flow(j, q), occupancy(j, q), loops_of[j]);
    raw += "\n";
  }
  WriteFileAtomically(out_dir / "detectors.csv", raw);

  WriteFileAtomically(out_dir / "inputs.csv", InputProfileToCsv(net, profile));

  std::string fl = "step,time_s,inflow_veh_per_s,outflow_veh_per_s,vehicles_in_cells\n";
  for (int s = 0; s < K; ++s)
    fl += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g}\n", s, s * T, inflow[s] / T, outflow[s] / T, vehicles.col(s).sum());
  WriteFileAtomically(out_dir / "flows.csv", fl);
}

void SumoConvertRun::WriteFdSamples() {
  // Edie's definitions over a cell and a window tau: rho = TTS / (l tau), q = TTD / (l tau),
  // per lane with the scenario's lane count.
  const int Pc = static_cast<int>(std::lround(options.calibration_period_seconds / T));
  std::string fd = "# Edie flow-density samples per section and window, per lane (scenario lane counts)\n";
  fd += "section,lanes,window_begin_s,density_veh_per_m,flow_veh_per_s\n";
  for (int k0 = 0; k0 + Pc <= K; k0 += Pc) {
    for (int i = 0; i < N; ++i) {
      const double tts = vehicles.row(i).segment(k0, Pc).sum() * T, ttd = distance.row(i).segment(k0, Pc).sum();
      const double tau = Pc * T, lanes = net.Lanes(i);
      fd += fmt::format("{},{},{:.6g},{:.9g},{:.9g}\n", i + 1, net.Lanes(i), k0 * T, tts / (l * tau * lanes),
                        ttd / (l * tau * lanes));
      ++summary.fd_samples;
    }
  }
  WriteFileAtomically(out_dir / "fd_samples.csv", fd);

  // The scenario of the run: inputs from inputs.csv, K - 1 steps (x[0..K-1] as in states.csv),
  // starting empty like SUMO.
  json sj = json::parse(scenario.json_text);
  sj["inputs"] = {{"csv", "inputs.csv"}};
  sj["steps"] = K - 1;
  sj["initial_state"] = {{"sections_veh_per_m", 0.0}, {"on_ramps_veh_per_m", 0.0}, {"off_ramps_veh_per_m", 0.0}};
  sj["description"] = "SUMO run of " + scenario.name + " (rampart sumo convert): " + scenario.description;
  WriteFileAtomically(out_dir / "scenario.json", sj.dump(2) + "\n");
}

void SumoConvertRun::WriteRampSamples() {
  // Per on-ramp and calibration window, Edie's definitions over the ramp (one lane, the
  // length l of its SUMO edge, as states.csv) and over the section it merges into (per
  // lane): what RunDiagramCalibration::CalibrateMergeShares fits xi from (ReadRampSamplesCsv).
  const int Pc = static_cast<int>(std::lround(options.calibration_period_seconds / T));
  const double tau = Pc * T;
  std::string rs = "# Edie samples per on-ramp and window: the ramp's density and flow (one lane) and the density of the ";
  rs += "section it merges into (per lane)\n" + std::string(kRampSamplesHeader) + "\n";
  for (int k0 = 0; k0 + Pc <= K; k0 += Pc)
    for (int j = 0; j < NI; ++j) {
      const int i = net.on_ramp_sections[j], r = N + j;
      const double lanes = net.Lanes(i);
      rs += fmt::format("{},{},{},{:.6g},{:.9g},{:.9g},{:.9g}\n", j + 1, i + 1, net.Lanes(i), k0 * T,
                        vehicles.row(r).segment(k0, Pc).sum() * T / (l * tau),
                        distance.row(r).segment(k0, Pc).sum() / (l * tau),
                        vehicles.row(i).segment(k0, Pc).sum() * T / (l * tau * lanes));
    }
  WriteFileAtomically(out_dir / "ramp_samples.csv", rs);
}

SumoConvertSummary SumoConvertRun::WriteConversionSummary() {
  if (summary.saturated_loop_readings > 0)
    summary.warnings.push_back(fmt::format(
        "{} loop readings above the jam density 1 / {} m capped (a vehicle standing on the loop)",
        summary.saturated_loop_readings, options.jam_spacing_m));
  if (summary.missing_detector_readings > 0)
    summary.warnings.push_back(fmt::format("{} (sensor, interval) detector readings missing: written as nan",
                                           summary.missing_detector_readings));
  if (bridge.contains("warnings")) {
    const json& warnings = reader.Array(bridge["warnings"], "warnings");
    for (size_t w = 0; w < warnings.size(); ++w)
      summary.warnings.push_back(reader.String(warnings[w], fmt::format("warnings[{}]", w)));
  }
  nlohmann::ordered_json sum;
  sum["format"] = "rampart-sumo-conversion";
  sum["format_version"] = 1;
  sum["steps"] = K;
  sum["time_step_s"] = T;
  sum["vehicles_entered"] = summary.vehicles_entered;
  sum["vehicles_left"] = summary.vehicles_left;
  sum["vehicles_final"] = summary.vehicles_final;
  sum["conservation_error_vehicles"] = summary.conservation_error;
  sum["detector_period_s"] = P;
  sum["detector_intervals"] = intervals;
  sum["missing_detector_readings"] = summary.missing_detector_readings;
  sum["effective_vehicle_length_m"] = options.effective_vehicle_length_m;
  sum["jam_spacing_m"] = options.jam_spacing_m;
  sum["saturated_loop_readings"] = summary.saturated_loop_readings;
  sum["input_period_s"] = options.input_period_seconds;
  sum["split_period_s"] = options.split_period_seconds;
  sum["calibration_period_s"] = options.calibration_period_seconds;
  sum["max_density_veh_per_m"] = summary.max_density_veh_per_m;
  sum["fd_samples"] = summary.fd_samples;
  sum["warnings"] = summary.warnings;
  sum["files"] = {"states.csv", "measurements.csv", "detectors.csv", "inputs.csv", "flows.csv",
                  "fd_samples.csv", "ramp_samples.csv", "scenario.json", "summary.json"};
  WriteFileAtomically(out_dir / "summary.json", sum.dump(2) + "\n");
  return summary;
}

SumoConvertSummary ConvertSumoOutputs(const fs::path& sumo_dir, const fs::path& out_dir,
                                      const SumoConvertOptions& options) {
  const std::string bridge_path = (sumo_dir / "bridge.json").string();
  const std::string bridge_text = sumo_xml::ReadFile(bridge_path);
  json bridge;
  try {
    bridge = json::parse(bridge_text);
  } catch (const json::exception& e) {
    throw InputError(bridge_path, "", "JSON written by rampart sumo export", e.what());
  }
  const BridgeReader reader(bridge_path);
  if (!bridge.is_object() || bridge.value("format", json()) != "rampart-sumo-bridge")
    throw InputError(bridge_path, "format", "\"rampart-sumo-bridge\"",
                     bridge.is_object() && bridge.contains("format") ? bridge["format"].dump() : "none");
  const std::string base_dir =
      bridge.contains("scenario_base_dir") ? reader.String(bridge["scenario_base_dir"], "scenario_base_dir") : "";
  const Scenario scenario = ParseScenario(reader.String(reader.At(bridge, "scenario_json", "scenario_json"), "scenario_json"),
                                          bridge_path + " (scenario_json)", base_dir);
  const Network& net = scenario.network;
  std::string error;
  if (!options.IsValid(net.time_step, &error)) throw InputError("sumo convert options", "", error);
  const Bridge b = ReadBridge(bridge, bridge_path, scenario, bridge_text.size());
  SumoConvertRun run(sumo_dir, out_dir, options, bridge, reader, scenario, b);
  run.summary.steps = b.steps;
  run.ReadEdgeDataCounts();
  run.ReadDetectorIntervals();
  run.BuildInputs();
  run.WriteStateAndSensorFiles();
  run.WriteCalibrationSamples();
  return run.WriteConversionSummary();
}

}  // namespace rampart::model
