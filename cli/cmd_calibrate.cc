// `rampart calibrate`: fit a triangular fundamental diagram to flow-density samples
// and plot it (include/rampart/model/calibration.h, docs/sumo.md "Calibration").
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/model/calibration.h"
#include "rampart/model/output.h"

namespace rampart::cli {
namespace {

struct CalibrateOptions {
  std::string data;
  std::string out;
  double lanes = 1.0;
  double max_density = 0.0;
  int min_samples = 3;
  bool quiet = false;
};

void RunCalibrate(const CalibrateOptions& o, CommandResult& result) {
  const model::FlowDensitySamples samples = model::ReadFlowDensityCsv(o.data, o.lanes);
  model::TriangularDiagramFit::Options options;
  options.max_density = o.max_density;
  options.min_samples_per_branch = o.min_samples;
  const model::TriangularDiagramFit::Summary summary =
      model::TriangularDiagramFit::Fit(samples.density, samples.flow, options);
  std::string plot_message;
  bool plotted = false;
  model::WriteDirectoryAtomically(o.out, [&](const std::filesystem::path& dir) {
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
  result.exit_code = summary.is_success() ? kExitSuccess : kExitFailure;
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
  sub->add_option("--out", options->out, "output directory (created or replaced atomically)")
      ->required();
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
