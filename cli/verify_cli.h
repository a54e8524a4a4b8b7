// Helpers shared by `rampart lipschitz`, `rampart verify` and `rampart compare`
// (docs/cli.md): the scenario of a gain file and the nominal step inputs.
#pragma once

#include <string>

#include "rampart/design/gain_file.h"
#include "rampart/model/actm.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

namespace rampart::cli {

/// The scenario a gain file was designed for (its verbatim scenario_json), or the
/// embedded paper case study when the file carries none.
inline model::Scenario ScenarioOfGains(const design::GainFile& gains, const std::string& path) {
  if (gains.scenario_json.empty()) return model::DefaultScenario();
  return model::ParseScenario(gains.scenario_json, path + ": scenario_json");
}

/// Nominal step inputs of a scenario: its split ratios and xi, u of its first step.
inline model::StepInputs NominalInputs(const model::Scenario& scenario) {
  model::StepInputs in;
  in.beta = scenario.split_ratio;
  in.xi = scenario.xi;
  const model::InputProfile profile = scenario.BuildInputProfile();
  profile.Get(0, &in);
  return in;
}

/// Checks that a gain file fits a model (n states); throws InputError naming the file.
inline void CheckGainsFit(const design::GainFile& gains, const model::ActmModel& model,
                          const std::string& path) {
  const int n = model.num_states();
  if (gains.L.rows() != n || gains.P.rows() != n || gains.C.cols() != n)
    throw InputError(path, "L", std::to_string(n) + " rows (the scenario's n)",
                     std::to_string(gains.L.rows()));
}

}  // namespace rampart::cli
