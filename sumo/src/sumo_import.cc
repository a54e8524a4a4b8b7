// Any SUMO corridor and its outputs -> a rampart scenario and data files
// (include/rampart/sumo/sumo_import.h, docs/sumo.md "Importing a SUMO network").
#include "rampart/sumo/sumo_import.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/sumo/run_diagram.h"
#include "rampart/sumo/sumo.h"
#include "sumo_corridor.h"
#include "sumo_import_run.h"
#include "sumo_xml.h"

namespace rampart::model {
namespace {

namespace fs = std::filesystem;

using sumo_corridor::BuildCorridor;
using sumo_corridor::Cell;
using sumo_corridor::Corridor;
using sumo_corridor::Detector;
using sumo_corridor::Edge;
using sumo_corridor::EdgeInterval;
using sumo_corridor::Get;
using sumo_corridor::kNaN;
using sumo_corridor::Net;
using sumo_corridor::OnGrid;
using sumo_corridor::Piece;
using sumo_corridor::Ramp;
using sumo_corridor::ReadEdgeData;
using sumo_corridor::ReadNet;
using sumo_corridor::Reading;
using sumo_corridor::SumoImportRun;

}  // namespace

bool SumoImportOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (net_path.empty()) return fail("--net: a SUMO network is required");
  for (auto [v, name] : {std::pair{target_cell_length_m, "--cell-length"}, {time_step_s, "--time-step"},
                         {effective_vehicle_length_m, "--effective-vehicle-length"},
                         {split_period_s, "--split-period"}, {calibration_period_s, "--calibration-period"},
                         {jam_density_veh_per_m, "--jam-density"}})
    if (!(v > 0.0) || !std::isfinite(v)) return fail(fmt::format("{}: expected a positive number, got {}", name, v));
  // Unset, or a positive finite override: a given 0, negative, NaN or infinity is refused,
  // never read as "unset" (which would calibrate silently instead).
  for (auto [v, name, unit] : {std::tuple{free_flow_speed_m_per_s, "--free-flow-speed", "m/s"},
                               {capacity_veh_per_s_per_lane, "--capacity", "veh/s per lane"},
                               {congestion_wave_speed_m_per_s, "--congestion-wave-speed", "m/s"}})
    if (v && (!(*v > 0.0) || !std::isfinite(*v)))
      return fail(fmt::format("{}: expected a positive finite number in {} (or leave it out to calibrate), got {}",
                              name, unit, *v));
  if (std::string loop_error; !LoopOptionsValid(effective_vehicle_length_m, jam_spacing_m, &loop_error))
    return fail(loop_error);
  if (!(noise_variance >= 0.0)) return fail(fmt::format("--noise-variance: expected >= 0, got {}", noise_variance));
  if (!OnGrid(split_period_s, time_step_s) || !OnGrid(calibration_period_s, time_step_s))
    return fail(fmt::format("--split-period and --calibration-period: expected multiples of T = {} s", time_step_s));
  return true;
}

std::string SumoImportSummary::BriefReport() const {
  std::string s = fmt::format("{} sections, {} on-ramps, {} off-ramps, {} sensors; {} steps", num_sections,
                              num_on_ramps, num_off_ramps, num_sensors, steps);
  if (has_truth)
    s += fmt::format("; vehicles in the cells: SUMO {:.1f}, imported model {:.1f} on average ({:.2f} % apart)",
                     sumo_vehicles_mean, model_vehicles_mean, 100.0 * vehicle_count_relative_error);
  return s;
}

void SumoImportRun::ReadEdgeDataPeriods() {
  // --- Edge data.
  if (!o.edgedata_path.empty()) {
    ed = ReadEdgeData(o.edgedata_path, T);
    const double P = ed.front().end - ed.front().begin;
    Pk = static_cast<int>(std::lround(P / T));
    K = static_cast<int>(ed.size()) * Pk;
    summary.data_period_s = P;
    summary.has_truth = true;
    if (ed.front().begin != 0.0)
      summary.warnings.push_back(fmt::format("the edge data begins at {} s: step 0 is that time", ed.front().begin));
  }
}

