// Corridor scenarios of any size (docs/model.md, "Corridor scenarios").
#include "rampart/model/corridor.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "rampart/model/input_error.h"
#include "rampart/io/enum_names.h"
#include "rampart/model/one_based.h"

namespace rampart::model {

namespace {

using json = nlohmann::json;

constexpr const char* kSource = "corridor";

// The sensor layout the rules of the spec give (0-based).
void RuleSensors(const CorridorSpec& spec, int num_ramps, std::vector<int>* sections,
                 std::vector<int>* on_ramps, std::vector<int>* off_ramps) {
  for (int i = spec.sensor_every; i <= spec.num_sections; i += spec.sensor_every)
    sections->push_back(i - 1);
  if (sections->empty() || sections->back() != spec.num_sections - 1)
    sections->push_back(spec.num_sections - 1);
  for (int k = 0; k < num_ramps; ++k) {
    switch (spec.ramp_sensors) {
      case RampSensors::kAll:
        on_ramps->push_back(k);
        off_ramps->push_back(k);
        break;
      case RampSensors::kAlternate:
        (k % 2 == 0 ? on_ramps : off_ramps)->push_back(k);
        break;
      case RampSensors::kOnRamps:
        on_ramps->push_back(k);
        break;
      case RampSensors::kNone:
        break;
    }
  }
}

}  // namespace

constexpr io::EnumName<RampSensors> kRampSensorsNames[] = {
    {RampSensors::kAll, "all"}, {RampSensors::kAlternate, "alternate"}, {RampSensors::kOnRamps, "on-ramps"},
    {RampSensors::kNone, "none"}};

std::string ToString(RampSensors sensors) { return io::NameOf(sensors, kRampSensorsNames); }

RampSensors ParseRampSensors(const std::string& text, const std::string& field) {
  if (RampSensors s; io::ValueOf(text, kRampSensorsNames, &s)) return s;
  throw InputError(field, "", "one of all, alternate, on-ramps, none", "'" + text + "'");
}

bool CorridorSpec::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (num_sections < 1 || num_sections > 100000)
    return fail(fmt::format("--sections: expected 1..100000, got {}", num_sections));
  if (ramp_every < 0) return fail(fmt::format("--ramp-every: expected >= 0, got {}", ramp_every));
  if (!explicit_sensors && sensor_every < 1)
    return fail(fmt::format("--sensor-every: expected >= 1, got {}", sensor_every));
  if (lanes < 1 || lanes > 10) return fail(fmt::format("--lanes: expected 1..10, got {}", lanes));
  if (lane_drop_section != 0) {
    if (lanes < 2)
      return fail("--lane-drop: a lane drop needs --lanes >= 2");
    if (lane_drop_section < 2 || lane_drop_section > num_sections)
      return fail(fmt::format("--lane-drop: expected a section in 2..{}, got {}", num_sections,
                              lane_drop_section));
  }
  if (steps < 1) return fail(fmt::format("--steps: expected >= 1, got {}", steps));
  if (!(split_ratio >= 0.0 && split_ratio <= 1.0))
    return fail(fmt::format("--split-ratio: expected a number in [0, 1], got {}", split_ratio));
  auto fraction_pair = [&](double a, double b) { return a >= 0.0 && a <= b && b <= 1.0; };
  if (!fraction_pair(bottleneck_start_fraction, bottleneck_end_fraction))
    return fail("bottleneck: expected 0 <= start <= end <= 1 (fractions of the horizon)");
  if (!fraction_pair(peak_start_fraction, peak_end_fraction))
    return fail("demand peak: expected 0 <= start <= end <= 1 (fractions of the horizon)");
  for (double v : {mainline_demand_veh_per_s, on_ramp_demand_veh_per_s,
                   off_ramp_exit_capacity_veh_per_s, relative_variation,
                   bottleneck_capacity_veh_per_s, peak_factor, noise_variance,
                   initial_section_density, initial_ramp_density})
    if (!(std::isfinite(v) && v >= 0.0))
      return fail(fmt::format("demands, capacities and densities: expected finite numbers >= 0, "
                              "got {}",
                              v));
  return true;
}

CorridorSpec PaperCorridorSpec() {
  CorridorSpec spec;
  spec.name = "paper_case_study";
  spec.num_sections = 10;
  spec.ramp_every = 1;
  spec.explicit_sensors = true;
  spec.sensor_sections = {1, 4, 9};
  spec.sensor_on_ramps = {1, 3, 4, 6, 8};
  spec.sensor_off_ramps = {0, 2, 5, 7, 9};
  return spec;
}

