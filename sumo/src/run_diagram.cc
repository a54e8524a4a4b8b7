// The imported corridor's diagram from its own edge data (include/rampart/sumo/run_diagram.h).
#include "rampart/sumo/run_diagram.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "rampart/io/csv.h"
#include "rampart/model/input_error.h"
#include "rampart/model/limits.h"

namespace rampart::model {
namespace {

// The median of a non-empty vector (the mean of the two middle values when even).
double MedianOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The 0.9 quantile of a non-empty vector (the top speed u_top of docs/sumo.md).
double TopQuantileOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(0.9 * v.size()))];
}

// C_i per cell: the median of the cell's own discharge samples, so that a merge or a lane
// drop gets the capacity SUMO let through there (at least min_samples of them), and every
// other cell none (the lane-scaled C).
std::vector<RunDiagramCalibration::CellCapacity> CellCapacitiesOf(const std::vector<std::vector<double>>& discharge,
                                                                  int min_samples) {
  std::vector<RunDiagramCalibration::CellCapacity> out(discharge.size());
  for (size_t i = 0; i < discharge.size(); ++i) {
    out[i].num_discharge = static_cast<int>(discharge[i].size());
    if (out[i].num_discharge < min_samples) continue;
    out[i].calibrated = true;
    out[i].capacity_veh_per_s_per_lane = MedianOf(discharge[i]);
  }
  return out;
}

}  // namespace

std::string ToString(RunDiagramCalibration::Status status) {
  switch (status) {
    case RunDiagramCalibration::Status::kSuccess:
      return "Success";
    case RunDiagramCalibration::Status::kInsufficientData:
      return "InsufficientData";
  }
  return "Unknown";
}

bool RunDiagramCalibration::Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (!(congested_speed_fraction > 0.0 && congested_speed_fraction < 1.0))
    return fail(fmt::format("congested_speed_fraction: expected in (0, 1), got {}", congested_speed_fraction));
  if (!(jam_density_veh_per_m > 0.0) || !std::isfinite(jam_density_veh_per_m))
    return fail(fmt::format("jam_density_veh_per_m: expected > 0, got {}", jam_density_veh_per_m));
  if (!(min_wave_speed_m_per_s > 0.0 && min_wave_speed_m_per_s <= max_wave_speed_m_per_s) ||
      !std::isfinite(max_wave_speed_m_per_s))
    return fail(fmt::format("min_wave_speed_m_per_s, max_wave_speed_m_per_s: expected 0 < min <= max, got {} and {}",
                            min_wave_speed_m_per_s, max_wave_speed_m_per_s));
  if (min_samples < 1) return fail(fmt::format("min_samples: expected >= 1, got {}", min_samples));
  return true;
}

std::string RunDiagramCalibration::Summary::BriefReport() const {
  if (!is_success()) return message;
  return fmt::format(
      "v_f = {:.2f} m/s ({}), capacity {:.3f} veh/s per lane ({}), w_c = {:.2f} m/s ({}); {} samples: {} free, {} "
      "congested, {} discharging",
      diagram.free_flow_speed, free_flow_source, diagram.Capacity(), capacity_source, diagram.congestion_wave_speed,
      wave_source, num_samples, num_free, num_congested, num_discharge);
}

