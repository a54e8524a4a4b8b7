// Simulation runs and their output files (simulator.h).
#include "rampart/model/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/output.h"

namespace rampart::model {

Simulation Simulate(const ActmModel& model, const InputProfile& inputs,
                    const Eigen::Ref<const Eigen::VectorXd>& x0, MeasurementModel* sensors) {
  const Network& net = model.network();
  const int n = model.num_states();
  const int steps = inputs.NumSteps();
  inputs.Validate(net, "input profile");
  if (x0.size() != n)
    throw InputError("simulation", "initial_state", fmt::format("{} densities", n),
                     std::to_string(x0.size()));
  Simulation sim;
  sim.inputs = inputs;
  sim.states.resize(n, steps + 1);
  sim.states.col(0) = x0;
  sim.boundary_inflow.resize(steps);
  sim.boundary_outflow.resize(steps);
  const int p = sensors ? sensors->num_sensors() : 0;
  sim.measurements.resize(p, steps + 1);
  sim.noise.resize(p, steps + 1);
  StepInputs step;
  step.u.resize(inputs.u.rows());
  step.beta.resize(inputs.beta.rows());
  step.xi.resize(inputs.xi.rows());
  const int origins = 1 + net.NumOnRamps();
  const double T = net.time_step;
  Eigen::VectorXd delivered(origins);
  if (net.upstream_queue) sim.queues = Eigen::MatrixXd::Zero(origins, steps + 1);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    step.u = inputs.u.col(k);
    step.beta = inputs.beta.col(k);
    step.xi = inputs.xi.col(k);
    if (net.upstream_queue) {
      // Demand plus what waits: f + Q / T; what is not delivered stays in Q.
      step.u[0] += sim.queues(0, k) / T;
      for (int j = 1; j < origins; ++j) step.u[1 + j] += sim.queues(j, k) / T;
      model.OriginFlows(sim.states.col(k), step, delivered);
      sim.queues(0, k + 1) = std::max(0.0, T * (step.u[0] - delivered[0]));
      for (int j = 1; j < origins; ++j)
        sim.queues(j, k + 1) = std::max(0.0, T * (step.u[1 + j] - delivered[j]));
      sim.inputs.u.col(k) = step.u;  // what the step saw, so inputs.csv replays the run
    }
    model.Step(sim.states.col(k), step, sim.states.col(k + 1), &sim.boundary_inflow[k],
               &sim.boundary_outflow[k]);
  }
  sim.wall_time_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (sensors)
    for (int k = 0; k <= steps; ++k)
      sensors->Measure(sim.states.col(k), sim.measurements.col(k), sim.noise.col(k));
  return sim;
}

Simulation Simulate(const Scenario& scenario) {
  const ActmModel model(scenario.network);
  const InputProfile profile = scenario.BuildInputProfile();
  MeasurementModel sensors = scenario.BuildMeasurementModel();
  return Simulate(model, profile, scenario.initial_state, &sensors);
}

SimulationSummary Summarize(const Scenario& scenario, const Simulation& sim) {
  const Network& net = scenario.network;
  SimulationSummary s;
  s.scenario_name = scenario.name;
  s.num_sections = net.num_sections;
  s.num_states = net.NumStates();
  s.num_inputs = net.NumInputs();
  s.num_sensors = static_cast<int>(sim.measurements.rows());
  s.steps = sim.NumSteps();
  s.seed = scenario.seed;
  s.time_step_seconds = net.time_step;
  s.vehicles_initial = net.Vehicles(sim.states.col(0));
  s.vehicles_final = net.Vehicles(sim.states.col(s.steps));
  if (sim.queues.size() > 0) s.vehicles_queued_final = sim.queues.col(s.steps).sum();
  double net_flow = 0.0;
  for (int k = 0; k < s.steps; ++k)
    net_flow += net.time_step * (sim.boundary_inflow[k] - sim.boundary_outflow[k]);
  s.vehicles_in = net.time_step * sim.boundary_inflow.sum();
  s.vehicles_out = net.time_step * sim.boundary_outflow.sum();
  const double scale = std::max({s.vehicles_initial, s.vehicles_final, s.vehicles_in});
  s.conservation_relative_error =
      scale > 0 ? std::abs(s.vehicles_final - s.vehicles_initial - net_flow) / scale : 0.0;
  s.max_density_veh_per_m = sim.states.size() ? sim.states.maxCoeff() : 0.0;
  s.first_congested_seconds.assign(net.num_sections, -1.0);
  for (int k = 0; k <= s.steps; ++k) {
    bool any = false;
    for (int i = 0; i < net.num_sections; ++i) {
      if (sim.states(i, k) > net.CriticalDensity(i)) {
        any = true;
        if (s.first_congested_seconds[i] < 0) s.first_congested_seconds[i] = k * net.time_step;
      }
    }
    if (any) ++s.congested_steps;
  }
  for (double t : s.first_congested_seconds)
    if (t >= 0) ++s.sections_ever_congested;
  s.wall_time_seconds = sim.wall_time_seconds;
  s.warnings = scenario.warnings;
  return s;
}

