// The default model-error horizon of weights from a scenario's protocol
// (docs/lmi-derivations.md, "Weights from data"): the longest sensor period.
#pragma once

#include <algorithm>
#include <vector>

#include "rampart/model/protocol_run.h"

namespace rampart::model {

/// H = the longest sensor period of the scenario's protocol in steps (1 when every
/// sensor reads every step or there is no sensor): the longest run of the model between
/// corrections.
inline int ProtocolWeightsHorizon(const Scenario& scenario) {
  const std::vector<int> periods = ScheduleOf(scenario).period_steps;
  return periods.empty() ? 1 : *std::max_element(periods.begin(), periods.end());
}

}  // namespace rampart::model
