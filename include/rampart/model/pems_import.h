// Station data in the format agencies publish (a PeMS-style 30 s station CSV, per lane)
// into the measurement CSV of a scenario (docs/file-formats.md, "Station CSV").
// `rampart import stations` is the command.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "rampart/model/scenario.h"

namespace rampart::model {

struct StationImportOptions {
  std::string data_path;  ///< the station CSV (required)
  /// Position of the upstream end of section 1 in the file's postmile unit, and whether
  /// postmiles decrease downstream (a southbound or westbound freeway).
  double postmile_origin = 0.0;
  bool postmiles_decrease = false;
  /// occupancy to density: rho = occupancy / L_eff per lane (occupancy as a fraction), at
  /// most 1 / jam_spacing_m (LoopDensity: a vehicle standing on the loop).
  double effective_vehicle_length_m = 5.0;
  double jam_spacing_m = 7.5;  ///< at least L_eff
  /// A lane reading is healthy when its `observed` column is at least this (0..100 %).
  double min_observed_percent = 50.0;

  bool IsValid(std::string* error) const;
};

/// What was read, used and dropped (counts of lane readings and of station readings).
struct StationImportSummary {
  int rows = 0, stations = 0, sensors = 0;
  double period_s = 0.0;
  int lane_readings = 0;           ///< lane values present in the file
  int lanes_unhealthy = 0;         ///< dropped: observed below the threshold
  int lanes_missing = 0;           ///< dropped: empty or nan cells (a lane that did not report)
  int lanes_saturated = 0;         ///< used, capped at 1 / jam_spacing_m (LoopDensity)
  int lanes_from_flow_speed = 0;   ///< density from flow / speed (no occupancy)
  int station_readings_flagged = 0;  ///< every lane unhealthy: the reading is written flagged
  int station_readings_missing = 0;  ///< no lane value at all: written nan
  std::vector<std::string> warnings;
  std::string BriefReport() const;
};

/// Reads the station CSV, maps stations to the scenario's cells by postmile and type
/// (ML: the section containing it; OR / FR: the on- / off-ramp of the nearest section that
/// has one), aggregates lanes (lanes x the mean over healthy lanes), aligns each reading
/// causally (usable from the end of its interval, held until the next one) and writes into
/// `out_dir`: measurements.csv (with `_flag` columns), scenario.json (the scenario with
/// these sensors) and stations.json. Throws rampart::InputError naming the file, line and
/// column on bad input (a period that is not a multiple of T, two stations on one cell,
/// a station outside the corridor, ...), before anything is written.
StationImportSummary ImportStations(const Scenario& scenario, const StationImportOptions& options,
                                    const std::filesystem::path& out_dir);

}  // namespace rampart::model
