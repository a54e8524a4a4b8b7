// The fundamental diagram of an imported corridor, calibrated from the run's own edge
// data (docs/sumo.md, "Importing a SUMO network", the diagram bullet; docs/decisions.md,
// "Imported diagram from the run's data").
//
// Input: per-lane Edie samples, one row per mainline cell in driving order (then,
// optionally, one per ramp) and one column per window: density rho [veh/m per lane] and
// flow q [veh/s per lane], and a weight per row, its vehicles per unit density (l_j x lanes).
// With u = q / rho a sample's space-mean speed and u_top the 0.9 quantile of u:
//   congested  u < congested_speed_fraction u_top, free otherwise;
//   v_f = sum a q / sum a rho over the free samples, a the row's weight (the model's
//         free-flow density q / v_f then holds as many vehicles as the run did over
//         those samples, ramps included: one v_f has to carry slower ramps too);
// The rows after `mainline_rows` (ramps) count for v_f only.
//   C   = the median flow of the discharge samples: a free cell whose upstream cell is
//         congested in the same window (the flow a queue lets through); with fewer than
//         min_samples of them, the largest free flow (no queue was seen: a lower bound);
//   C_i = per mainline cell i, the median of that cell's own discharge samples (cell i
//         free, cell i - 1 congested: the flow the free cell's supply, its capacity,
//         lets out of the queue), per lane; with fewer than min_samples of them, none
//         (the cell keeps the lane-scaled C: its capacity was never reached in the run);
//   w_c = the median over the congested samples above rho_c = C / v_f of
//         q / (rho_m - rho) (the wave through the jam point rho_m), clamped to
//         [min_wave_speed, max_wave_speed], and raised to C / (rho_m - rho_c) when
//         below it (so that the supply at rho_c is the capacity); with fewer than
//         min_samples of them, w_c = C / (rho_m - rho_c) (a continuous triangle).
// A fit that cannot be made (too few samples) is a status, not an exception.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rampart/model/actm.h"

namespace rampart::model {

class RunDiagramCalibration {
 public:
  struct Options {
    double congested_speed_fraction = 0.6;  ///< a sample is congested below this fraction of u_top
    double jam_density_veh_per_m = 1.0 / 7.5;  ///< rho_m per lane (SUMO's car length plus gap)
    double min_wave_speed_m_per_s = 1.0;     ///< bounds of the fitted w_c
    double max_wave_speed_m_per_s = 10.0;
    int min_samples = 3;  ///< discharge or congested samples needed to use them

    /// False with a message naming the field when a value is impossible.
    bool IsValid(std::string* error) const;
  };

  enum class Status {
    kSuccess,           ///< v_f, C and w_c from the samples (the sources say which rule)
    kInsufficientData,  ///< fewer than min_samples free samples: nothing calibrated
  };

  /// The capacity of one mainline cell from its own discharge samples.
  struct CellCapacity {
    bool calibrated = false;  ///< false: fewer than min_samples discharge samples
    double capacity_veh_per_s_per_lane = 0.0;  ///< the median discharge flow when calibrated
    int num_discharge = 0;  ///< windows with the cell free and its upstream cell congested
  };

  struct Summary {
    Status status = Status::kInsufficientData;
    std::string message = "Calibrate was not called.";
    FundamentalDiagram diagram;  ///< per lane; rho_c = C / v_f, rho_m from the options
    double top_speed_m_per_s = 0.0;  ///< u_top
    int num_samples = 0, num_free = 0, num_congested = 0, num_discharge = 0;
    int num_wave = 0;  ///< congested samples above rho_c used for w_c
    std::string free_flow_source, capacity_source, wave_source;
    /// Per mainline cell (size mainline rows; cell 1 has no upstream cell, never calibrated).
    std::vector<CellCapacity> cell_capacities;

    [[nodiscard]] bool is_success() const { return status == Status::kSuccess; }
    std::string BriefReport() const;
  };

