// The SUMO bridge (docs/sumo.md): a rampart scenario as an Eclipse SUMO network,
// demand, detectors and output requests, and SUMO's outputs as rampart files.
//
// Export (`rampart sumo export`) writes plain XML nodes and edges and runs
// `netconvert --ramps.guess true`:
//   entry -> s1 -> s2 -> ... -> sN -> exit
// with section i an edge "s<i>" of the cell length and the section's lane count
// (netconvert may split it into pieces "s<i>-Added..." for acceleration and
// deceleration lanes), on-ramp j an edge "on<j>" of one lane merging at the start
// of its section, off-ramp l an edge "off<l>" of one lane diverging at the end of
// its section. "entry" and "exit" are not cells: vehicles wait on entry to be
// inserted, and exit keeps section N from being the end of the routes.
// Demand follows the scenario's input profile: f_in and every fhat_j are averaged
// over demand periods and split over destinations with the split ratios beta
// (a vehicle entering at section a leaves at the off-ramp of section b >= a with
// probability beta_b prod_{a <= c < b} (1 - beta_c)). E1 induction loops are put on
// every lane of each measured cell; edgeData (period T) gives the ground truth.
// Junction-internal edges are left out of the truth: SUMO counts a vehicle on every
// lane its body touches, so including the (nearly zero-length) internal edges counts
// vehicles twice (measured: +8 % vehicles on a 3-cell run); without them the cells
// conserve vehicles with no drift (tests/sumo/sumo_test.cc).
//
// Convert (`rampart sumo convert`) reads SUMO's outputs and writes, per step k of T:
//   states.csv        true densities x[k] [veh/m]: mean vehicles on the cell's edges
//                     during [kT, (k+1)T) / l
//   measurements.csv  detector densities [veh/m]: sum over the cell's loops of
//                     min(occupancy / (100 L_eff), 1 / jam spacing) (LoopDensity), each
//                     aggregation interval held over its steps
//   inputs.csv        f_in = vehicles leaving entry, fhat_j = vehicles inserted on
//                     on-ramp j, averaged over input periods; beta_l = off-ramp share of
//                     section l's outflow over split periods; f_out and fcheck_l from the scenario;
//                     no xi_j (a model parameter: the scenario's, fitted by calibrate --ramp-data)
//   flows.csv         boundary inflow/outflow [veh/s] and vehicles in the cells per step
//   fd_samples.csv    Edie flow-density samples per section and calibration period
//   ramp_samples.csv  Edie samples per on-ramp and calibration period, with the merge
//                     section's density (CalibrateMergeSharesCsv, run_diagram.h)
//   scenario.json     the scenario with "inputs": {"csv": "inputs.csv"} and the run's steps
//   summary.json      counts, conservation error, warnings
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "rampart/model/loop_density.h"
#include "rampart/model/scenario.h"

namespace rampart::model {

struct SumoExportOptions {
  /// Demand is piecewise constant over periods of this length [s] (a multiple of T).
  double demand_period_seconds = 60.0;
  /// E1 aggregation period [s] (a multiple of T).
  double detector_period_seconds = 10.0;
  /// true: Poisson arrivals (period="exp(rate)"); false: evenly spaced (vehsPerHour).
  bool poisson_arrivals = true;
  /// SUMO's random seed (car following, lane choice, Poisson arrivals).
  std::uint64_t sumo_seed = 42;
  /// The netconvert program.
  std::string netconvert = "netconvert";

  bool IsValid(double time_step, std::string* error) const;
};

struct SumoExportSummary {
  std::filesystem::path directory;
  std::vector<std::string> files;       ///< written, relative to directory
  int num_flows = 0;                    ///< <flow> elements of the demand
  double expected_vehicles = 0.0;       ///< sum of rate * duration over all flows
  int num_detectors = 0;                ///< E1 loops (one per lane of a measured cell)
  std::vector<std::string> warnings;    ///< e.g. what of the scenario SUMO cannot reproduce
  std::string BriefReport() const;
};

/// Writes DIR/{net.nod.xml, net.edg.xml, net.net.xml, demand.rou.xml, detectors.add.xml,
/// truth.add.xml, sim.sumocfg, bridge.json} (bridge.json maps cells and sensors to SUMO
/// edges and loops, for ConvertSumoOutputs). `dir` must exist. Throws rampart::InputError
/// for invalid options, std::runtime_error when netconvert fails (its log is in
/// DIR/netconvert.log).
SumoExportSummary ExportSumo(const Scenario& scenario, const std::filesystem::path& dir,
                             const SumoExportOptions& options);

/// Runs `sumo -c DIR/sim.sumocfg` (log in DIR/sumo.log). Returns false and sets `message`
/// when the program is missing or fails.
bool RunSumo(const std::filesystem::path& dir, const std::string& sumo_program, std::string* message);

struct SumoConvertOptions {
  /// Occupancy to density: rho = occupancy / (100 L_eff) per lane [m]; SUMO's default car is 5 m.
  double effective_vehicle_length_m = 5.0;
  /// A loop's reading is at most 1 / jam_spacing_m per lane [m], the density of a standing
  /// queue (LoopDensity); SUMO's default car and minGap: 5 m + 2.5 m. At least L_eff.
  double jam_spacing_m = 7.5;
  /// Inputs are averaged over periods of this length [s] (a multiple of T).
  double input_period_seconds = 10.0;
  /// Split ratios beta_l are counted over periods of this length [s] (a multiple of T):
  /// over 10 s a single vehicle makes beta 0 or 1, which the ACTM would take literally.
  double split_period_seconds = 300.0;
  /// Flow-density samples aggregate this many seconds (a multiple of T).
  double calibration_period_seconds = 60.0;

  bool IsValid(double time_step, std::string* error) const;
};

struct SumoConvertSummary {
  int steps = 0;
  double vehicles_entered = 0.0;    ///< into the cells (entry outflow + on-ramp insertions)
  double vehicles_left = 0.0;       ///< out of the cells (into exit + off-ramp arrivals)
  double vehicles_final = 0.0;      ///< mean vehicles in the cells during the last step
  /// |vehicles_final - (entered - left)| (the run starts empty).
  double conservation_error = 0.0;
  int detector_intervals = 0;
  int missing_detector_readings = 0;  ///< (sensor, interval) pairs without a loop record
  int saturated_loop_readings = 0;    ///< (loop, interval) records capped at 1 / jam spacing
  double max_density_veh_per_m = 0.0;
  int fd_samples = 0;
  std::vector<std::string> warnings;
  std::string BriefReport() const;
};

/// Reads DIR/bridge.json and SUMO's outputs in `sumo_dir` (edgedata.xml, detectors.xml)
/// and writes the rampart files listed above into `out_dir` (an existing directory).
/// Throws rampart::InputError naming the file and element when an output is missing or
/// malformed.
SumoConvertSummary ConvertSumoOutputs(const std::filesystem::path& sumo_dir,
                                      const std::filesystem::path& out_dir,
                                      const SumoConvertOptions& options);

}  // namespace rampart::model