std::string CorridorScenarioJson(const CorridorSpec& spec) {
  std::string error;
  if (!spec.IsValid(&error)) throw InputError(kSource, "", error);
  const int n = spec.num_sections;
  std::vector<int> ramp_sections;
  if (spec.ramp_every > 0)
    for (int i = spec.ramp_every; i <= n; i += spec.ramp_every) ramp_sections.push_back(i - 1);
  const int num_ramps = static_cast<int>(ramp_sections.size());

  std::vector<int> sections, on_ramps, off_ramps;
  if (spec.explicit_sensors) {
    sections = spec.sensor_sections;
    on_ramps = spec.sensor_on_ramps;
    off_ramps = spec.sensor_off_ramps;
  } else {
    RuleSensors(spec, num_ramps, &sections, &on_ramps, &off_ramps);
  }

  json network = {{"num_sections", n},
                  {"cell_length_m", spec.cell_length_m},
                  {"time_step_s", spec.time_step_s},
                  {"free_flow_speed_m_per_s", spec.fd.free_flow_speed},
                  {"congestion_wave_speed_m_per_s", spec.fd.congestion_wave_speed},
                  {"critical_density_veh_per_m", spec.fd.critical_density},
                  {"jam_density_veh_per_m", spec.fd.jam_density},
                  {"on_ramp_sections", OneBased(ramp_sections)},
                  {"off_ramp_sections", OneBased(ramp_sections)}};
  json initial_sections;
  if (spec.lanes > 1) {
    json lanes = json::array();
    initial_sections = json::array();
    for (int i = 1; i <= n; ++i) {
      const int a = spec.lane_drop_section != 0 && i >= spec.lane_drop_section ? spec.lanes - 1
                                                                                : spec.lanes;
      lanes.push_back(a);
      initial_sections.push_back(a * spec.initial_section_density);
    }
    network["lanes"] = lanes;
  } else {
    initial_sections = spec.initial_section_density;
  }
  const int last_lanes =
      spec.lane_drop_section != 0 ? spec.lanes - 1 : spec.lanes;
  const double horizon = spec.steps * spec.time_step_s;
  // Episode times rounded to milliseconds, so the paper preset gives 700 s, not 700.0000001 s.
  auto at = [&](double fraction) { return std::round(fraction * horizon * 1000.0) / 1000.0; };

  json root = {
      {"format_version", 1},
      {"name", spec.name},
      {"description",
       fmt::format("Corridor of N = {} sections of {} m ({} lane(s){}), an on- and an off-ramp "
                   "every {} section(s) ({} pairs, n = {} states), {} sensors; inputs from the "
                   "seeded generator with an exit bottleneck over [{:g}, {:g}) s and a demand "
                   "peak x{:g} over [{:g}, {:g}) s. Written by `rampart scenario corridor`.",
                   n, spec.cell_length_m, spec.lanes,
                   spec.lane_drop_section != 0
                       ? fmt::format(", one lane fewer from section {}", spec.lane_drop_section)
                       : std::string(),
                   spec.ramp_every, num_ramps, n + 2 * num_ramps,
                   sections.size() + on_ramps.size() + off_ramps.size(),
                   at(spec.bottleneck_start_fraction), at(spec.bottleneck_end_fraction),
                   spec.peak_factor, at(spec.peak_start_fraction),
                   at(spec.peak_end_fraction))},
      {"network", network},
      {"split_ratio", spec.split_ratio},
      {"on_ramp_xi_m_per_s", spec.xi_m_per_s},
      {"sensors",
       {{"sections", OneBased(sections)},
        {"on_ramps", OneBased(on_ramps)},
        {"off_ramps", OneBased(off_ramps)},
        {"noise_variance", spec.noise_variance}}},
      {"initial_state",
       {{"sections_veh_per_m", initial_sections},
        {"on_ramps_veh_per_m", spec.initial_ramp_density},
        {"off_ramps_veh_per_m", spec.initial_ramp_density}}},
      {"steps", spec.steps},
      {"seed", spec.seed},
      {"inputs",
       {{"generator",
         {{"mainline_demand_veh_per_s", spec.lanes * spec.mainline_demand_veh_per_s},
          {"on_ramp_demand_veh_per_s", spec.on_ramp_demand_veh_per_s},
          {"off_ramp_exit_capacity_veh_per_s", spec.off_ramp_exit_capacity_veh_per_s},
          {"relative_variation", spec.relative_variation},
          {"correlation_time_s", spec.correlation_time_seconds},
          {"bottlenecks",
           json::array({{{"start_s", at(spec.bottleneck_start_fraction)},
                         {"end_s", at(spec.bottleneck_end_fraction)},
                         {"downstream_capacity_veh_per_s",
                          last_lanes * spec.bottleneck_capacity_veh_per_s}}})},
          {"demand_peaks", json::array({{{"start_s", at(spec.peak_start_fraction)},
                                         {"end_s", at(spec.peak_end_fraction)},
                                         {"factor", spec.peak_factor}}})}}}}}};
  return root.dump(2) + "\n";
}

Scenario GenerateCorridor(const CorridorSpec& spec) {
  return ParseScenario(CorridorScenarioJson(spec), "<corridor " + spec.name + ">");
}

}  // namespace rampart::model
