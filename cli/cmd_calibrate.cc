// `rampart calibrate`: fit a triangular fundamental diagram to flow-density samples
// and plot it (include/rampart/model/calibration.h, docs/sumo.md "Calibration").
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/io/json.h"
#include "rampart/model/calibration.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"

namespace rampart::cli {
namespace {

struct CalibrateOptions {
  std::string data;
  std::string out;
  std::string scenario;
  double lanes = 1.0;
  double max_density = 0.0;
  int min_samples = 3;
  bool quiet = false;
};

void RunCalibrate(const CalibrateOptions& o, CommandResult& result) {
  const std::filesystem::path out_dir = io::CheckOutputDirectory(o.out, "--out");
  const model::FlowDensitySamples samples = model::ReadFlowDensityCsv(o.data, o.lanes);
  model::TriangularDiagramFit::Options options;
  options.max_density = o.max_density;
  options.min_samples_per_branch = o.min_samples;
  const model::TriangularDiagramFit::Summary summary =
      model::TriangularDiagramFit::Fit(samples.density, samples.flow, options);
  // With --scenario: the same scenario with the fitted diagram (validated by parsing it).
  std::string calibrated;
  if (!o.scenario.empty() && summary.is_success()) {
    // The JSON is checked (limits, duplicate keys), then edited in its own key order; the
    // calibrated scenario is validated below.
    const std::string text = io::ReadFile(o.scenario, io::kDefaultMaxFileBytes, "a readable scenario file");
    io::ParseJson(text, o.scenario);
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(text, nullptr, false);
    if (j.is_discarded() || !j.contains("network"))
      throw InputError(o.scenario, "network", "a scenario JSON object with a network", "something else");
    const model::FundamentalDiagram& fd = summary.diagram;
    j["network"]["free_flow_speed_m_per_s"] = fd.free_flow_speed;
    j["network"]["congestion_wave_speed_m_per_s"] = fd.congestion_wave_speed;
    j["network"]["critical_density_veh_per_m"] = fd.critical_density;
    j["network"]["jam_density_veh_per_m"] = fd.jam_density;
    // A relative input CSV path would break in DIR: make it absolute.
    if (j.contains("inputs") && j["inputs"].contains("csv") && j["inputs"]["csv"].is_string()) {
      const std::filesystem::path csv = j["inputs"]["csv"].get<std::string>();
      if (csv.is_relative())
        j["inputs"]["csv"] = (std::filesystem::absolute(o.scenario).parent_path() / csv).lexically_normal().string();
    }
    calibrated = j.dump(2) + "\n";
    model::ParseScenario(calibrated, o.scenario + " (calibrated)",
                         std::filesystem::absolute(o.scenario).parent_path());
  }
  if (!summary.is_success()) {
    // Data that cannot be fitted: exit 1 and nothing written (no partial outputs).
    std::cerr << "rampart: no fit: " << summary.message << "; nothing written to " << o.out << "\n";
    if (!o.quiet) std::cout << summary.FullReport();
    result.exit_code = kExitFailure;
    return;
  }
  std::string plot_message;
  bool plotted = false;
  model::WriteDirectoryAtomically(out_dir, [&](const std::filesystem::path& dir) {
    if (!calibrated.empty()) model::WriteFileAtomically(dir / "scenario.json", calibrated);
    plotted = model::WriteCalibrationFiles(dir.string(), samples.density, samples.flow, summary,
                                           "Flow-density samples of " +
                                               std::filesystem::path(o.data).filename().string(),
                                           &plot_message);
  });
  if (!plotted) std::cerr << "rampart: warning: " << plot_message << "\n";
  if (!o.quiet) {
    std::cout << summary.FullReport();
    std::cout << "wrote " << o.out << "/{fit.json, samples.dat, fit.gp" << (plotted ? ", fit.png" : "")
              << "}\n";
  }
  result.exit_code = kExitSuccess;
}

}  // namespace

void RegisterCalibrate(CLI::App& app, CommandResult& result) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Fit a triangular fundamental diagram (v_f, w_c, rho_c, rho_m, per lane) to flow-density "
      "samples by least squares with a breakpoint search, and write fit.json (the fitted "
      "parameters with scenario field names, residual statistics), samples.dat, fit.gp and "
      "fit.png (scatter with the fitted diagram) into DIR. Exit 0 on a fit, 1 when the data "
      "cannot be fitted (e.g. no congested samples), 2 on bad input.");
  sub->add_option("--data", options->data,
                  "CSV with density_veh_per_m|density_veh_per_km and flow_veh_per_s|flow_veh_per_h "
                  "columns (docs/file-formats.md)")
      ->required();
  sub->add_option("--out", options->out, "output directory (created, or replaced atomically if rampart wrote it)")
      ->required();
  sub->add_option("--scenario", options->scenario,
                  "also write DIR/scenario.json: this scenario with the fitted diagram (relative input "
                  "CSV paths stay relative to it)");
  sub->add_option("--lanes", options->lanes,
                  "divide densities and flows by this lane count (the diagram is per lane)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-density", options->max_density,
                  "drop samples above this per-lane density [veh/m] (default: keep all)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--min-samples-per-branch", options->min_samples,
                  "samples each branch needs (default 3)")
      ->check(CLI::Range(1, 1000000));
  sub->add_flag("--quiet", options->quiet, "print nothing on success");
  sub->callback([options, &result]() { RunCalibrate(*options, result); });
}

}  // namespace rampart::cli