std::string SimulationSummary::BriefReport() const {
  return fmt::format(
      "{}: {} steps of {} s, n = {} states, p = {} sensors; {} sections congested at some "
      "time, {} of {} time steps with a congested section; vehicle conservation error {:.2e} "
      "(relative); "
      "{:.3f} ms in the model",
      scenario_name, steps, time_step_seconds, num_states, num_sensors, sections_ever_congested,
      congested_steps, steps + 1, conservation_relative_error, 1e3 * wall_time_seconds);
}

std::string SimulationSummary::FullReport() const {
  std::string out = BriefReport() + "\n";
  out += fmt::format("  vehicles: {:.3f} at start, {:.3f} at end; {:.3f} entered, {:.3f} left\n",
                     vehicles_initial, vehicles_final, vehicles_in, vehicles_out);
  out += fmt::format("  max density {:.4f} veh/m\n", max_density_veh_per_m);
  out += "  first congested (s) per section:";
  for (size_t i = 0; i < first_congested_seconds.size(); ++i)
    out += first_congested_seconds[i] < 0 ? std::string(" never")
                                          : fmt::format(" {:.0f}", first_congested_seconds[i]);
  out += "\n";
  if (!warnings.empty()) out += fmt::format("  {} warning(s), see summary.json\n", warnings.size());
  return out;
}

std::vector<std::string> StateColumnNames(const Network& network) {
  std::vector<std::string> c = {"step", "time_s"};
  for (int i = 0; i < network.num_sections; ++i) c.push_back(fmt::format("rho_{}", i + 1));
  for (int j = 0; j < network.NumOnRamps(); ++j) c.push_back(fmt::format("rhohat_{}", j + 1));
  for (int l = 0; l < network.NumOffRamps(); ++l) c.push_back(fmt::format("rhocheck_{}", l + 1));
  return c;
}

std::vector<std::string> SensorColumnNames(const Network& network, const SensorLayout& layout) {
  std::vector<std::string> c = {"step", "time_s"};
  int k = 0;
  for (int i : layout.sections) c.push_back(fmt::format("y{}_section_{}", ++k, i + 1));
  for (int j : layout.on_ramps) c.push_back(fmt::format("y{}_on_ramp_{}", ++k, j + 1));
  for (int l : layout.off_ramps) c.push_back(fmt::format("y{}_off_ramp_{}", ++k, l + 1));
  return c;
}

namespace {

std::string MatrixCsv(const std::vector<std::string>& header, const Eigen::MatrixXd& columns,
                      double time_step) {
  std::string out;
  for (size_t c = 0; c < header.size(); ++c) out += (c ? "," : "") + header[c];
  out += '\n';
  for (int k = 0; k < columns.cols(); ++k) {
    out += fmt::format("{},{:.17g}", k, k * time_step);
    for (int r = 0; r < columns.rows(); ++r) out += fmt::format(",{:.17g}", columns(r, k));
    out += '\n';
  }
  return out;
}

}  // namespace

std::string SummaryJson(const Scenario& scenario, const SimulationSummary& s) {
  nlohmann::ordered_json j;
  j["format"] = "rampart-simulation-summary";
  j["format_version"] = 1;
  j["scenario"] = {{"name", s.scenario_name}, {"source", scenario.source}};
  j["steps"] = s.steps;
  j["time_step_s"] = s.time_step_seconds;
  j["seed"] = s.seed;
  j["num_sections"] = s.num_sections;
  j["num_states"] = s.num_states;
  j["num_inputs"] = s.num_inputs;
  j["num_sensors"] = s.num_sensors;
  j["input_source"] = ToString(scenario.input_source);
  j["noise_variance"] = scenario.noise_variance;
  j["vehicles_initial"] = s.vehicles_initial;
  j["vehicles_final"] = s.vehicles_final;
  j["vehicles_entered"] = s.vehicles_in;
  j["vehicles_left"] = s.vehicles_out;
  if (scenario.network.upstream_queue) j["vehicles_queued_final"] = s.vehicles_queued_final;
  j["conservation_relative_error"] = s.conservation_relative_error;
  j["max_density_veh_per_m"] = s.max_density_veh_per_m;
  j["congested_steps"] = s.congested_steps;
  j["sections_ever_congested"] = s.sections_ever_congested;
  nlohmann::ordered_json first = nlohmann::ordered_json::array();
  for (double t : s.first_congested_seconds)
    first.push_back(t < 0 ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(t));
  j["first_congested_s_per_section"] = first;
  j["model_wall_time_s"] = s.wall_time_seconds;
  j["warnings"] = s.warnings;
  j["files"] = {"states.csv", "inputs.csv", "measurements.csv", "summary.json"};
  return j.dump(2) + "\n";
}

void WriteSimulationFiles(const std::filesystem::path& dir, const Scenario& scenario,
                          const Simulation& sim) {
  const Network& net = scenario.network;
  WriteFileAtomically(dir / "states.csv",
                      MatrixCsv(StateColumnNames(net), sim.states, net.time_step));
  WriteFileAtomically(dir / "inputs.csv", InputProfileToCsv(net, sim.inputs));
  WriteFileAtomically(dir / "measurements.csv", MatrixCsv(SensorColumnNames(net, scenario.sensors),
                                                          sim.measurements, net.time_step));
  WriteFileAtomically(dir / "summary.json", SummaryJson(scenario, Summarize(scenario, sim)));
}

}  // namespace rampart::model
