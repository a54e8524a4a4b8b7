// Importing any SUMO corridor (a mainline with on- and off-ramps) and its outputs into
// a rampart scenario with ground truth, measurements, inputs and flow-density samples
// (docs/sumo.md, "Importing a SUMO network"). `rampart import sumo` is the command.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rampart::model {

struct SumoImportOptions {
  std::string net_path;  ///< a SUMO .net.xml (netconvert output); required
  /// edgeData output (meandata): truth, counted inputs, split ratios, Edie samples.
  std::string edgedata_path;
  /// E1 (inductionLoop) and/or E2 (laneAreaDetector) definitions; their outputs are read
  /// from each definition's `file` attribute unless `detector_output_paths` is given.
  std::string detectors_path;
  std::vector<std::string> detector_output_paths;
  /// A routes file (<flow>, <vehicle>, <trip>): boundary demands by origin (with the
  /// upstream queue) instead of the counted departures.
  std::string routes_path;
  /// Mainline edges in driving order (override of the topology search); empty: found.
  std::vector<std::string> mainline;
  double target_cell_length_m = 200.0;  ///< mainline segments are cut into cells near this length
  double time_step_s = 1.0;             ///< T; every data period must be a multiple of it
  double effective_vehicle_length_m = 5.0;  ///< occupancy to density: rho = occ / (100 L_eff) per lane
  double jam_spacing_m = 7.5;  ///< an E1 lane reads at most 1 / jam_spacing_m (LoopDensity); >= L_eff
  double split_period_s = 300.0;        ///< split ratios are counted over this many seconds
  double calibration_period_s = 60.0;   ///< Edie window of the flow-density samples
  double noise_variance = 1e-4;         ///< the scenario's r [(veh/m)^2] (a guess, reported)
  /// Fundamental diagram per lane. With edge data and `calibrate_diagram`, v_f, the
  /// capacity and w_c are calibrated from the run's own samples (RunDiagramCalibration,
  /// docs/sumo.md), and so is the merge share xi of each on-ramp that held a queue
  /// (RunDiagramCalibration::CalibrateMergeShares; the others keep w_c / 2); otherwise guessed: v_f from the network or light traffic, capacity
  /// kGuessedCapacity, w_c from a continuous triangle. A value given here overrides
  /// either; a given value must be positive and finite (IsValid), unset means "not given".
  bool calibrate_diagram = true;
  /// With the calibrated diagram (and no capacity override): a capacity per mainline cell
  /// from that cell's own discharge samples where it has at least the calibration's
  /// min_samples of them, the lane-scaled capacity elsewhere (RunDiagramCalibration, C_i;
  /// docs/sumo.md). False: one lane-scaled capacity everywhere.
  bool calibrate_cell_capacities = true;
  std::optional<double> free_flow_speed_m_per_s;
  std::optional<double> capacity_veh_per_s_per_lane;
  std::optional<double> congestion_wave_speed_m_per_s;
  double jam_density_veh_per_m = 1.0 / 7.5;  ///< SUMO's default car: 5 m plus a 2.5 m gap
  static constexpr double kGuessedCapacity = 0.5;  ///< veh/s per lane, without data

  /// False with a message naming the option when a value is impossible.
  bool IsValid(std::string* error) const;
};

/// What an import did, for the command line and `import.json`.
struct SumoImportSummary {
  int num_sections = 0, num_on_ramps = 0, num_off_ramps = 0, num_sensors = 0;
  int steps = 0;                   ///< K: truth rows 0..K-1
  double data_period_s = 0.0;      ///< edgeData period
  std::vector<std::string> mainline;  ///< edges in order
  std::vector<std::string> merged;    ///< what was merged (pieces, auxiliary lanes)
  std::vector<std::string> guessed;   ///< what had to be guessed
  std::vector<std::string> warnings;
  /// SUMO's vehicles in the cells vs the imported model's, run on the imported inputs from
  /// SUMO's first interval mean placed at that interval's middle step k0 = floor(Pk / 2)
  /// (Pk steps per data period): mean over the steps k >= k0 of each, and
  /// sum_k |model - sumo| / sum_k sumo over the same steps.
  double sumo_vehicles_mean = 0.0, model_vehicles_mean = 0.0;
  double vehicle_count_relative_error = 0.0;
  int vehicle_count_first_step = 0;  ///< k0, the first step compared
  /// Per state (n): mean vehicles over the compared steps in SUMO and in the model; the model's mean
  /// upstream queue (vehicles waiting at the mainline entry and the on-ramps, summed).
  std::vector<double> sumo_state_vehicles_mean, model_state_vehicles_mean;
  double model_queue_mean = 0.0;
  /// "calibrated" (from the run's edge data), "guessed", with the overrides applied.
  std::string diagram_source;
  bool has_truth = false;
  std::vector<std::string> files;
  std::string BriefReport() const;
};

/// Reads the network and data named in `options` and writes into `out_dir` (an existing
/// empty directory; the CLI builds it atomically): scenario.json, inputs.csv, and with
/// edge data states.csv (truth at every step), truth.csv (truth at the data's period),
/// fd_samples.csv, vehicle_count.csv; with detectors measurements.csv and detectors.csv; always
/// import.json. Throws rampart::InputError naming the file and element on bad input
/// (no mainline, detectors off every edge, periods not multiples of T, overlapping
/// stations, ...), before anything is written.
SumoImportSummary ImportSumo(const SumoImportOptions& options, const std::filesystem::path& out_dir);

}  // namespace rampart::model
