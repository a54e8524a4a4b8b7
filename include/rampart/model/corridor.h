// Corridor scenarios of any size: a freeway stretch of N sections with an on-ramp and
// an off-ramp every K sections, section sensors every S sections, ramp sensors, a lane
// drop, demand that varies around its mean, a downstream bottleneck episode and a
// demand peak (docs/model.md, "Corridor scenarios"). The paper's case study is one
// preset (PaperCorridorSpec).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"

namespace rampart::model {

/// Which ramps carry a density sensor.
enum class RampSensors {
  kAll,        ///< every on-ramp and every off-ramp
  kAlternate,  ///< on-ramps 1, 3, 5, ... and off-ramps 2, 4, 6, ... (1-based)
  kOnRamps,    ///< every on-ramp, no off-ramp
  kNone,       ///< no ramp sensor
};
std::string ToString(RampSensors sensors);
/// Parses "all", "alternate", "on-ramps", "none"; throws rampart::InputError naming `field`.
RampSensors ParseRampSensors(const std::string& text, const std::string& field);

/// Everything a corridor scenario is made from. Numbers in the paper's units.
struct CorridorSpec {
  std::string name = "corridor";
  int num_sections = 10;  ///< N >= 1
  /// An on-ramp and an off-ramp at sections K, 2K, 3K, ... (1-based); 0 for none.
  int ramp_every = 1;
  /// Section sensors at sections S, 2S, 3S, ... (1-based) and at section N.
  int sensor_every = 3;
  RampSensors ramp_sensors = RampSensors::kAll;
  /// Explicit layouts (0-based) replace the rules above when `explicit_sensors` is set.
  bool explicit_sensors = false;
  std::vector<int> sensor_sections, sensor_on_ramps, sensor_off_ramps;
  /// Lanes upstream of the lane drop; 1 means a one-lane corridor.
  int lanes = 1;
  /// First (1-based) section with one lane fewer (a lane-drop bottleneck); 0 for none.
  int lane_drop_section = 0;
  double cell_length_m = 200.0;
  double time_step_s = 1.0;
  FundamentalDiagram fd;
  double split_ratio = 0.1;
  double xi_m_per_s = 3.33335;
  double noise_variance = 1e-3;
  double initial_section_density = 0.012;  ///< per lane [veh/m]
  double initial_ramp_density = 0.002;     ///< [veh/m]
  int steps = 3000;
  std::uint64_t seed = 1;
  /// Mean demands per lane of the first section (f_in) and per on-ramp.
  double mainline_demand_veh_per_s = 0.4;
  double on_ramp_demand_veh_per_s = 0.05;
  double off_ramp_exit_capacity_veh_per_s = 0.5;
  double relative_variation = 0.15;
  double correlation_time_seconds = 60.0;
  /// Exit capacity drop (an incident downstream) over [start, end), given as fractions
  /// of the horizon, to `bottleneck_capacity_veh_per_s` per lane of section N.
  double bottleneck_start_fraction = 700.0 / 3000.0;
  double bottleneck_end_fraction = 1100.0 / 3000.0;
  double bottleneck_capacity_veh_per_s = 0.25;
  /// Demand peak over [start, end) as fractions of the horizon, every demand times `factor`.
  double peak_start_fraction = 2000.0 / 3000.0;
  double peak_end_fraction = 2500.0 / 3000.0;
  double peak_factor = 1.5;

  /// False with a message naming the option ("--sections", ...) when a value is impossible.
  bool IsValid(std::string* error) const;
};

/// The paper's case study (section IV): N = 10, ramps at every section, 13 sensors,
/// the embedded default scenario's inputs.
CorridorSpec PaperCorridorSpec();

/// The scenario JSON (docs/file-formats.md, "Scenario file") of a spec. Throws
/// rampart::InputError (source "corridor") when the spec is not valid.
std::string CorridorScenarioJson(const CorridorSpec& spec);
/// The parsed scenario of CorridorScenarioJson(spec).
Scenario GenerateCorridor(const CorridorSpec& spec);

}  // namespace rampart::model
