// `rampart scenario corridor`: write a corridor scenario of any size
// (docs/model.md, "Corridor scenarios"; rampart/model/corridor.h).
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <string>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/model/corridor.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"

namespace rampart::cli {
namespace {

struct CorridorOptions {
  std::string preset;  // empty or "paper"
  int sections = 10;
  int ramp_every = 1;
  int sensor_every = 3;
  std::string ramp_sensors = "all";
  int lanes = 1;
  int lane_drop = 0;
  int steps = 3000;
  long long seed = 1;
  double split_ratio = 0.1;
  std::string name;
  std::string out;
  bool quiet = false;
};

void RunCorridor(const CorridorOptions& o, CLI::App* sub, CommandResult& result) {
  model::CorridorSpec spec;
  if (!o.preset.empty()) {
    if (o.preset != "paper")
      throw InputError("--preset", "", "paper", "'" + o.preset + "'");
    for (const char* option : {"--sections", "--ramp-every", "--sensor-every", "--ramp-sensors",
                               "--lanes", "--lane-drop"})
      if (sub->count(option) > 0)
        throw InputError(option, "", "no layout option with --preset paper (the preset is the "
                                     "paper's layout)");
    spec = model::PaperCorridorSpec();
  } else {
    spec.num_sections = o.sections;
    spec.ramp_every = o.ramp_every;
    spec.sensor_every = o.sensor_every;
    spec.ramp_sensors = model::ParseRampSensors(o.ramp_sensors, "--ramp-sensors");
    spec.lanes = o.lanes;
    spec.lane_drop_section = o.lane_drop;
    spec.name = "corridor_" + std::to_string(o.sections);
  }
  if (!o.name.empty()) spec.name = o.name;
  spec.steps = o.steps;
  spec.seed = static_cast<std::uint64_t>(o.seed);
  spec.split_ratio = o.split_ratio;
  // Generated and parsed back before anything is written: a bad spec leaves no file.
  const std::string text = model::CorridorScenarioJson(spec);
  const model::Scenario scenario = model::ParseScenario(text, o.out);
  model::WriteFileAtomically(o.out, text);
  if (!o.quiet) {
    const model::Network& n = scenario.network;
    std::cout << "wrote " << o.out << ": N = " << n.num_sections << " sections, "
              << n.NumOnRamps() << " on-ramps, " << n.NumOffRamps()
              << " off-ramps, n = " << n.NumStates() << " states, p = "
              << scenario.sensors.NumSensors() << " sensors, " << scenario.steps << " steps\n";
    for (const std::string& w : scenario.warnings) std::cout << "note: " << w << "\n";
  }
  result.exit_code = kExitSuccess;
}

}  // namespace

void RegisterScenario(CLI::App& app, CommandResult& result) {
  CLI::App* scenario = app.add_subcommand(
      "scenario", "Write scenario files (docs/file-formats.md, \"Scenario file\").");
  scenario->require_subcommand(1);
  auto o = std::make_shared<CorridorOptions>();
  CLI::App* sub = scenario->add_subcommand(
      "corridor",
      "Write a corridor scenario: N sections of 200 m, an on- and an off-ramp every K sections, "
      "section sensors every S sections and at section N, ramp sensors, an optional lane drop, "
      "demand varying around its mean (AR(1), 15 %), an exit bottleneck (capacity 0.25 veh/s "
      "per lane over 23-37 % of the horizon) and a demand peak (x1.5 over 67-83 %). "
      "--preset paper writes the paper's case study layout. Exit 0 on success, 2 on bad input "
      "(nothing is written then).");
  sub->add_option("--preset", o->preset, "a named layout: paper (N = 10, 13 sensors)");
  sub->add_option("--sections", o->sections, "number of sections N")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--ramp-every", o->ramp_every,
                  "an on-ramp and an off-ramp at sections K, 2K, ... (0: no ramps)")
      ->check(CLI::Range(0, 100000));
  sub->add_option("--sensor-every", o->sensor_every,
                  "section sensors at sections S, 2S, ... and N")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--ramp-sensors", o->ramp_sensors,
                  "which ramps are measured: all, alternate, on-ramps, none (default all)");
  sub->add_option("--lanes", o->lanes, "lanes per section (default 1)")->check(CLI::Range(1, 10));
  sub->add_option("--lane-drop", o->lane_drop,
                  "first section with one lane fewer (a lane-drop bottleneck; needs --lanes >= 2)")
      ->check(CLI::Range(2, 100000));
  sub->add_option("--steps", o->steps, "steps of the horizon (default 3000)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--seed", o->seed, "seed of the input generator and the noise (default 1)")
      ->check(CLI::Range(0LL, 9223372036854775807LL));
  sub->add_option("--split-ratio", o->split_ratio, "split ratio of every off-ramp (default 0.1)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--name", o->name, "scenario name (default corridor_N)");
  sub->add_option("--out", o->out, "scenario JSON file to write (atomically)")->required();
  sub->add_flag("--quiet", o->quiet, "print nothing on success");
  sub->callback([o, sub, &result]() { RunCorridor(*o, sub, result); });
}

}  // namespace rampart::cli
