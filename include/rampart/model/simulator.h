// Simulation of a scenario: states, inputs and measurements over K steps, and the
// files `rampart simulate` writes (docs/file-formats.md, "Simulation outputs").
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/model/sensors.h"

namespace rampart::model {

/// One run. Time k is k T seconds; x[k+1] = F(x[k], u[k]); y[k] = C x[k] + w[k].
struct Simulation {
  Eigen::MatrixXd states;            ///< n x (K+1), column k = x[k] [veh/m]
  /// K steps, column k = u[k], beta[k], xi[k]; with an upstream queue, u[k] holds the
  /// demand the step saw (f + Q / T), so a replay of these inputs repeats the run.
  InputProfile inputs;
  Eigen::MatrixXd measurements;      ///< p x (K+1), column k = y[k] [veh/m]
  Eigen::MatrixXd noise;             ///< p x (K+1), column k = w[k] [veh/m]
  Eigen::VectorXd boundary_inflow;   ///< size K: q_0 + sum rhat of step k [veh/s]
  Eigen::VectorXd boundary_outflow;  ///< size K: q_N + sum scheck of step k [veh/s]
  /// Vehicles waiting to enter, (1 + NI) x (K+1): row 0 at the mainline entry, row 1 + j
  /// at on-ramp j; empty (0 x 0) unless the network has `upstream_queue`.
  Eigen::MatrixXd queues;
  double wall_time_seconds = 0.0;    ///< time spent in the model steps

  int NumSteps() const { return static_cast<int>(states.cols()) - 1; }
};

/// Runs the model from x0 over the profile, measuring with `sensors` (may be null:
/// no measurements). With `network.upstream_queue` each origin (f_in, fhat_j) has a
/// queue Q: the step sees the demand f + Q / T and Q+ = Q + T (f - delivered), so demand
/// above supply waits (docs/model.md, "Upstream queue"). Throws rampart::InputError on
/// bad sizes or inputs.
Simulation Simulate(const ActmModel& model, const InputProfile& inputs,
                    const Eigen::Ref<const Eigen::VectorXd>& x0, MeasurementModel* sensors);
/// Runs a scenario (its steps, seed, inputs, sensors and initial state).
Simulation Simulate(const Scenario& scenario);

/// Facts about a run, for summary.json and the command line.
struct SimulationSummary {
  std::string scenario_name;
  int num_sections = 0, num_states = 0, num_inputs = 0, num_sensors = 0, steps = 0;
  std::uint64_t seed = 0;
  double time_step_seconds = 0.0;
  /// |l sum(x[K]) - l sum(x[0]) - T sum_k (inflow[k] - outflow[k])| / max(vehicles, throughput).
  double conservation_relative_error = 0.0;
  double vehicles_initial = 0.0, vehicles_final = 0.0;  ///< l sum(x) over all cells
  double vehicles_in = 0.0, vehicles_out = 0.0;         ///< T sum of boundary in/outflows
  /// Vehicles waiting in the upstream queues at the end (0 without `upstream_queue`).
  double vehicles_queued_final = 0.0;
  double max_density_veh_per_m = 0.0;
  /// Steps (of K+1 states) with at least one section above its critical density.
  int congested_steps = 0;
  /// Per section (size N): first time [s] above critical density, -1 if never.
  std::vector<double> first_congested_seconds;
  int sections_ever_congested = 0;
  double wall_time_seconds = 0.0;
  std::vector<std::string> warnings;

  std::string BriefReport() const;
  std::string FullReport() const;
};
SimulationSummary Summarize(const Scenario& scenario, const Simulation& simulation);

/// Column headers (1-based): "time_s", "rho_1".."rho_N", "rhohat_1".., "rhocheck_1".. .
std::vector<std::string> StateColumnNames(const Network& network);
/// "y1_section_2", ... one per sensor.
std::vector<std::string> SensorColumnNames(const Network& network, const SensorLayout& layout);

/// Writes states.csv, inputs.csv, measurements.csv and summary.json into `dir`
/// (an existing directory; use WriteDirectoryAtomically for all-or-nothing output).
void WriteSimulationFiles(const std::filesystem::path& dir, const Scenario& scenario,
                          const Simulation& simulation);
/// summary.json text.
std::string SummaryJson(const Scenario& scenario, const SimulationSummary& summary);

}  // namespace rampart::model