RunDiagramCalibration::Summary RunDiagramCalibration::Calibrate(const Eigen::Ref<const Eigen::MatrixXd>& density,
                                                                const Eigen::Ref<const Eigen::MatrixXd>& flow,
                                                                const Options& options,
                                                                const Eigen::VectorXd& row_weights, int mainline_rows) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("RunDiagramCalibration: " + error);
  if (density.rows() != flow.rows() || density.cols() != flow.cols())
    throw std::invalid_argument(fmt::format("RunDiagramCalibration: density is {} x {} but flow is {} x {}",
                                            density.rows(), density.cols(), flow.rows(), flow.cols()));
  const int rows = static_cast<int>(density.rows()), windows = static_cast<int>(density.cols());
  if (row_weights.size() != 0 && (row_weights.size() != rows || !(row_weights.array() > 0.0).all()))
    throw std::invalid_argument(fmt::format("RunDiagramCalibration: expected {} positive row weights, got {}", rows,
                                            row_weights.size()));
  if (mainline_rows > rows)
    throw std::invalid_argument(fmt::format("RunDiagramCalibration: {} mainline rows of {}", mainline_rows, rows));
  const int cells = mainline_rows < 0 ? rows : mainline_rows;
  auto weight = [&](int i) { return row_weights.size() ? row_weights[i] : 1.0; };
  Summary s;
  auto usable = [&](int i, int k) {
    return std::isfinite(density(i, k)) && density(i, k) > 0.0 && std::isfinite(flow(i, k)) && flow(i, k) >= 0.0;
  };
  std::vector<double> speeds;
  for (int i = 0; i < cells; ++i)
    for (int k = 0; k < windows; ++k)
      if (usable(i, k)) speeds.push_back(flow(i, k) / density(i, k));
  s.num_samples = static_cast<int>(speeds.size());
  if (s.num_samples == 0) {
    s.message = "no samples with a positive density";
    return s;
  }
  s.top_speed_m_per_s = TopQuantileOf(speeds);
  // 1 free, 2 congested, 0 unusable. A ramp (its speed limit is not the mainline's) is
  // congested below the fraction of its own top speed.
  Eigen::MatrixXi kind = Eigen::MatrixXi::Zero(rows, windows);
  for (int i = 0; i < rows; ++i) {
    double top = s.top_speed_m_per_s;
    if (i >= cells) {
      std::vector<double> u;
      for (int k = 0; k < windows; ++k)
        if (usable(i, k)) u.push_back(flow(i, k) / density(i, k));
      top = u.empty() ? 0.0 : TopQuantileOf(u);
    }
    for (int k = 0; k < windows; ++k)
      if (usable(i, k)) kind(i, k) = flow(i, k) / density(i, k) < options.congested_speed_fraction * top ? 2 : 1;
  }

  double sum_q = 0.0, sum_rho = 0.0, max_free_flow = 0.0;
  std::vector<double> discharge;
  std::vector<std::vector<double>> cell_discharge(cells);
  int ramp_free = 0;
  for (int i = 0; i < rows; ++i)
    for (int k = 0; k < windows; ++k) {
      if (kind(i, k) != 1) continue;
      sum_q += weight(i) * flow(i, k);
      sum_rho += weight(i) * density(i, k);
      if (i >= cells) {
        ++ramp_free;
        continue;
      }
      ++s.num_free;
      max_free_flow = std::max(max_free_flow, flow(i, k));
      if (i > 0 && kind(i - 1, k) == 2) {
        discharge.push_back(flow(i, k));
        cell_discharge[i].push_back(flow(i, k));
      }
    }
  s.cell_capacities = CellCapacitiesOf(cell_discharge, options.min_samples);
  for (int i = 0; i < cells; ++i)
    for (int k = 0; k < windows; ++k) s.num_congested += kind(i, k) == 2;
  s.num_discharge = static_cast<int>(discharge.size());
  if (s.num_free < options.min_samples || !(sum_q > 0.0)) {
    s.message = fmt::format("{} free-flow samples with traffic, fewer than the {} needed", s.num_free, options.min_samples);
    return s;
  }
  FundamentalDiagram& fd = s.diagram;
  fd.free_flow_speed = sum_q / sum_rho;
  s.free_flow_source = fmt::format("sum a q / sum a rho over {} free-flow samples{}", s.num_free + ramp_free,
                                   ramp_free ? fmt::format(", {} of them on ramps", ramp_free) : std::string());
  double capacity = max_free_flow;
  s.capacity_source = fmt::format("no queue discharge seen: the largest free flow of {} samples", s.num_free);
  if (s.num_discharge >= options.min_samples) {
    capacity = MedianOf(discharge);
    s.capacity_source = fmt::format("the median discharge flow below a queue, {} samples", s.num_discharge);
  }
  fd.jam_density = options.jam_density_veh_per_m;
  fd.critical_density = std::min(capacity / fd.free_flow_speed, 0.5 * fd.jam_density);
  if (fd.critical_density < capacity / fd.free_flow_speed)
    s.capacity_source += fmt::format(", cut to v_f rho_m / 2");
  std::vector<double> waves;
  for (int i = 0; i < cells; ++i)
    for (int k = 0; k < windows; ++k)
      if (kind(i, k) == 2 && density(i, k) > fd.critical_density && density(i, k) < fd.jam_density)
        waves.push_back(flow(i, k) / (fd.jam_density - density(i, k)));
  s.num_wave = static_cast<int>(waves.size());
  double w = fd.Capacity() / (fd.jam_density - fd.critical_density);
  s.wave_source = fmt::format("continuous triangle (only {} congested samples above rho_c)", s.num_wave);
  if (s.num_wave >= options.min_samples) {
    w = MedianOf(waves);
    s.wave_source = fmt::format("the median of q / (rho_m - rho) over {} congested samples", s.num_wave);
  }
  const double clamped = std::clamp(w, options.min_wave_speed_m_per_s, options.max_wave_speed_m_per_s);
  if (clamped != w) s.wave_source += fmt::format(", {:.2f} m/s clamped to [{}, {}]", w, options.min_wave_speed_m_per_s,
                                                 options.max_wave_speed_m_per_s);
  // A wave slower than the continuous triangle's would make the supply at rho_c,
  // w_c (rho_m - rho_c), smaller than the capacity: every queue would discharge below
  // the capacity just measured (measured on the weave: 18.5 % count error, 6.0 % without).
  const double continuous = fd.Capacity() / (fd.jam_density - fd.critical_density);
  fd.congestion_wave_speed = std::max(clamped, continuous);
  if (clamped < continuous)
    s.wave_source += fmt::format(", {:.2f} m/s raised to the continuous triangle's {:.2f} m/s (supply at rho_c = capacity)",
                                 clamped, continuous);
  s.status = Status::kSuccess;
  s.message = "calibrated from the run's samples";
  return s;
}

