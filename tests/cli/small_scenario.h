// The small scenario the CLI tests design, simulate and estimate on.
#pragma once

namespace rampart::testing {

// N = 3 sections of 200 m, an on-ramp and an off-ramp at section 2 (n = 5), the
// paper's fundamental diagram, 4 sensors (sections 1 and 3, both ramps), 200 steps.
// `rampart design --formulation multiplier --region uncongested` certifies it in
// about 0.1 s (mu = 0.912 when this test was written).
inline const char* kSmallScenario = R"({
  "format_version": 1,
  "name": "small",
  "network": {
    "num_sections": 3, "cell_length_m": 200, "time_step_s": 1,
    "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
    "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
    "on_ramp_sections": [2], "off_ramp_sections": [2]
  },
  "split_ratio": 0.1,
  "on_ramp_xi_m_per_s": 3.33335,
  "sensors": {"sections": [1, 3], "on_ramps": [1], "off_ramps": [1], "noise_variance": 0.00001},
  "initial_state": {"sections_veh_per_m": 0.012, "on_ramps_veh_per_m": 0.002, "off_ramps_veh_per_m": 0.002},
  "steps": 200,
  "seed": 1,
  "inputs": {"generator": {"mainline_demand_veh_per_s": 0.3, "on_ramp_demand_veh_per_s": 0.05,
    "off_ramp_exit_capacity_veh_per_s": 0.5, "relative_variation": 0.15, "correlation_time_s": 60}}
}
)";

}  // namespace rampart::testing
