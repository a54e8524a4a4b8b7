// `rampart simulate`: run a scenario and write true densities, inputs,
// measurements and a JSON summary (docs/file-formats.md, "Simulation outputs").
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/model/limits.h"

namespace rampart::cli {
namespace {

struct SimulateOptions {
  std::string scenario;  // empty: the embedded paper case study
  int steps = -1;        // -1: the scenario's
  long long seed = -1;   // -1: the scenario's
  std::string out;
  bool quiet = false;
};

void RunSimulate(const SimulateOptions& o, CommandResult& result) {
  // Everything that can fail on bad input happens before the output directory is
  // created, and the directory is written atomically (io/file.h).
  io::CheckOutputDirectory(o.out, "--out");
  model::Scenario scenario =
      o.scenario.empty() ? model::DefaultScenario() : model::LoadScenario(o.scenario);
  for (const std::string& w : scenario.warnings) std::cerr << "rampart: warning: " << w << "\n";
  if (o.steps >= 0) {
    if (o.steps < 1)
      throw InputError("--steps", "", "a number of steps >= 1", std::to_string(o.steps));
    model::CheckSteps(o.steps, scenario.network, scenario.sensors.NumSensors(), "--steps", "");
    scenario.steps = o.steps;
  }
  if (o.seed >= 0) scenario.seed = static_cast<std::uint64_t>(o.seed);
  const model::Simulation sim = model::Simulate(scenario);
  const model::SimulationSummary summary = model::Summarize(scenario, sim);
  model::WriteDirectoryAtomically(o.out, [&](const std::filesystem::path& dir) {
    model::WriteSimulationFiles(dir, scenario, sim);
  });
  if (!o.quiet) {
    std::cout << summary.FullReport();
    std::cout << "wrote " << o.out << "/{states.csv, inputs.csv, measurements.csv, summary.json}\n";
  }
  result.exit_code = kExitSuccess;
}

}  // namespace

void RegisterSimulate(CLI::App& app, CommandResult& result) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Simulate a scenario with the ACTM (paper section II) and write states.csv (true "
      "densities), inputs.csv, measurements.csv (y = C x + w) and summary.json into DIR. "
      "Without --scenario the embedded paper case study is used. Exit 0 on success, 2 on bad "
      "input (nothing is written then).");
  sub->add_option("--scenario", options->scenario, "scenario JSON file (docs/file-formats.md)");
  sub->add_option("--steps", options->steps, "number of steps K (default: the scenario's)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--seed", options->seed,
                  "seed of the input generator and the measurement noise (default: the scenario's)")
      ->check(CLI::Range(0LL, 9223372036854775807LL));
  sub->add_option("--out", options->out, "output directory (created, or replaced atomically if rampart wrote it)")
      ->required();
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  sub->callback([options, &result]() { RunSimulate(*options, result); });
}

}  // namespace rampart::cli
