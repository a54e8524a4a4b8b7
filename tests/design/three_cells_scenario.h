// The N = 3 network of small_network.h as a scenario (one sensor, on section 3), for the
// tests that go through RunDesign (switched certificates, largest regions: design and
// verify tests), and its design context.
#pragma once

#include "rampart/design/context.h"
#include "rampart/model/scenario.h"

namespace rampart::testing {

inline const char* ThreeCellsScenarioJson() {
  return R"({
  "name": "three cells",
  "network": {"num_sections": 3, "cell_length_m": 200, "time_step_s": 1,
              "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
              "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
              "on_ramp_sections": [2], "off_ramp_sections": [2]},
  "split_ratio": 0.1,
  "sensors": {"sections": [3], "noise_variance": 0.001},
  "steps": 200,
  "inputs": {"generator": {}}
})";
}

/// The design context of ThreeCellsScenarioJson(); `origin` names it in error messages.
inline design::DesignContext ThreeCellsContext(const char* origin) {
  return design::MakeDesignContext(model::ParseScenario(ThreeCellsScenarioJson(), origin));
}

}  // namespace rampart::testing