void SumoImportRun::GuessFreeFlowSpeed() {
  // Free-flow speed: from the edge data when there is some (the speed drivers keep in
  // light traffic, below a quarter of the guessed critical density), else the speed limit.
  vf_guess = c.free_flow_speed;
  vf_source = "the mainline's largest speed limit";
  if (!ed.empty() && !o.free_flow_speed_m_per_s) {
    const double light = 0.25 * SumoImportOptions::kGuessedCapacity / c.free_flow_speed;
    double seconds = 0.0, metres = 0.0;
    for (const EdgeInterval& iv : ed)
      for (const std::string& id : c.mainline) {
        const Edge& e = net.edges.at(id);
        const double ss = Get(iv, id, "sampledSeconds"), v = Get(iv, id, "speed");
        const double per_lane = ss / (iv.end - iv.begin) / (e.length * e.lanes);
        if (ss > 0 && v > 0 && per_lane < light) {
          seconds += ss;
          metres += ss * v;
        }
      }
    if (seconds > 0) {
      vf_guess = metres / seconds;
      vf_source = fmt::format("the mean speed on the mainline in light traffic (edge data, {:.0f} vehicle-seconds)", seconds);
    }
  }
}

void SumoImportRun::CalibrateDiagram() {
  // Per-lane Edie samples of the mainline cells over --calibration-period windows (the
  // windows of fd_samples.csv), from the edge data's pieces of each cell.
  if (ed.empty() || !o.calibrate_diagram) return;
  const double P = Pk * T;
  const int per = std::max(1, static_cast<int>(std::lround(o.calibration_period_s / P)));
  const int windows = static_cast<int>(ed.size()) / per;
  if (windows < 1) return;
  // Rows: the N cells, then the ramps (they count for v_f only), each weighted by its
  // vehicles per unit density (length x lanes).
  std::vector<std::pair<std::vector<Piece>, double>> rows;  // pieces, length x lanes
  for (const Cell& cell : c.cells) rows.push_back({cell.pieces, cell.length * cell.lanes});
  for (const std::vector<Ramp>* ramps : {&c.on, &c.off})
    for (const Ramp& r : *ramps) {
      std::vector<Piece> pieces;
      for (const std::string& e : r.edges) pieces.push_back({e, 1.0});
      rows.push_back({pieces, r.length});
    }
  const int R = static_cast<int>(rows.size());
  Eigen::MatrixXd rho = Eigen::MatrixXd::Zero(R, windows), q = Eigen::MatrixXd::Zero(R, windows);
  Eigen::VectorXd weights(R);
  for (int i = 0; i < R; ++i) weights[i] = rows[i].second;
  for (int w = 0; w < windows; ++w)
    for (int b = 0; b < per; ++b) {
      const EdgeInterval& iv = ed[w * per + b];
      for (int i = 0; i < R; ++i)
        for (const Piece& pc : rows[i].first) {
          const double ss = pc.fraction * Get(iv, pc.edge, "sampledSeconds") / (per * P * weights[i]);
          rho(i, w) += ss;
          q(i, w) += ss * Get(iv, pc.edge, "speed");
        }
    }
  calibration = RunDiagramCalibration::Calibrate(rho, q, CalibrationOptions(), weights, N);
  sample_density = rho;
  sample_flow = q;
  if (!calibration.is_success())
    summary.warnings.push_back("the diagram could not be calibrated from the edge data (" + calibration.message +
                               "): guessed");
}

