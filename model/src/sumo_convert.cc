// SUMO outputs -> rampart files (include/rampart/model/sumo.h, docs/sumo.md).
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
#include "rampart/model/sumo.h"
#include "sumo_xml.h"

namespace rampart::model {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

bool IsMultipleOf(double period, double step) {
  const double r = period / step;
  return r >= 1.0 - 1e-9 && std::fabs(r - std::round(r)) < 1e-9 * std::max(1.0, r);
}

double AttrOr(const sumo_xml::Tag& t, const char* name, double fallback, const std::string& source) {
  return t.attrs.count(name) ? sumo_xml::Number(t, name, source) : fallback;
}

}  // namespace

bool SumoConvertOptions::IsValid(double time_step, std::string* error) const {
  if (!(effective_vehicle_length_m > 0.0) || !std::isfinite(effective_vehicle_length_m)) {
    if (error) *error = fmt::format("effective vehicle length: expected > 0 m, got {}", effective_vehicle_length_m);
    return false;
  }
  if (!IsMultipleOf(input_period_seconds, time_step)) {
    if (error) *error = fmt::format("input period {} s is not a positive multiple of T = {} s", input_period_seconds, time_step);
    return false;
  }
  if (!IsMultipleOf(split_period_seconds, time_step)) {
    if (error) *error = fmt::format("split period {} s is not a positive multiple of T = {} s", split_period_seconds, time_step);
    return false;
  }
  if (!IsMultipleOf(calibration_period_seconds, time_step)) {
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

SumoConvertSummary ConvertSumoOutputs(const fs::path& sumo_dir, const fs::path& out_dir,
                                      const SumoConvertOptions& options) {
  const std::string bridge_path = (sumo_dir / "bridge.json").string();
  json bridge;
  try {
    bridge = json::parse(sumo_xml::ReadFile(bridge_path));
  } catch (const json::exception& e) {
    throw InputError(bridge_path, "", "JSON written by rampart sumo export", e.what());
  }
  if (bridge.value("format", "") != "rampart-sumo-bridge")
    throw InputError(bridge_path, "format", "\"rampart-sumo-bridge\"", bridge.value("format", "none"));
  const Scenario scenario = ParseScenario(bridge.at("scenario_json").get<std::string>(), bridge_path + " (scenario_json)",
                                          bridge.value("scenario_base_dir", std::string()));
  const Network& net = scenario.network;
  std::string error;
  if (!options.IsValid(net.time_step, &error)) throw InputError("sumo convert options", "", error);
  const int N = net.num_sections, NI = net.NumOnRamps(), NO = net.NumOffRamps(), n = net.NumStates();
  const int K = bridge.at("steps").get<int>();
  const double T = net.time_step, l = net.cell_length;
  SumoConvertSummary summary;
  summary.steps = K;

  // Roles of edges.
  std::map<std::string, int> cell_of;
  for (const json& c : bridge.at("cells"))
    for (const json& e : c.at("edges")) cell_of[e.get<std::string>()] = c.at("state").get<int>() - 1;
  std::map<std::string, int> last_piece_of;
  for (int i = 0; i < N; ++i) last_piece_of[bridge.at("section_last_edges")[i].get<std::string>()] = i;
  const std::string entry = bridge.at("entry_edge"), exit = bridge.at("exit_edge");

  // --- edgedata.xml: per step, vehicles per cell, Edie distance per cell, boundary counts.
  const std::string ed_path = (sumo_dir / "edgedata.xml").string();
  const std::vector<sumo_xml::Tag> tags = sumo_xml::Scan(sumo_xml::ReadFile(ed_path), ed_path);
  Eigen::MatrixXd vehicles = Eigen::MatrixXd::Zero(n, K), distance = Eigen::MatrixXd::Zero(n, K);
  Eigen::VectorXd entry_left = Eigen::VectorXd::Zero(K), exit_entered = Eigen::VectorXd::Zero(K);
  Eigen::MatrixXd on_departed = Eigen::MatrixXd::Zero(NI, K), off_entered = Eigen::MatrixXd::Zero(NO, K);
  Eigen::MatrixXd off_arrived = Eigen::MatrixXd::Zero(NO, K), section_left = Eigen::MatrixXd::Zero(N, K);
  std::vector<bool> seen(K, false);
  int k = -1;
  double duration = T;
  for (const sumo_xml::Tag& t : tags) {
    if (t.name == "interval") {
      const double begin = sumo_xml::Number(t, "begin", ed_path), end = sumo_xml::Number(t, "end", ed_path);
      k = static_cast<int>(std::lround(begin / T));
      duration = end - begin;
      if (std::fabs(begin - k * T) > 1e-6 || std::fabs(duration - T) > 1e-6)
        throw InputError(ed_path, fmt::format("line {}, <interval>", t.line),
                         fmt::format("intervals of T = {} s on the step grid", T),
                         fmt::format("begin {} end {}", begin, end));
      if (k >= K) k = -1;
      else seen[k] = true;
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
    if (c != cell_of.end() && c->second >= N && c->second < N + NI && id[0] == 'o' && id[1] == 'n')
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
  const Eigen::MatrixXd states = vehicles / l;
  summary.max_density_veh_per_m = states.maxCoeff();
  Eigen::VectorXd inflow = entry_left + on_departed.colwise().sum().transpose();
  Eigen::VectorXd outflow = exit_entered + off_arrived.colwise().sum().transpose();
  summary.vehicles_entered = inflow.sum();
  summary.vehicles_left = outflow.sum();
  summary.vehicles_final = vehicles.col(K - 1).sum();
  summary.conservation_error = std::fabs(summary.vehicles_final - (summary.vehicles_entered - summary.vehicles_left));

  // --- detectors.xml: per sensor and interval, density = sum over loops occupancy / (100 L_eff).
  const double P = bridge.at("detector_period_s").get<double>();
  const int Pk = static_cast<int>(std::lround(P / T));
  const int intervals = (K + Pk - 1) / Pk;
  summary.detector_intervals = intervals;
  const json& sensors = bridge.at("sensors");
  const int p = static_cast<int>(sensors.size());
  std::map<std::string, int> sensor_of_loop;
  std::vector<int> loops_of(p, 0);
  for (int s = 0; s < p; ++s)
    for (const json& loop : sensors[s].at("loops")) {
      sensor_of_loop[loop.get<std::string>()] = s;
      ++loops_of[s];
    }
  Eigen::MatrixXd density = Eigen::MatrixXd::Zero(p, intervals), flow = Eigen::MatrixXd::Zero(p, intervals);
  Eigen::MatrixXd occupancy = Eigen::MatrixXd::Zero(p, intervals);
  Eigen::MatrixXi records = Eigen::MatrixXi::Zero(p, intervals);
  if (p > 0) {
    const std::string det_path = (sumo_dir / "detectors.xml").string();
    for (const sumo_xml::Tag& t : sumo_xml::Scan(sumo_xml::ReadFile(det_path), det_path)) {
      if (t.name != "interval") continue;
      const auto s = sensor_of_loop.find(sumo_xml::Text(t, "id", det_path));
      if (s == sensor_of_loop.end()) continue;
      const int q = static_cast<int>(std::lround(sumo_xml::Number(t, "begin", det_path) / P));
      if (q < 0 || q >= intervals) continue;
      const double occ = sumo_xml::Number(t, "occupancy", det_path);
      density(s->second, q) += occ / (100.0 * options.effective_vehicle_length_m);
      occupancy(s->second, q) += occ / loops_of[s->second];
      flow(s->second, q) += sumo_xml::Number(t, "flow", det_path);
      ++records(s->second, q);
    }
  }
  for (int s = 0; s < p; ++s)
    for (int q = 0; q < intervals; ++q)
      if (records(s, q) < loops_of[s]) {
        ++summary.missing_detector_readings;
        density(s, q) = occupancy(s, q) = flow(s, q) = std::numeric_limits<double>::quiet_NaN();
      }

  // --- Inputs per input period.
  const int Pu = static_cast<int>(std::lround(options.input_period_seconds / T));
  InputProfile profile;
  profile.u.resize(net.NumInputs(), K);
  profile.beta.resize(NO, K);
  profile.xi.resize(NI, K);
  const json& fixed = bridge.at("scenario_inputs");
  for (int s = 0; s < K; ++s) {
    profile.u(1, s) = fixed.at("f_out")[s].get<double>();
    for (int o = 0; o < NO; ++o) profile.u(2 + NI + o, s) = fixed.at(fmt::format("fcheck_{}", o + 1))[s].get<double>();
    for (int j = 0; j < NI; ++j) profile.xi(j, s) = fixed.at(fmt::format("xi_{}", j + 1))[s].get<double>();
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
      const double beta = out > 0.0 ? std::min(1.0, off / out) : fixed.at(fmt::format("beta_{}", o + 1))[k0].get<double>();
      profile.beta.row(o).segment(k0, len).setConstant(beta);
    }
  }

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
  std::string mc = "# SUMO E1 loops: density = sum over the cell's lanes of occupancy / (100 L_eff), ";
  mc += fmt::format("L_eff = {} m; each {} s interval held over its steps\n", options.effective_vehicle_length_m, P);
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

  if (summary.missing_detector_readings > 0)
    summary.warnings.push_back(fmt::format("{} (sensor, interval) detector readings missing: written as nan",
                                           summary.missing_detector_readings));
  for (const json& w : bridge.value("warnings", json::array())) summary.warnings.push_back(w.get<std::string>());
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
  sum["input_period_s"] = options.input_period_seconds;
  sum["split_period_s"] = options.split_period_seconds;
  sum["calibration_period_s"] = options.calibration_period_seconds;
  sum["max_density_veh_per_m"] = summary.max_density_veh_per_m;
  sum["fd_samples"] = summary.fd_samples;
  sum["warnings"] = summary.warnings;
  sum["files"] = {"states.csv", "measurements.csv", "detectors.csv", "inputs.csv", "flows.csv",
                  "fd_samples.csv", "scenario.json", "summary.json"};
  WriteFileAtomically(out_dir / "summary.json", sum.dump(2) + "\n");
  return summary;
}

}  // namespace rampart::model
