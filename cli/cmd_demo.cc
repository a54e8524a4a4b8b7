// `rampart demo`: the paper case study end to end, as a list of steps. Each later
// issue adds its steps to DemoSteps() (design, certification, verification, ...).
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "demo_study.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"

namespace rampart::cli {
namespace {

/// What the steps share. A step reads what earlier steps left here and adds its own.
struct DemoContext {
  model::Scenario scenario;
  std::optional<model::Simulation> simulation;
  /// Where files go (a temporary directory renamed to --out at the end), or empty
  /// when --out was not given: then steps only print.
  std::filesystem::path out_dir;
  std::ostream* log = &std::cout;
  int exit_code = kExitSuccess;
  /// The numerical study's results (issue 5 steps, cli/demo_study.h).
  StudyState study;
};

struct DemoStep {
  std::string title;
  std::function<void(DemoContext&)> run;
};

void DescribeScenario(DemoContext& c) {
  const model::Scenario& s = c.scenario;
  const model::Network& n = s.network;
  std::ostream& out = *c.log;
  out << fmt::format("  {} ({})\n", s.name, s.source);
  out << fmt::format(
      "  N = {} sections of {} m, {} on-ramps, {} off-ramps: n = {} states, m = {} inputs\n",
      n.num_sections, n.cell_length, n.NumOnRamps(), n.NumOffRamps(), n.NumStates(),
      n.NumInputs());
  out << fmt::format(
      "  v_f = {} m/s, w_c = {} m/s, rho_c = {} veh/m, rho_m = {} veh/m, T = {} s, "
      "CFL v_f T / l = {:.3f}\n",
      n.fd.free_flow_speed, n.fd.congestion_wave_speed, n.fd.critical_density, n.fd.jam_density,
      n.time_step, n.fd.free_flow_speed * n.time_step / n.cell_length);
  std::string sensors;
  for (int k = 0; k < s.sensors.NumSensors(); ++k)
    sensors += (k ? ", " : "") + n.StateName(s.sensors.StateIndices(n)[k]);
  out << fmt::format("  p = {} sensors: {}\n", s.sensors.NumSensors(), sensors);
  out << fmt::format("  noise variance r = {}, split ratio beta = {}, xi = {} m/s, k_f = {} steps\n",
                     s.noise_variance, s.split_ratio.size() ? s.split_ratio[0] : 0.0,
                     s.xi.size() ? s.xi[0] : 0.0, s.steps);
  for (const auto& w : s.warnings) std::cerr << "rampart: warning: " << w << "\n";
}

void RunSimulation(DemoContext& c) {
  c.simulation = model::Simulate(c.scenario);
  const model::SimulationSummary sum = model::Summarize(c.scenario, *c.simulation);
  std::ostream& out = *c.log;
  out << "  " << sum.BriefReport() << "\n";
  // Describe the congestion wave: where it started and how it travelled upstream.
  int origin = -1;
  for (int i = 0; i < c.scenario.network.num_sections; ++i)
    if (sum.first_congested_seconds[i] >= 0 &&
        (origin < 0 || sum.first_congested_seconds[i] < sum.first_congested_seconds[origin]))
      origin = i;
  if (origin >= 0) {
    out << fmt::format("  congestion first appears in section {} at t = {:.0f} s;", origin + 1,
                       sum.first_congested_seconds[origin]);
    int farthest = origin;
    for (int i = origin - 1; i >= 0 && sum.first_congested_seconds[i] >= 0; --i) farthest = i;
    if (farthest < origin)
      out << fmt::format(" the queue spills back to section {} by t = {:.0f} s ({:.1f} m/s upstream)",
                         farthest + 1, sum.first_congested_seconds[farthest],
                         (origin - farthest) * c.scenario.network.cell_length /
                             std::max(1.0, sum.first_congested_seconds[farthest] -
                                               sum.first_congested_seconds[origin]));
    out << "\n";
  } else {
    out << "  free flow throughout (no section above critical density)\n";
  }
  if (!c.out_dir.empty()) {
    const std::filesystem::path dir = c.out_dir / "simulation";
    std::filesystem::create_directory(dir);
    model::WriteSimulationFiles(dir, c.scenario, *c.simulation);
    out << "  wrote simulation/{states.csv, inputs.csv, measurements.csv, summary.json}\n";
  }
}

/// The demo, in order. Add a step by appending {title, function}.
std::vector<DemoStep> DemoSteps() {
  return {
      {"The paper case study (embedded default scenario)", DescribeScenario},
      {"Simulate the ACTM with ramps (paper section II)", RunSimulation},
      // The numerical study (issue 5, cli/demo_study.cc).
      {"Lipschitz constant of f on the full box versus the paper's gamma = 0.5",
       [](DemoContext& c) { StudyLipschitz(c.study, c.scenario, {c.out_dir, c.log}); }},
      {"Observer design: the paper's problem (refuted) and a certified design (Theorem 1)",
       [](DemoContext& c) { StudyDesign(c.study, c.scenario, {c.out_dir, c.log}); }},
      {"Randomized L-infinity verification of the certificate",
       [](DemoContext& c) { StudyVerify(c.study, c.scenario, {c.out_dir, c.log}); }},
      {"Estimation under the honest protocol: the observer against the baselines (replaces Table II)",
       [](DemoContext& c) { StudyEstimation(c.study, c.scenario, {c.out_dir, c.log}); }},
      {"Paper reproduction, Table II setting (labelled; for the figures below)",
       [](DemoContext& c) { StudyCompare(c.study, c.scenario, *c.simulation, {c.out_dir, c.log}); }},
      {"Figures (paper Fig. 2, 3, 4 and a time-space diagram)",
       [](DemoContext& c) { StudyFigures(c.study, c.scenario, *c.simulation, {c.out_dir, c.log}); }},
      {"Summary",
       [](DemoContext& c) {
         StudySummary(c.study, {c.out_dir, c.log});
         c.exit_code = std::max(c.exit_code, c.study.exit_code);
       }},
  };
}

struct DemoOptions {
  std::string out;
};

void RunDemo(const DemoOptions& o, CommandResult& result) {
  DemoContext context;
  context.scenario = model::DefaultScenario();
  const std::vector<DemoStep> steps = DemoSteps();
  auto run_all = [&]() {
    for (size_t k = 0; k < steps.size(); ++k) {
      std::cout << fmt::format("[{}/{}] {}\n", k + 1, steps.size(), steps[k].title);
      steps[k].run(context);
    }
  };
  if (o.out.empty()) {
    run_all();
  } else {
    model::WriteDirectoryAtomically(o.out, [&](const std::filesystem::path& dir) {
      context.out_dir = dir;
      run_all();
    });
    std::cout << "outputs in " << o.out << "\n";
  }
  result.exit_code = context.exit_code;
}

}  // namespace

void RegisterDemo(CLI::App& app, CommandResult& result) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand(
      "demo",
      "Run the paper case study end to end on the embedded default scenario and print what "
      "each step did. With --out DIR, every step also writes its files under DIR.");
  sub->add_option("--out", options->out, "output directory (created or replaced atomically)");
  sub->callback([options, &result]() { RunDemo(*options, result); });
}

}  // namespace rampart::cli