void SumoImportRun::BuildNetwork() {
  // The network of the scenario.
  nw.num_sections = N;
  nw.time_step = T;
  for (const Cell& cell : c.cells) {
    nw.cell_lengths.push_back(cell.length);
    nw.lanes.push_back(cell.lanes);
  }
  nw.cell_length = nw.cell_lengths.front();
  for (const Ramp& r : c.on) {
    nw.on_ramp_sections.push_back(r.section);
    nw.on_ramp_lengths.push_back(r.length);
  }
  for (const Ramp& r : c.off) {
    nw.off_ramp_sections.push_back(r.section);
    nw.off_ramp_lengths.push_back(r.length);
  }
  nw.upstream_queue = true;
  // The diagram: calibrated from the run (CalibrateDiagram) or guessed, each value
  // overridden by its option when that is given.
  const bool cal = calibration.is_success();
  summary.diagram_source = cal ? "calibrated" : "guessed";
  double vf = cal ? calibration.diagram.free_flow_speed : vf_guess;
  std::string vf_from = cal ? calibration.free_flow_source : vf_source;
  double capacity = cal ? calibration.diagram.Capacity() : SumoImportOptions::kGuessedCapacity;
  std::string cap_from = cal ? calibration.capacity_source : "a guess for SUMO's default car";
  if (o.free_flow_speed_m_per_s) std::tie(vf, vf_from) = std::pair{*o.free_flow_speed_m_per_s, "--free-flow-speed"};
  if (o.capacity_veh_per_s_per_lane) std::tie(capacity, cap_from) = std::pair{*o.capacity_veh_per_s_per_lane, "--capacity"};
  nw.fd.free_flow_speed = vf;
  nw.fd.jam_density = o.jam_density_veh_per_m;
  nw.fd.critical_density = capacity / vf;
  if (!(nw.fd.critical_density < nw.fd.jam_density))
    throw InputError("--capacity", "", fmt::format("a capacity below v_f rho_m = {:.3g} veh/s per lane", vf * nw.fd.jam_density),
                     fmt::format("{}", capacity));
  double wc = capacity / (nw.fd.jam_density - nw.fd.critical_density);
  std::string wc_from = "a continuous triangle through the capacity and rho_m";
  if (cal && !o.capacity_veh_per_s_per_lane && !o.free_flow_speed_m_per_s)
    std::tie(wc, wc_from) = std::pair{calibration.diagram.congestion_wave_speed, calibration.wave_source};
  if (o.congestion_wave_speed_m_per_s)
    std::tie(wc, wc_from) = std::pair{*o.congestion_wave_speed_m_per_s, "--congestion-wave-speed"};
  nw.fd.congestion_wave_speed = wc;
  AssignCellCapacities(cal && o.calibrate_cell_capacities && !o.capacity_veh_per_s_per_lane);
  summary.guessed.push_back(fmt::format(
      "fundamental diagram per lane ({}): v_f = {:.2f} m/s ({}), capacity {:.3f} veh/s ({}), rho_m = {:.4f} veh/m ({}), "
      "so rho_c = {:.4f} veh/m; w_c = {:.2f} m/s ({})",
      cal ? "calibrated from the run's edge data" : "guessed", vf, vf_from, capacity, cap_from, nw.fd.jam_density,
      o.jam_density_veh_per_m == 1.0 / 7.5 ? "SUMO's default car and gap" : "--jam-density", nw.fd.critical_density,
      wc, wc_from));
  try {
    nw.Validate(o.net_path + " (imported network)");
  } catch (const InputError& e) {
    throw InputError(e.file(), e.field(),
                     e.detail() + fmt::format(" (cells are cut near --cell-length {} m; raise it or lower "
                                              "--time-step)", o.target_cell_length_m));
  }
  n = nw.NumStates();

  // Which cell each edge (piece) belongs to, for truth and counts.
  state_pieces.resize(n);
  for (int i = 0; i < N; ++i) state_pieces[i] = c.cells[i].pieces;
  for (int j = 0; j < NI; ++j)
    for (const std::string& e : c.on[j].edges) state_pieces[N + j].push_back({e, 1.0});
  for (int l = 0; l < NO; ++l)
    for (const std::string& e : c.off[l].edges) state_pieces[N + NI + l].push_back({e, 1.0});

  t0 = ed.empty() ? 0.0 : ed.front().begin;
}

void SumoImportRun::AssignCellCapacities(bool calibrate) {
  // C_i (docs/sumo.md, "Capacity per cell"): lanes x the median of cell i's own discharge
  // samples where it has enough of them, at most the lane-scaled lanes v_f rho_c (the
  // diagram's top: Network::Validate); the lane-scaled capacity elsewhere. Never chosen by
  // the vehicle count.
  cell_capacity_records.assign(N, {"lane-scaled", 0});
  std::vector<double> capacities(N);
  bool any = false;
  int calibrated = 0, cut = 0, below = 0;
  for (int i = 0; i < N; ++i) {
    const double lane_scaled = nw.SectionCapacity(i);  // capacities still empty here
    capacities[i] = lane_scaled;
    if (!calibrate || i >= static_cast<int>(calibration.cell_capacities.size())) continue;
    const RunDiagramCalibration::CellCapacity& cc = calibration.cell_capacities[i];
    CellCapacityRecord& r = cell_capacity_records[i];
    r.discharge_samples = cc.num_discharge;
    if (!cc.calibrated) continue;
    ++calibrated;
    const double own = nw.Lanes(i) * cc.capacity_veh_per_s_per_lane;
    r.source = "calibrated";
    if (own >= lane_scaled) {
      r.source = own > lane_scaled ? "calibrated, cut to lanes v_f rho_c" : "calibrated";
      cut += own > lane_scaled;
      continue;
    }
    capacities[i] = own;
    any = true;
    ++below;
  }
  if (any) nw.capacities = capacities;
  if (!calibrate) return;
  summary.guessed.push_back(fmt::format(
      "capacity per cell: {} of {} cells from their own discharge samples (at least {} windows with the cell free "
      "below a congested one){}, {} below lanes x the capacity per lane; the other {} lane-scaled",
      calibrated, N, CalibrationOptions().min_samples, cut ? fmt::format(", {} cut to lanes v_f rho_c", cut) : "",
      below, N - calibrated));
}

