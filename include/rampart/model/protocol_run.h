// One run of a scenario's estimation protocol (rampart/model/protocol.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "rampart/model/multirate.h"
#include "rampart/model/profiles.h"
#include "rampart/model/protocol.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"

namespace rampart::model {

/// One run of the protocol.
struct ProtocolRun {
  std::uint64_t seed = 0;
  Simulation truth;               ///< states and true inputs; measurements = C x + w each step
  InputProfile estimator_inputs;  ///< what every estimator is given
  Eigen::MatrixXd readings;       ///< p x (K + 1), causal multi-rate readings, NaN = none
  SensorSchedule schedule;
  Eigen::MatrixXd disturbance;    ///< n x K, d[k] as applied (before the clamp)
  double max_disturbance = 0.0;   ///< max |d|
};

/// The schedule of a scenario's sensors (every step when the protocol gives no periods).
SensorSchedule ScheduleOf(const Scenario& scenario);

/// The scenario with another sensor layout (layout planning, sweeps). A sensor of the
/// scenario's own layout keeps its protocol period; a new site takes the longest period
/// among the scenario's sensors of its kind (sections, on-ramps, off-ramps), or the
/// longest of all when the scenario has none of that kind (docs/decisions.md, "Sensor
/// periods of a new layout"). `json_text` is rewritten to match (sensors and periods), so
/// a gain file designed on the result embeds a scenario whose own sensors are the layout.
/// Throws rampart::InputError for an invalid layout.
Scenario WithSensorLayout(const Scenario& scenario, const SensorLayout& layout);
/// The protocol periods WithSensorLayout gives `layout` (empty when the scenario has none).
std::vector<double> PeriodsOfLayout(const Scenario& scenario, const SensorLayout& layout);

/// Runs the scenario's protocol with `seed`. Without an estimation section (or with
/// `paper_setting`), the paper's run: Simulate(scenario) with that seed, estimator
/// inputs = true inputs, readings[k] = y[k] (used at step k, no aggregation).
ProtocolRun SimulateProtocol(const Scenario& scenario, std::uint64_t seed, bool paper_setting = false);

}  // namespace rampart::model
