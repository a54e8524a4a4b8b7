// SUMO outputs written by hand (no SUMO needed) for the tests that run `rampart sumo
// convert` through the program: bridge.json as `rampart sumo export` writes it, and the
// directory with the edge data and detector outputs beside it.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_sandbox.h"

namespace rampart::testing {

/// bridge.json of a corridor of 200 m cells and 1 s steps: `state_edges[j]` is the one edge
/// of state j + 1 (the `sections` sections first, "s1" the entry, the last section the
/// exit), one loop per sensor, the scenario's inputs per step in `scenario_inputs`.
inline nlohmann::json HandBridge(const std::string& scenario_json, int steps, double detector_period_s,
                                 const std::vector<std::string>& state_edges, int sections,
                                 const std::vector<std::string>& loops, const nlohmann::json& scenario_inputs) {
  nlohmann::json b;
  b["format"] = "rampart-sumo-bridge";
  b["format_version"] = 1;
  b["steps"] = steps;
  b["time_step_s"] = 1;
  b["cell_length_m"] = 200;
  b["detector_period_s"] = detector_period_s;
  b["entry_edge"] = state_edges.front();
  b["exit_edge"] = state_edges[sections - 1];
  b["cells"] = nlohmann::json::array();
  for (size_t j = 0; j < state_edges.size(); ++j)
    b["cells"].push_back({{"state", j + 1}, {"edges", {state_edges[j]}}});
  b["section_last_edges"] = std::vector<std::string>(state_edges.begin(), state_edges.begin() + sections);
  b["sensors"] = nlohmann::json::array();
  for (const std::string& loop : loops) b["sensors"].push_back({{"loops", {loop}}});
  b["scenario_inputs"] = scenario_inputs;
  b["scenario_json"] = scenario_json;
  return b;
}

/// DIR/NAME/{bridge.json, edgedata.xml, detectors.xml} in the sandbox.
inline void WriteSumoOutputs(const Sandbox& box, const std::string& name, const nlohmann::json& bridge,
                             const std::string& edgedata, const std::string& detectors) {
  std::filesystem::create_directory(box.dir / name);
  WriteText(box.dir / name / "bridge.json", bridge.dump(1));
  WriteText(box.dir / name / "edgedata.xml", edgedata);
  WriteText(box.dir / name / "detectors.xml", detectors);
}

}  // namespace rampart::testing