RunDiagramCalibration::Options SumoImportRun::CalibrationOptions() const {
  RunDiagramCalibration::Options co;
  co.jam_density_veh_per_m = o.jam_density_veh_per_m;
  return co;
}

void SumoImportRun::CalibrateMergeShares() {
  // xi per on-ramp from the windows in which the ramp held a queue (RunDiagramCalibration::
  // CalibrateMergeShares); the default w_c / 2 where it never queued or without calibration.
  xi = Eigen::VectorXd::Constant(NI, DefaultXi(nw));
  if (!calibration.is_success() || NI == 0) return;
  std::vector<RunDiagramCalibration::MergeRows> rows;
  for (int j = 0; j < NI; ++j) {
    const int i = c.on[j].section;
    rows.push_back({N + j, i, static_cast<double>(nw.Lanes(i)), nw.capacities.empty() ? 0.0 : nw.capacities[i]});
  }
  merge_shares =
      RunDiagramCalibration::CalibrateMergeShares(sample_density, sample_flow, nw.fd, rows, CalibrationOptions());
  for (int j = 0; j < NI; ++j) {
    const RunDiagramCalibration::MergeShare& m = merge_shares[j];
    if (m.calibrated) xi[j] = m.xi_m_per_s;
    summary.guessed.push_back(fmt::format("merge share of {}: xi = {:.3f} m/s ({})", nw.StateName(N + j), xi[j],
                                          m.calibrated ? m.source : m.source + ": the default w_c / 2"));
  }
}

void SumoImportRun::ReadDetectorDefinitions() {
  // --- Detectors.
  if (o.detectors_path.empty()) return;
  const std::string& dp = o.detectors_path;
  for (const sumo_xml::Tag& t : sumo_xml::Scan(sumo_xml::ReadFile(dp), dp)) {
    if (t.name != "inductionLoop" && t.name != "e1Detector" && t.name != "laneAreaDetector" && t.name != "e2Detector")
      continue;
    Detector d;
    d.kind = (t.name == "inductionLoop" || t.name == "e1Detector") ? "E1" : "E2";
    d.id = sumo_xml::Text(t, "id", dp);
    d.lane = sumo_xml::Text(t, "lane", dp);
    d.line = t.line;
    d.pos = sumo_xml::Number(t, "pos", dp);
    const size_t us = d.lane.rfind('_');
    d.edge = us == std::string::npos ? d.lane : d.lane.substr(0, us);
    d.lane_index = us == std::string::npos ? 0 : std::atoi(d.lane.c_str() + us + 1);
    if (d.kind == "E2") {
      d.length = t.attrs.count("length") ? sumo_xml::Number(t, "length", dp)
                 : t.attrs.count("endPos") ? sumo_xml::Number(t, "endPos", dp) - d.pos
                                           : 0.0;
      if (!(d.length > 0.0))
        throw InputError(dp, fmt::format("line {}, <{} id=\"{}\">", t.line, t.name, d.id),
                         "a positive 'length' (or endPos > pos)", fmt::format("{}", d.length));
    }
    if (t.attrs.count("file")) d.output = (fs::path(dp).parent_path() / t.attrs.at("file")).string();
    dets.push_back(d);
  }
  if (dets.empty())
    throw InputError(dp, "<additional>", "inductionLoop or laneAreaDetector definitions", "none");
}

void SumoImportRun::MapDetectorsToStates() {
  if (o.detectors_path.empty()) return;
  const std::string& dp = o.detectors_path;
  // Map each detector to a state by edge and position.
  int on_network = 0;
  for (Detector& d : dets) {
    const auto e = net.edges.find(d.edge);
    if (e == net.edges.end()) continue;
    ++on_network;
    double pos = d.pos < 0 ? e->second.length + d.pos : d.pos;
    if (d.kind == "E2") pos += 0.5 * d.length;  // the middle of the area
    const auto k = std::find(c.mainline.begin(), c.mainline.end(), d.edge);
    if (k != c.mainline.end()) {
      const double x = c.offset[k - c.mainline.begin()] + std::clamp(pos, 0.0, e->second.length);
      int i = 0;
      while (i + 1 < N && c.cells[i + 1].start <= x) ++i;
      d.state = i;
      continue;
    }
    for (int j = 0; j < NI && d.state < 0; ++j)
      if (std::count(c.on[j].edges.begin(), c.on[j].edges.end(), d.edge)) d.state = N + j;
    for (int l = 0; l < NO && d.state < 0; ++l)
      if (std::count(c.off[l].edges.begin(), c.off[l].edges.end(), d.edge)) d.state = N + NI + l;
    if (d.state < 0)
      summary.warnings.push_back(fmt::format("detector '{}' is on edge '{}', neither mainline nor ramp: ignored",
                                             d.id, d.edge));
  }
  if (on_network == 0)
    throw InputError(dp, fmt::format("line {}, <{}>", dets.front().line, dets.front().id),
                     "detectors on lanes of " + o.net_path,
                     fmt::format("all {} detectors on lanes that are not in the network (first: '{}')", dets.size(),
                                 dets.front().lane));
  // Overlapping stations: two detectors on one lane of one cell.
  std::map<std::pair<int, std::string>, std::string> lane_owner;
  for (const Detector& d : dets) {
    if (d.state < 0) continue;
    const auto key = std::make_pair(d.state, d.kind + ":" + std::to_string(d.lane_index));
    const auto [it, fresh] = lane_owner.emplace(key, d.id);
    if (!fresh)
      throw InputError(dp, fmt::format("line {}, <{}>", d.line, d.id),
                       fmt::format("one detector per lane and cell ({} measures lane {} of {} already)", it->second,
                                   d.lane_index, nw.StateName(d.state)),
                       "overlapping stations");
  }
}

