// The three-section scenario with an estimation protocol that the protocol, noise-weight
// and baseline tests start from (tests/model/protocol_test.cc, tests/design/noise_weights_test.cc,
// tests/verify/baselines_test.cc): three sections, on-ramp at 2, off-ramp at 3; sensors:
// section 2, on-ramp 1, off-ramp 1. A test patches what it needs. Its two-lane variant is
// the replay and SUMO tests' scenario (tests/verify/replay_test.cc, tests/sumo/sumo_test.cc).
#pragma once

#include <nlohmann/json.hpp>

namespace rampart::testing {

inline nlohmann::json ThreeCellsProtocolScenario() {
  return nlohmann::json::parse(R"({
  "name": "three_cells",
  "network": {"num_sections": 3, "cell_length_m": 200, "time_step_s": 1,
    "free_flow_speed_m_per_s": 25, "congestion_wave_speed_m_per_s": 5,
    "critical_density_veh_per_m": 0.025, "jam_density_veh_per_m": 0.15,
    "on_ramp_sections": [2], "off_ramp_sections": [3]},
  "split_ratio": 0.2,
  "sensors": {"sections": [2], "on_ramps": [1], "off_ramps": [1], "noise_std_veh_per_m": 0.001},
  "initial_state": {"sections_veh_per_m": 0.01},
  "steps": 120, "seed": 3,
  "inputs": {"generator": {"mainline_demand_veh_per_s": 0.3, "on_ramp_demand_veh_per_s": 0.05}},
  "estimation": {"inputs": "measured", "demand_noise_relative": 0.1, "demand_bias_relative": 0.05,
    "split_ratios": "nominal", "split_ratio_variation_relative": 0.2, "capacity_fluctuation_relative": 0.1,
    "process_disturbance_veh_per_m": 0.0002, "measurement_noise_std_veh_per_m": 0.001,
    "sensor_periods_s": [20, 30, 60], "training_seed": 4}
})");
}

/// The protocol scenario with the paper's fundamental diagram, both ramps at section 2 and
/// sensors at sections 1 and 3 and both ramps (five states, four sensors; periods 20, 20, 30
/// and 60 s): the multiplier
/// formulation certifies it on 'uncongested' in a fraction of a second
/// (tests/design/noise_weights_test.cc, tests/verify/observer_tuning_test.cc,
/// tests/cli/tune_observer_test.cc).
inline nlohmann::json ThreeCellsPaperDiagramScenario() {
  nlohmann::json j = ThreeCellsProtocolScenario();
  j["network"].update({{"free_flow_speed_m_per_s", 28.8889}, {"congestion_wave_speed_m_per_s", 6.6667},
                       {"critical_density_veh_per_m", 0.0249}, {"jam_density_veh_per_m", 0.1333},
                       {"off_ramp_sections", {2}}});
  j["split_ratio"] = 0.1;
  j["sensors"]["sections"] = {1, 3};
  j["estimation"]["sensor_periods_s"] = {20, 20, 30, 60};
  return j;
}

/// The same corridor with two lanes per section, no estimation protocol and no initial
/// state, reading noise as a variance (1e-3), and `steps` steps of a steady demand of
/// 0.8 veh/s (2880 veh/h) on the mainline and 0.15 veh/s on the on-ramp.
inline nlohmann::json ThreeCellsTwoLaneScenario(int steps) {
  nlohmann::json j = ThreeCellsProtocolScenario();
  j.erase("estimation");
  j.erase("initial_state");
  j["format_version"] = 1;
  j["network"]["lanes"] = {2, 2, 2};
  j["sensors"].erase("noise_std_veh_per_m");
  j["sensors"]["noise_variance"] = 0.001;
  j["steps"] = steps;
  j["inputs"]["generator"] = {{"mainline_demand_veh_per_s", 0.8}, {"on_ramp_demand_veh_per_s", 0.15}};
  return j;
}

}  // namespace rampart::testing