  /// The merge share xi of one on-ramp (calibrated or not, and from how many windows).
  struct MergeShare {
    bool calibrated = false;  ///< false: the ramp never queued; keep the default xi
    double xi_m_per_s = 0.0;  ///< in [0, w_c] when calibrated
    int num_queued = 0;       ///< windows in which the ramp held a queue
    std::string source;
  };

  /// One on-ramp of the sample matrices: its row, the row of the cell it merges into and
  /// that cell's lanes.
  struct MergeRows {
    int ramp_row = 0, merge_row = 0;
    double merge_lanes = 1.0;
    /// The merge cell's capacity C_i [veh/s] when it has one of its own (Network::capacities);
    /// 0: merge_lanes x the diagram's capacity.
    double merge_capacity_veh_per_s = 0.0;
  };

  /// The merge share xi of each on-ramp from the same per-lane samples (docs/sumo.md,
  /// "Importing a SUMO network"). The ACTM's merge flow (docs/model.md, eq. 8) is
  /// r = min(v_f rhohat, xi a (rho_m - rho), (xi / w_c) a C) with rho the merge cell's
  /// per-lane density and a its lanes. In a window in which the ramp's density is above
  /// rho_c (a queue on the ramp: v_f rhohat > C >= the merge cap) the model's merge is
  /// set by xi, r = xi a min(rho_m - rho, C / w_c), so each such window gives
  /// xi_k = q_ramp / (a min(rho_m - rho, C / w_c)) (with a capacity of the merge cell's own,
  /// C_i: q_ramp / min(a (rho_m - rho), C_i / w_c)); xi is their median, clamped to
  /// [0, w_c]. With fewer than options.min_samples such windows the ramp never queued
  /// (xi is then not seen by the data) and the share is not calibrated. `diagram` is the
  /// network's per-lane diagram. Throws std::invalid_argument on rows out of range.
  static std::vector<MergeShare> CalibrateMergeShares(const Eigen::Ref<const Eigen::MatrixXd>& density,
                                                      const Eigen::Ref<const Eigen::MatrixXd>& flow,
                                                      const FundamentalDiagram& diagram,
                                                      const std::vector<MergeRows>& ramps, const Options& options);

  /// `density` and `flow` are rows x windows of equal size; non-finite or non-positive
  /// densities are skipped. `row_weights` (size rows, > 0) empty means 1 per row;
  /// `mainline_rows` < 0 means every row is a mainline cell. Throws std::invalid_argument
  /// on different sizes or invalid options.
  static Summary Calibrate(const Eigen::Ref<const Eigen::MatrixXd>& density,
                           const Eigen::Ref<const Eigen::MatrixXd>& flow, const Options& options,
                           const Eigen::VectorXd& row_weights = {}, int mainline_rows = -1);
};

std::string ToString(RunDiagramCalibration::Status status);

/// The header of ramp_samples.csv, written by `rampart sumo convert` and read by
/// CalibrateMergeSharesCsv (docs/file-formats.md, "Ramp samples").
inline constexpr const char* kRampSamplesHeader =
    "on_ramp,section,section_lanes,window_begin_s,ramp_density_veh_per_m,ramp_flow_veh_per_s,"
    "section_density_veh_per_m";

/// The merge share of each on-ramp of `network` from ramp samples (one row per on-ramp and
/// window: the ramp's density and flow, one lane, and the per-lane density of the section
/// it merges into), by RunDiagramCalibration::CalibrateMergeShares with the network's
/// per-lane diagram: the rule `rampart import sumo` applies to its own samples. Each row's
/// `on_ramp` (1-based), `section` and `section_lanes` must be the network's; values are
/// finite in [0, the sample limits] or nan (skipped). An on-ramp without rows is not
/// calibrated. Throws rampart::InputError naming the file, the line and the column.
std::vector<RunDiagramCalibration::MergeShare> CalibrateMergeSharesCsv(const std::string& path,
                                                                       const Network& network,
                                                                       const RunDiagramCalibration::Options& options);

}  // namespace rampart::model