void SumoImportRun::ReadDetectorOutputs() {
  // Detector outputs, per detector: readings with their own period on the step grid.
  if (!dets.empty()) {
    std::map<std::string, const Detector*> by_id;
    std::set<std::string> files;
    for (const Detector& d : dets) {
      by_id[d.id] = &d;
      if (d.state >= 0 && o.detector_output_paths.empty()) {
        if (d.output.empty())
          throw InputError(o.detectors_path, fmt::format("line {}, <{}>", d.line, d.id),
                           "a 'file' attribute (or --detector-output)", "none");
        files.insert(d.output);
      }
    }
    for (const std::string& f : o.detector_output_paths) files.insert(f);
    for (const std::string& f : files) {
      for (const sumo_xml::Tag& t : sumo_xml::Scan(sumo_xml::ReadFile(f), f)) {
        if (t.name != "interval" || !t.attrs.count("id")) continue;
        const auto d = by_id.find(t.attrs.at("id"));
        if (d == by_id.end() || d->second->state < 0) continue;
        Reading r;
        r.begin = sumo_xml::Number(t, "begin", f) - t0;
        r.end = sumo_xml::Number(t, "end", f) - t0;
        if (!OnGrid(r.begin, T) || !OnGrid(r.end - r.begin, T) || r.end <= r.begin)
          throw InputError(f, fmt::format("line {}, <interval id=\"{}\">", t.line, d->first),
                           fmt::format("a period that is a multiple of T = {} s, on the step grid", T),
                           fmt::format("begin {} end {}", r.begin + t0, r.end + t0));
        if (d->second->kind == "E1") {
          const double occ = sumo_xml::Number(t, "occupancy", f);
          r.value = LoopDensity(occ, o.effective_vehicle_length_m, o.jam_spacing_m);
        } else {
          const double vn = t.attrs.count("meanVehicleNumber") ? sumo_xml::Number(t, "meanVehicleNumber", f)
                                                               : sumo_xml::Number(t, "meanOccupancy", f) *
                                                                     d->second->length / (100.0 * o.effective_vehicle_length_m);
          r.value = vn / d->second->length;
        }
        readings[d->first].push_back(r);
      }
    }
  }
}

void SumoImportRun::CountSteps() {
  if (K == 0)
    for (const auto& [id, rs] : readings)
      for (const Reading& r : rs) K = std::max(K, static_cast<int>(std::lround(r.end / T)));
  if (K == 0 && o.edgedata_path.empty() && o.detectors_path.empty()) {
    K = 2;  // the network alone: a scenario of one step, for design and certify
    summary.guessed.push_back("no edge data or detectors: the scenario has 1 step and no measured inputs");
  }
  if (K < 2)
    throw InputError(o.edgedata_path.empty() ? o.detectors_path.empty() ? o.net_path : o.detectors_path
                                             : o.edgedata_path,
                     "<interval>", "data over at least 2 steps (edge data or detector output)",
                     fmt::format("{} steps", K));
  summary.steps = K;
}