std::vector<RunDiagramCalibration::MergeShare> RunDiagramCalibration::CalibrateMergeShares(
    const Eigen::Ref<const Eigen::MatrixXd>& density, const Eigen::Ref<const Eigen::MatrixXd>& flow,
    const FundamentalDiagram& diagram, const std::vector<MergeRows>& ramps, const Options& options) {
  // r = xi a min(rho_m - rho, C / w_c) whenever the ramp is above rho_c (docs/model.md, eq. 8).
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("CalibrateMergeShares: " + error);
  if (density.rows() != flow.rows() || density.cols() != flow.cols())
    throw std::invalid_argument("CalibrateMergeShares: density and flow of different sizes");
  const double rho_m = diagram.jam_density, rho_c = diagram.critical_density, wc = diagram.congestion_wave_speed;
  std::vector<MergeShare> shares;
  for (const MergeRows& r : ramps) {
    if (r.ramp_row < 0 || r.ramp_row >= density.rows() || r.merge_row < 0 || r.merge_row >= density.rows() ||
        !(r.merge_lanes > 0.0))
      throw std::invalid_argument(fmt::format("CalibrateMergeShares: rows {} and {} of {}, {} lanes", r.ramp_row,
                                              r.merge_row, density.rows(), r.merge_lanes));
    std::vector<double> xi;
    for (int k = 0; k < density.cols(); ++k) {
      const double ramp = density(r.ramp_row, k), q = flow(r.ramp_row, k), rho = density(r.merge_row, k);
      if (!std::isfinite(ramp) || !std::isfinite(q) || !std::isfinite(rho) || !(ramp > rho_c)) continue;
      const double room = r.merge_capacity_veh_per_s > 0.0
                              ? std::min(r.merge_lanes * (rho_m - rho), r.merge_capacity_veh_per_s / wc)
                              : r.merge_lanes * std::min(rho_m - rho, diagram.Capacity() / wc);
      if (room > 0.0) xi.push_back(std::max(q, 0.0) / room);
    }
    MergeShare m;
    m.num_queued = static_cast<int>(xi.size());
    if (m.num_queued < options.min_samples) {
      m.source = fmt::format("the ramp held a queue (density above rho_c) in {} windows, fewer than the {} needed",
                             m.num_queued, options.min_samples);
    } else {
      const double median = MedianOf(xi);
      m.calibrated = true;
      m.xi_m_per_s = std::clamp(median, 0.0, wc);
      m.source = fmt::format("the median of q_ramp / (a min(rho_m - rho, C / w_c)) over {} windows with a queue on "
                             "the ramp{}",
                             m.num_queued, median > wc ? fmt::format(", {:.2f} m/s cut to w_c", median) : std::string());
    }
    shares.push_back(m);
  }
  return shares;
}

