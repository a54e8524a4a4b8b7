// `rampart sumo export|run|convert`: the SUMO bridge (include/rampart/sumo/sumo.h,
// docs/sumo.md).
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/sumo.h"
#include "rampart/model/limits.h"

namespace rampart::cli {
namespace {

namespace fs = std::filesystem;

struct SumoCliOptions {
  std::string scenario;
  std::string out;
  std::string sumo_dir;
  std::string sumo = "sumo";
  int steps = -1;
  model::SumoExportOptions export_options;
  long long sumo_seed = 42;
  model::SumoConvertOptions convert_options;
  bool deterministic = false;
  bool quiet = false;
};

model::Scenario LoadFor(const SumoCliOptions& o) {
  model::Scenario s = o.scenario.empty() ? model::DefaultScenario() : model::LoadScenario(o.scenario);
  if (o.steps > 0) {
    model::CheckSteps(o.steps, s.network, s.sensors.NumSensors(), "--steps", "");
    s.steps = o.steps;
  }
  return s;
}

model::SumoExportOptions ExportOptions(const SumoCliOptions& o) {
  model::SumoExportOptions e = o.export_options;
  e.sumo_seed = static_cast<std::uint64_t>(o.sumo_seed);
  e.poisson_arrivals = !o.deterministic;
  return e;
}

void Print(const SumoCliOptions& o, const std::string& text) {
  if (!o.quiet) std::cout << text << "\n";
}

void Warn(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) std::cerr << "rampart: warning: " << w << "\n";
}

void AddCommon(CLI::App* sub, const std::shared_ptr<SumoCliOptions>& o) {
  sub->add_option("--scenario", o->scenario, "scenario JSON (default: the embedded paper case study)");
  sub->add_option("--steps", o->steps, "number of steps (default: the scenario's)")->check(CLI::Range(2, 100000000));
  sub->add_option("--demand-period", o->export_options.demand_period_seconds,
                  "demand is constant over periods of this many seconds (default 60)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--detector-period", o->export_options.detector_period_seconds,
                  "E1 aggregation period in seconds (default 10)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--sumo-seed", o->sumo_seed, "SUMO's random seed (default 42)")->check(CLI::Range(0LL, 2147483647LL));
  sub->add_flag("--deterministic-arrivals", o->deterministic, "evenly spaced departures instead of Poisson arrivals");
  sub->add_option("--netconvert", o->export_options.netconvert, "the netconvert program (default netconvert)");
}

void AddConvert(CLI::App* sub, const std::shared_ptr<SumoCliOptions>& o) {
  sub->add_option("--effective-vehicle-length", o->convert_options.effective_vehicle_length_m,
                  "occupancy to density: rho = occupancy / (100 L) per lane, L in m (default 5)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--jam-spacing", o->convert_options.jam_spacing_m,
                  "a loop reads at most 1 / S veh/m per lane (a standing queue), S in m >= L (default 7.5: "
                  "SUMO's 5 m car and 2.5 m minGap)");
  sub->add_option("--input-period", o->convert_options.input_period_seconds,
                  "measured inputs are averaged over this many seconds (default 10)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--split-period", o->convert_options.split_period_seconds,
                  "split ratios are counted over this many seconds (default 300)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--calibration-period", o->convert_options.calibration_period_seconds,
                  "flow-density samples aggregate this many seconds (default 60)")
      ->check(CLI::PositiveNumber);
}

}  // namespace

void RegisterSumo(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<SumoCliOptions>();
  CLI::App* sumo = app.add_subcommand(
      "sumo", "The SUMO bridge (docs/sumo.md): export a scenario to SUMO, run it, convert SUMO's outputs.");
  sumo->require_subcommand(1);

  CLI::App* ex = sumo->add_subcommand(
      "export",
      "Write a SUMO network (netconvert --ramps.guess true), demand following the scenario's inputs, "
      "E1 loops at the sensors and edgeData output requests into DIR. Exit 0, 1 when netconvert fails, 2 on bad input.");
  AddCommon(ex, o);
  ex->add_option("--out", o->out, "output directory (created, or replaced atomically if rampart wrote it)")->required();
  ex->add_flag("--quiet", o->quiet, "print nothing on success");
  ex->callback([o, &result]() {
    io::CheckOutputDirectory(o->out, "--out");
    const model::Scenario s = LoadFor(*o);
    model::SumoExportSummary summary;
    model::WriteDirectoryAtomically(o->out, [&](const fs::path& dir) { summary = model::ExportSumo(s, dir, ExportOptions(*o)); });
    Warn(summary.warnings);
    summary.directory = o->out;
    Print(*o, summary.BriefReport() + "\nrun: (cd " + o->out + " && sumo -c sim.sumocfg), then rampart sumo convert");
    result.exit_code = kExitSuccess;
  });

  CLI::App* cv = sumo->add_subcommand(
      "convert",
      "Convert the outputs of a SUMO run in --sumo-dir (made by rampart sumo export) into rampart files in DIR: "
      "states.csv (ground truth), measurements.csv, detectors.csv, inputs.csv (no xi columns), flows.csv, fd_samples.csv, "
      "ramp_samples.csv (for rampart calibrate --ramp-data), "
      "scenario.json, summary.json. Exit 0, 2 on bad or missing SUMO output.");
  cv->add_option("--sumo-dir", o->sumo_dir, "directory of the SUMO run")->required()->check(CLI::ExistingDirectory);
  cv->add_option("--out", o->out, "output directory (created, or replaced atomically if rampart wrote it)")->required();
  AddConvert(cv, o);
  cv->add_flag("--quiet", o->quiet, "print nothing on success");
  cv->callback([o, &result]() {
    io::CheckOutputDirectory(o->out, "--out");
    model::SumoConvertSummary summary;
    model::WriteDirectoryAtomically(o->out, [&](const fs::path& dir) {
      summary = model::ConvertSumoOutputs(o->sumo_dir, dir, o->convert_options);
    });
    Warn(summary.warnings);
    Print(*o, summary.BriefReport());
    result.exit_code = kExitSuccess;
  });

  CLI::App* run = sumo->add_subcommand(
      "run",
      "Export, run sumo and convert: DIR/sumo holds the SUMO files and outputs, DIR the rampart files. "
      "Exit 0, 1 when netconvert or sumo is missing or fails, 2 on bad input.");
  AddCommon(run, o);
  AddConvert(run, o);
  run->add_option("--sumo", o->sumo, "the sumo program (default sumo)");
  run->add_option("--out", o->out, "output directory (created, or replaced atomically if rampart wrote it)")->required();
  run->add_flag("--quiet", o->quiet, "print nothing on success");
  run->callback([o, &result]() {
    io::CheckOutputDirectory(o->out, "--out");
    const model::Scenario s = LoadFor(*o);
    model::SumoExportSummary ex_summary;
    model::SumoConvertSummary cv_summary;
    model::WriteDirectoryAtomically(o->out, [&](const fs::path& dir) {
      fs::create_directory(dir / "sumo");
      ex_summary = model::ExportSumo(s, dir / "sumo", ExportOptions(*o));
      std::string message;
      if (!model::RunSumo(dir / "sumo", o->sumo, &message)) throw std::runtime_error(message);
      cv_summary = model::ConvertSumoOutputs(dir / "sumo", dir, o->convert_options);
    });
    Warn(cv_summary.warnings);
    Print(*o, cv_summary.BriefReport());
    result.exit_code = kExitSuccess;
  });
}

}  // namespace rampart::cli