void SumoImportRun::BuildSensorReadings() {
  // --- Sensors: one per measured state; value at step k from each lane's latest reading
  // complete by time k T (causal), held until the next one, dropped when older than two
  // of its periods; the cell's density is lanes x the mean over its fresh lanes.
  std::vector<int> measured;
  for (const Detector& d : dets)
    if (d.state >= 0 && readings.count(d.id)) measured.push_back(d.state);
  std::sort(measured.begin(), measured.end());
  measured.erase(std::unique(measured.begin(), measured.end()), measured.end());
  for (int j : measured) {
    if (j < N) layout.sections.push_back(j);
    else if (j < N + NI) layout.on_ramps.push_back(j - N);
    else layout.off_ramps.push_back(j - N - NI);
  }
  p = static_cast<int>(measured.size());
  summary.num_sensors = p;
  y = Eigen::MatrixXd::Constant(p, K, kNaN);
  for (int s = 0; s < p; ++s) {
    const int j = measured[s];
    const double lanes = j < N ? nw.Lanes(j) : 1.0;
    std::vector<const std::vector<Reading>*> lane_series;
    for (const Detector& d : dets)
      if (d.state == j && readings.count(d.id)) {
        std::vector<Reading>& rs = readings[d.id];
        std::sort(rs.begin(), rs.end(), [](const Reading& a, const Reading& b) { return a.end < b.end; });
        lane_series.push_back(&rs);
      }
    for (int k = 0; k < K; ++k) {
      double sum = 0.0;
      int fresh = 0;
      for (const auto* rs : lane_series) {
        // Latest reading with end <= k T.
        auto it = std::upper_bound(rs->begin(), rs->end(), k * T + 1e-9,
                                   [](double t, const Reading& r) { return t < r.end; });
        if (it == rs->begin()) continue;
        const Reading& r = *std::prev(it);
        if (k * T - r.end >= 2.0 * (r.end - r.begin) - 1e-9 || !std::isfinite(r.value)) continue;
        sum += r.value;
        ++fresh;
      }
      if (fresh > 0) y(s, k) = lanes * sum / fresh;
      else ++missing;
    }
  }
  if (missing > 0)
    summary.warnings.push_back(fmt::format(
        "{} (sensor, step) readings have no fresh detector value (before the first interval ends, or a gap): "
        "written as nan",
        missing));
}

void SumoImportRun::CountEdgeData() {
  // --- Truth and counted inputs from the edge data.
  truth = Eigen::MatrixXd::Zero(n, K);
  distance = Eigen::MatrixXd::Zero(n, K);
  profile.u = Eigen::MatrixXd::Zero(nw.NumInputs(), K);
  profile.beta = Eigen::MatrixXd::Zero(NO, K);
  profile.xi = xi.replicate(1, K);
  profile.u.row(1).setConstant(nw.fd.free_flow_speed * nw.CriticalDensity(N - 1));
  for (int l = 0; l < NO; ++l) profile.u.row(2 + NI + l).setConstant(nw.fd.Capacity());
  summary.guessed.push_back("f_out = the capacity of the last cell and fcheck = the off-ramps' capacity (free exits)");
  split_default = Eigen::VectorXd::Constant(NO, 0.1);
  if (!ed.empty()) {
    const double P = Pk * T;
    Eigen::MatrixXd off_in = Eigen::MatrixXd::Zero(NO, ed.size()), sec_out = Eigen::MatrixXd::Zero(NO, ed.size());
    double inner_departures = 0.0;
    for (size_t q = 0; q < ed.size(); ++q) {
      const EdgeInterval& iv = ed[q];
      for (int j = 0; j < n; ++j)
        for (const Piece& pc : state_pieces[j]) {
          truth.block(j, q * Pk, 1, Pk).array() += pc.fraction * Get(iv, pc.edge, "sampledSeconds") / P / nw.Length(j);
          distance.block(j, q * Pk, 1, Pk).array() +=
              pc.fraction * Get(iv, pc.edge, "sampledSeconds") * Get(iv, pc.edge, "speed") / Pk;
        }
      // f_in: vehicles inserted on (or entering) the first mainline edge; departures on
      // later mainline edges are added to it (they enter the cells somewhere).
      double fin = Get(iv, c.mainline.front(), "departed") + Get(iv, c.mainline.front(), "entered");
      for (size_t k = 1; k < c.mainline.size(); ++k) {
        const double dep = Get(iv, c.mainline[k], "departed");
        fin += dep;
        inner_departures += dep;
      }
      profile.u.row(0).segment(q * Pk, Pk).setConstant(fin / P);
      for (int j = 0; j < NI; ++j) {
        double in = Get(iv, c.on[j].edges.front(), "entered");
        for (const std::string& e : c.on[j].edges) in += Get(iv, e, "departed");
        profile.u.row(2 + j).segment(q * Pk, Pk).setConstant(in / P);
      }
      for (int l = 0; l < NO; ++l) {
        off_in(l, q) = Get(iv, c.off[l].edges.front(), "entered");
        sec_out(l, q) = Get(iv, c.mainline[c.off[l].cut - 1], "left");
      }
    }
    if (inner_departures > 0)
      summary.guessed.push_back(fmt::format(
          "{:.0f} vehicles departed on mainline edges after the first: counted in f_in (the model has one mainline entry)",
          inner_departures));
    // Split ratios over split periods (a whole number of data periods, at least one).
    const int per = std::max(1, static_cast<int>(std::lround(o.split_period_s / P)));
    for (int l = 0; l < NO; ++l) {
      const double total_out = sec_out.row(l).sum();
      split_default[l] = total_out > 0 ? std::min(1.0, off_in.row(l).sum() / total_out) : 0.1;
      for (size_t q0 = 0; q0 < ed.size(); q0 += per) {
        const int len = std::min<int>(per, static_cast<int>(ed.size() - q0));
        const double out = sec_out.row(l).segment(q0, len).sum(), off = off_in.row(l).segment(q0, len).sum();
        profile.beta.row(l).segment(q0 * Pk, len * Pk).setConstant(out > 0 ? std::min(1.0, off / out) : split_default[l]);
      }
    }
    if (per * P != o.split_period_s)
      summary.guessed.push_back(fmt::format("split period {} s rounded to {} data periods ({} s)", o.split_period_s, per,
                                            per * P));
  } else {
    profile.beta.colwise() = split_default;
    summary.guessed.push_back("no edge data: split ratios 0.1, no counted inputs (give --edgedata or --routes)");
  }
}

