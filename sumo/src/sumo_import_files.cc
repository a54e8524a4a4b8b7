// The files of a SUMO import (sumo_import_run.h): data CSVs, scenario.json, import.json
// (docs/sumo.md, "Importing a SUMO network"). Nothing is written before these stages.
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "rampart/model/one_based.h"
#include "rampart/model/output.h"
#include "rampart/model/profiles.h"
#include "rampart/model/simulator.h"
#include "sumo_import_run.h"

namespace rampart::model::sumo_corridor {
namespace {

using nlohmann::ordered_json;

}  // namespace

std::string SumoImportRun::MatrixCsv(const std::vector<std::string>& header, const Eigen::MatrixXd& m, int stride,
                                     const std::string& comment) const {
  std::string s = comment;
  for (size_t k = 0; k < header.size(); ++k) s += (k ? "," : "") + header[k];
  s += "\n";
  for (int k = 0; k < m.cols(); k += stride) {
    s += fmt::format("{},{:.17g}", k, k * T);
    for (int r = 0; r < m.rows(); ++r)
      s += std::isfinite(m(r, k)) ? fmt::format(",{:.17g}", m(r, k)) : std::string(",nan");
    s += "\n";
  }
  return s;
}

void SumoImportRun::WriteDataFiles() {
  // --- Files (nothing is written before this point).
  const std::vector<std::string> state_cols = StateColumnNames(nw);
  if (summary.has_truth) {
    WriteFileAtomically(out_dir / "states.csv", MatrixCsv(state_cols, truth, 1, ""));
    WriteFileAtomically(out_dir / "truth.csv",
                        MatrixCsv(state_cols, truth, Pk,
                                   fmt::format("# SUMO edge data: mean density of each cell over [t, t + {} s)\n", Pk * T)));
    summary.files.insert(summary.files.end(), {"states.csv", "truth.csv"});
    std::string fd = "# Edie flow-density samples per section and window, per lane (imported lane counts)\n";
    fd += "section,lanes,window_begin_s,density_veh_per_m,flow_veh_per_s\n";
    const int Pc = std::max(Pk, static_cast<int>(std::lround(o.calibration_period_s / T)) / Pk * Pk);
    for (int k0 = 0; k0 + Pc <= K; k0 += Pc)
      for (int i = 0; i < N; ++i) {
        const double tau = Pc * T, l = nw.Length(i), a = nw.Lanes(i);
        const double tts = truth.row(i).segment(k0, Pc).sum() * T * l, ttd = distance.row(i).segment(k0, Pc).sum();
        fd += fmt::format("{},{},{:.6g},{:.9g},{:.9g}\n", i + 1, a, k0 * T, tts / (l * tau * a), ttd / (l * tau * a));
      }
    WriteFileAtomically(out_dir / "fd_samples.csv", fd);
    summary.files.push_back("fd_samples.csv");
    WriteFileAtomically(out_dir / "vehicle_count.csv",
                        MatrixCsv({"step", "time_s", "sumo_vehicles", "model_vehicles", "model_queued"}, count_series, 1,
                                  "# vehicles in the cells: SUMO's edge data and the imported model run on inputs.csv "
                                  "from SUMO's first interval mean at that interval's middle step (nan before it); "
                                  "vehicles waiting in the model's upstream queues\n"));
    summary.files.push_back("vehicle_count.csv");
  }
  if (p > 0) {
    std::vector<std::string> cols = SensorColumnNames(nw, layout);
    std::string comment = fmt::format(
        "# SUMO detectors: density = lanes x mean over the cell's fresh lanes of min(occupancy / (100 x {} m), 1 / {} m) (E1) or "
        "vehicles / length (E2); a reading over [a, b) is used from b on (causal), held until the next\n# units: ",
        o.effective_vehicle_length_m, o.jam_spacing_m);
    for (size_t k = 2; k < cols.size(); ++k) comment += (k > 2 ? ", " : "") + cols[k] + "=veh/m";
    comment += "\n";
    WriteFileAtomically(out_dir / "measurements.csv", MatrixCsv(cols, y, 1, comment));
    summary.files.push_back("measurements.csv");
  }
  WriteFileAtomically(out_dir / "inputs.csv", InputProfileToCsv(nw, profile));
  summary.files.push_back("inputs.csv");
}

void SumoImportRun::WriteScenarioFile() {
  const Eigen::VectorXd split_ratio = split_default;
  ordered_json net_j;
  net_j["num_sections"] = N;
  net_j["cell_length_m"] = nw.cell_lengths;
  net_j["time_step_s"] = T;
  net_j["free_flow_speed_m_per_s"] = nw.fd.free_flow_speed;
  net_j["congestion_wave_speed_m_per_s"] = nw.fd.congestion_wave_speed;
  net_j["critical_density_veh_per_m"] = nw.fd.critical_density;
  net_j["jam_density_veh_per_m"] = nw.fd.jam_density;
  net_j["on_ramp_sections"] = OneBased(nw.on_ramp_sections);
  net_j["off_ramp_sections"] = OneBased(nw.off_ramp_sections);
  net_j["lanes"] = nw.lanes;
  if (!nw.capacities.empty()) net_j["capacity_veh_per_s"] = nw.capacities;
  if (NI) net_j["on_ramp_length_m"] = nw.on_ramp_lengths;
  if (NO) net_j["off_ramp_length_m"] = nw.off_ramp_lengths;
  net_j["upstream_queue"] = true;
  ordered_json sc;
  sc["format_version"] = 1;
  sc["name"] = std::filesystem::path(o.net_path).stem().stem().string();
  sc["description"] = "imported from " + o.net_path + " by rampart import sumo";
  sc["network"] = net_j;
  if (NO) sc["split_ratio"] = std::vector<double>(split_ratio.data(), split_ratio.data() + NO);
  if (NI) sc["on_ramp_xi_m_per_s"] = std::vector<double>(xi.data(), xi.data() + NI);
  ordered_json sens;
  sens["sections"] = OneBased(layout.sections);
  sens["on_ramps"] = OneBased(layout.on_ramps);
  sens["off_ramps"] = OneBased(layout.off_ramps);
  sens["noise_variance"] = o.noise_variance;
  sc["sensors"] = sens;
  sc["steps"] = K - 1;
  sc["seed"] = 1;
  sc["inputs"] = {{"csv", "inputs.csv"}};
  WriteFileAtomically(out_dir / "scenario.json", sc.dump(2) + "\n");
  summary.files.push_back("scenario.json");
  if (p == 0) summary.guessed.push_back("no detectors: the scenario has no sensors (design needs at least one)");
  summary.guessed.push_back(fmt::format("sensor noise variance r = {} (veh/m)^2", o.noise_variance));
}

void SumoImportRun::WriteImportReport() {
  summary.num_sections = N;
  summary.num_on_ramps = NI;
  summary.num_off_ramps = NO;
  ordered_json rep;
  rep["format"] = "rampart-sumo-import";
  rep["format_version"] = 1;
  rep["net"] = o.net_path;
  rep["edgedata"] = o.edgedata_path;
  rep["detectors"] = o.detectors_path;
  rep["routes"] = o.routes_path;
  rep["time_step_s"] = T;
  rep["steps"] = K;
  rep["data_period_s"] = summary.data_period_s;
  rep["mainline"] = c.mainline;
  ordered_json cells = ordered_json::array();
  for (int j = 0; j < n; ++j) {
    ordered_json e;
    e["state"] = j + 1;
    e["name"] = nw.StateName(j);
    e["length_m"] = nw.Length(j);
    e["lanes"] = j < N ? nw.Lanes(j) : 1;
    ordered_json pieces = ordered_json::array();
    for (const Piece& pc : state_pieces[j]) pieces.push_back({{"edge", pc.edge}, {"fraction", pc.fraction}});
    e["edges"] = pieces;
    cells.push_back(e);
  }
  rep["cells"] = cells;
  ordered_json sj = ordered_json::array();
  for (const Detector& d : dets)
    sj.push_back({{"id", d.id}, {"kind", d.kind}, {"lane", d.lane}, {"state", d.state < 0 ? ordered_json(nullptr) : ordered_json(nw.StateName(d.state))},
                  {"readings", readings.count(d.id) ? readings.at(d.id).size() : 0}});
  rep["detectors_mapped"] = sj;
  rep["missing_sensor_steps"] = missing;
  rep["merged"] = summary.merged;
  rep["guessed"] = summary.guessed;
  rep["warnings"] = summary.warnings;
  ordered_json diagram;
  diagram["source"] = summary.diagram_source;
  diagram["free_flow_speed_m_per_s"] = nw.fd.free_flow_speed;
  diagram["capacity_veh_per_s_per_lane"] = nw.fd.Capacity();
  diagram["critical_density_veh_per_m"] = nw.fd.critical_density;
  diagram["jam_density_veh_per_m"] = nw.fd.jam_density;
  diagram["congestion_wave_speed_m_per_s"] = nw.fd.congestion_wave_speed;
  if (calibration.is_success())
    diagram["calibration"] = {{"free_flow_speed", calibration.free_flow_source},
                              {"capacity", calibration.capacity_source},
                              {"congestion_wave_speed", calibration.wave_source},
                              {"top_speed_m_per_s", calibration.top_speed_m_per_s},
                              {"samples", calibration.num_samples},
                              {"free", calibration.num_free},
                              {"congested", calibration.num_congested},
                              {"discharging", calibration.num_discharge}};
  rep["diagram"] = diagram;
  // Per mainline cell: the capacity the scenario uses, its rule and its discharge samples.
  ordered_json caps = ordered_json::array();
  for (int i = 0; i < N; ++i) {
    const bool recorded = i < static_cast<int>(cell_capacity_records.size());
    caps.push_back({{"section", i + 1},
                    {"lanes", nw.Lanes(i)},
                    {"capacity_veh_per_s", nw.SectionCapacity(i)},
                    {"source", recorded ? cell_capacity_records[i].source : std::string("lane-scaled")},
                    {"discharge_samples", recorded ? cell_capacity_records[i].discharge_samples : 0}});
  }
  rep["capacities"] = caps;
  ordered_json shares = ordered_json::array();
  for (int j = 0; j < NI; ++j) {
    const bool cal = j < static_cast<int>(merge_shares.size()) && merge_shares[j].calibrated;
    shares.push_back({{"on_ramp", j + 1},
                      {"section", nw.on_ramp_sections[j] + 1},
                      {"xi_m_per_s", xi[j]},
                      {"source", cal ? "calibrated" : "default"},
                      {"queued_windows", j < static_cast<int>(merge_shares.size()) ? merge_shares[j].num_queued : 0},
                      {"rule", j < static_cast<int>(merge_shares.size()) ? merge_shares[j].source
                                                                          : std::string("no calibration: w_c / 2")}});
  }
  rep["merge_shares"] = shares;
  if (summary.has_truth) {
    ordered_json per_state = ordered_json::array();
    for (int j = 0; j < n; ++j)
      per_state.push_back({{"state", nw.StateName(j)},
                           {"sumo_mean", summary.sumo_state_vehicles_mean[j]},
                           {"model_mean", summary.model_state_vehicles_mean[j]}});
    rep["vehicle_count"] = {{"sumo_mean", summary.sumo_vehicles_mean},
                            {"model_mean", summary.model_vehicles_mean},
                            {"relative_error", summary.vehicle_count_relative_error},
                            {"first_step", summary.vehicle_count_first_step},
                            {"model_queue_mean", summary.model_queue_mean},
                            {"per_state", per_state}};
  }
  summary.files.push_back("import.json");
  rep["files"] = summary.files;
  WriteFileAtomically(out_dir / "import.json", rep.dump(2) + "\n");
}

}  // namespace rampart::model::sumo_corridor