std::vector<RunDiagramCalibration::MergeShare> CalibrateMergeSharesCsv(const std::string& path,
                                                                       const Network& network,
                                                                       const RunDiagramCalibration::Options& options) {
  const io::CsvTable t = io::ReadCsvTable(path, "a ramp-samples CSV (rampart sumo convert's ramp_samples.csv)");
  auto column = [&](const char* name) {
    const int c = t.Column(name);
    if (c < 0) throw InputError(path, "header", fmt::format("a column '{}' ({})", name, kRampSamplesHeader), "none");
    return c;
  };
  const int c_ramp = column("on_ramp"), c_section = column("section"), c_lanes = column("section_lanes");
  const int c_rho = column("ramp_density_veh_per_m"), c_q = column("ramp_flow_veh_per_s");
  const int c_merge = column("section_density_veh_per_m");
  const int NI = network.NumOnRamps();
  // Per on-ramp: the ramp's density, its flow and the merge section's density per window.
  std::vector<std::vector<double>> rho(NI), q(NI), merge(NI);
  for (int k = 0; k < static_cast<int>(t.rows.size()); ++k) {
    auto field = [&](int c) { return fmt::format("line {}, column '{}'", t.line_numbers[k], t.header[c]); };
    auto whole = [&](int c, int expected, const std::string& what) {
      const double v = t.Number(k, c);
      if (v != expected) throw InputError(path, field(c), what, t.rows[k][c]);
    };
    const double ramp = t.Number(k, c_ramp);
    if (!(ramp >= 1 && ramp <= NI && ramp == std::floor(ramp)))
      throw InputError(path, field(c_ramp), fmt::format("an on-ramp 1..{} of the scenario", NI), t.rows[k][c_ramp]);
    const int j = static_cast<int>(ramp) - 1, section = network.on_ramp_sections[j];
    whole(c_section, section + 1, fmt::format("section {}, where on-ramp {} merges", section + 1, j + 1));
    whole(c_lanes, network.Lanes(section), fmt::format("the {} lanes of section {}", network.Lanes(section), section + 1));
    auto value = [&](int c, double limit, const char* unit) {
      const double v = t.Number(k, c);
      if (std::isfinite(v) && !(v >= 0.0 && v <= limit))
        throw InputError(path, field(c), fmt::format("a value in [0, {}] {} (the sample limit) or nan", limit, unit),
                         t.rows[k][c]);
      return v;
    };
    rho[j].push_back(value(c_rho, kMaxSampleDensityVehPerM, "veh/m"));
    q[j].push_back(value(c_q, kMaxSampleFlowVehPerS, "veh/s"));
    merge[j].push_back(value(c_merge, kMaxSampleDensityVehPerM, "veh/m"));
  }
  // Rows 2j (the ramp) and 2j + 1 (its merge section); windows past a ramp's own are nan.
  size_t windows = 0;
  for (const std::vector<double>& r : rho) windows = std::max(windows, r.size());
  Eigen::MatrixXd density = Eigen::MatrixXd::Constant(2 * NI, static_cast<Eigen::Index>(windows), std::nan(""));
  Eigen::MatrixXd flow = density;
  std::vector<RunDiagramCalibration::MergeRows> rows;
  for (int j = 0; j < NI; ++j) {
    for (size_t w = 0; w < rho[j].size(); ++w) {
      density(2 * j, w) = rho[j][w];
      flow(2 * j, w) = q[j][w];
      density(2 * j + 1, w) = merge[j][w];
    }
    rows.push_back({2 * j, 2 * j + 1, static_cast<double>(network.Lanes(network.on_ramp_sections[j]))});
  }
  return RunDiagramCalibration::CalibrateMergeShares(density, flow, network.fd, rows, options);
}

}  // namespace rampart::model