void SumoImportRun::ReadRouteDemands() {
  // --- Demands from routes (optional): rates per origin over the data period, replacing
  // the counted f_in and fhat; the upstream queue holds what the first cell cannot take.
  if (o.routes_path.empty()) return;
  {
    const std::string& rp = o.routes_path;
    std::map<std::string, std::string> route_first;  // named route -> first edge
    Eigen::MatrixXd demand = Eigen::MatrixXd::Zero(1 + NI, K);
    int unplaced = 0;
    auto origin_of = [&](const std::string& edge) -> int {
      if (std::find(c.mainline.begin(), c.mainline.end(), edge) != c.mainline.end()) return 0;
      for (int j = 0; j < NI; ++j)
        if (std::count(c.on[j].edges.begin(), c.on[j].edges.end(), edge)) return 1 + j;
      return -1;
    };
    std::string pending_first;  // a <vehicle>/<flow> waiting for its nested <route>
    const sumo_xml::Tag* pending = nullptr;
    const std::vector<sumo_xml::Tag> tags = sumo_xml::Scan(sumo_xml::ReadFile(rp), rp);
    auto add = [&](const sumo_xml::Tag& t, const std::string& first) {
      const int org = origin_of(first);
      if (org < 0) {
        ++unplaced;
        return;
      }
      auto num = [&](const char* a, double fb) { return t.attrs.count(a) ? sumo_xml::Number(t, a, rp) : fb; };
      if (t.name == "flow") {
        const double b = num("begin", 0.0) - t0, e = num("end", K * T + t0) - t0;
        double rate = 0.0;
        if (t.attrs.count("vehsPerHour")) rate = num("vehsPerHour", 0) / 3600.0;
        else if (t.attrs.count("probability")) rate = num("probability", 0) / 1.0;
        else if (t.attrs.count("number")) rate = num("number", 0) / std::max(e - b, T);
        else if (t.attrs.count("period")) {
          const std::string& s = t.attrs.at("period");
          rate = s.rfind("exp(", 0) == 0 ? std::atof(s.c_str() + 4) : 1.0 / sumo_xml::Number(t, "period", rp);
        } else
          throw InputError(rp, fmt::format("line {}, <flow>", t.line), "vehsPerHour, period, probability or number",
                           "none");
        for (int k = std::max(0, static_cast<int>(std::ceil(b / T - 1e-9))); k < K && k * T < e; ++k)
          demand(org, k) += rate;
      } else {
        const int k = static_cast<int>(std::floor((num("depart", 0.0) - t0) / T));
        if (k >= 0 && k < K) demand(org, k) += 1.0 / T;
      }
    };
    for (const sumo_xml::Tag& t : tags) {
      if (t.name == "route" && t.attrs.count("id") && !pending) {
        const std::string edges = sumo_xml::Text(t, "edges", rp);
        route_first[t.attrs.at("id")] = edges.substr(0, edges.find(' '));
        continue;
      }
      if (t.name == "vehicle" || t.name == "flow" || t.name == "trip") {
        std::string first;
        if (t.attrs.count("from")) first = t.attrs.at("from");
        else if (t.attrs.count("route") && route_first.count(t.attrs.at("route"))) first = route_first.at(t.attrs.at("route"));
        if (!first.empty() || t.self_closing) {
          if (first.empty())
            throw InputError(rp, fmt::format("line {}, <{}>", t.line, t.name), "'from', a known 'route' or a nested <route>",
                             "none");
          add(t, first);
        } else {
          pending = &t;
        }
        continue;
      }
      if (t.name == "route" && pending) {
        const std::string edges = sumo_xml::Text(t, "edges", rp);
        add(*pending, edges.substr(0, edges.find(' ')));
        pending = nullptr;
      }
      if ((t.name == "/vehicle" || t.name == "/flow") && pending) {
        throw InputError(rp, fmt::format("line {}, <{}>", pending->line, pending->name), "a route", "none");
      }
    }
    // Averaged over the data period (or kept per step without edge data).
    const int avg = Pk > 0 ? Pk : 1;
    for (int r = 0; r <= NI; ++r)
      for (int k0 = 0; k0 < K; k0 += avg) {
        const int len = std::min(avg, K - k0);
        const double mean = demand.row(r).segment(k0, len).mean();
        profile.u.row(r == 0 ? 0 : 1 + r).segment(k0, len).setConstant(mean);
      }
    if (unplaced > 0)
      summary.warnings.push_back(fmt::format("{} routes/flows start on edges that are neither mainline nor on-ramp: ignored",
                                             unplaced));
    summary.guessed.push_back("boundary demands from the routes file, averaged over the data period; excess waits in the "
                              "upstream queue");
  }
}

void SumoImportRun::CompareModelWithSumo() {
  // --- The imported model on these inputs vs SUMO's vehicles in the cells. SUMO's first interval
  // mean is its state at the interval's middle, so the model starts there, at step k0 = floor(Pk / 2)
  // (0 with 1-step data); steps k >= k0 are compared, the model's columns are nan before (docs/sumo.md).
  if (summary.has_truth) {
    const int k0 = std::min(Pk / 2, K - 2), compared = K - k0;
    const ActmModel model(nw);
    InputProfile run = profile;
    run.u = profile.u.middleCols(k0, compared - 1);
    run.beta = profile.beta.middleCols(k0, compared - 1);
    run.xi = profile.xi.middleCols(k0, compared - 1);
    const Simulation sim = Simulate(model, run, truth.col(k0), nullptr);
    double sumo = 0.0, model_v = 0.0, diff = 0.0;
    summary.vehicle_count_first_step = k0;
    summary.sumo_state_vehicles_mean.assign(n, 0.0);
    summary.model_state_vehicles_mean.assign(n, 0.0);
    for (int j = 0; j < n; ++j) {
      summary.sumo_state_vehicles_mean[j] = nw.Length(j) * truth.row(j).tail(compared).mean();
      summary.model_state_vehicles_mean[j] = nw.Length(j) * sim.states.row(j).mean();
    }
    if (sim.queues.size() > 0) summary.model_queue_mean = sim.queues.colwise().sum().mean();
    count_series = Eigen::MatrixXd::Constant(3, K, kNaN);
    for (int k = 0; k < K; ++k) {
      const double a = count_series(0, k) = nw.Vehicles(truth.col(k));
      if (k < k0) continue;
      const double b = count_series(1, k) = nw.Vehicles(sim.states.col(k - k0));
      count_series(2, k) = sim.queues.size() > 0 ? sim.queues.col(k - k0).sum() : 0.0;
      sumo += a;
      model_v += b;
      diff += std::fabs(a - b);
    }
    summary.sumo_vehicles_mean = sumo / compared;
    summary.model_vehicles_mean = model_v / compared;
    summary.vehicle_count_relative_error = sumo > 0 ? diff / sumo : 0.0;
  }
}

SumoImportSummary ImportSumo(const SumoImportOptions& o, const fs::path& out_dir) {
  std::string error;
  if (!o.IsValid(&error)) throw InputError("import options", "", error);
  SumoImportRun run(o, out_dir);
  run.summary.mainline = run.c.mainline;
  run.ReadEdgeDataPeriods();
  run.GuessFreeFlowSpeed();
  run.CalibrateDiagram();
  run.BuildNetwork();
  run.CalibrateMergeShares();
  run.ReadDetectorDefinitions();
  run.MapDetectorsToStates();
  run.ReadDetectorOutputs();
  run.CountSteps();
  run.BuildSensorReadings();
  run.CountEdgeData();
  run.ReadRouteDemands();
  run.CompareModelWithSumo();
  run.WriteDataFiles();
  run.WriteScenarioFile();
  run.WriteImportReport();
  return run.summary;
}

}  // namespace rampart::model
