// `rampart calibrate`: fit a triangular fundamental diagram to flow-density samples
// and plot it (include/rampart/model/calibration.h, docs/sumo.md "Calibration").
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/io/json.h"
#include "rampart/model/calibration.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/run_diagram.h"

namespace rampart::cli {
namespace {

struct CalibrateOptions {
  std::string data;
  std::string out;
  std::string scenario;
  std::string ramp_data;
  double lanes = 1.0;
  double max_density = 0.0;
  int min_samples = 3;
  bool quiet = false;
};

// The merge shares of --ramp-data for the calibrated scenario `parsed` (its diagram and
// lanes), written into `j` as on_ramp_xi_m_per_s: a calibrated ramp's xi, the others keep
// the scenario's value (its own or the default w_c / 2 of the fitted diagram).
std::vector<model::RunDiagramCalibration::MergeShare> CalibrateMergeShares(const CalibrateOptions& o,
                                                                         const model::Scenario& parsed,
                                                                         nlohmann::ordered_json& j) {
  const std::vector<model::RunDiagramCalibration::MergeShare> shares =
      model::CalibrateMergeSharesCsv(o.ramp_data, parsed.network, {});
  std::vector<double> xi(parsed.xi.data(), parsed.xi.data() + parsed.xi.size());
  for (size_t r = 0; r < shares.size(); ++r)
    if (shares[r].calibrated) xi[r] = shares[r].xi_m_per_s;
  if (!xi.empty()) j["on_ramp_xi_m_per_s"] = xi;
  return shares;
}

// fit.json's merge_shares (docs/file-formats.md, "Calibration outputs").
nlohmann::ordered_json MergeSharesJson(const std::vector<model::RunDiagramCalibration::MergeShare>& shares,
                                       const model::Scenario& scenario) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (size_t r = 0; r < shares.size(); ++r)
    a.push_back({{"on_ramp", r + 1},
                 {"section", scenario.network.on_ramp_sections[r] + 1},
                 {"xi_m_per_s", scenario.xi[static_cast<Eigen::Index>(r)]},
                 {"source", shares[r].calibrated ? "calibrated" : "scenario"},
                 {"queued_windows", shares[r].num_queued},
                 {"rule", shares[r].source}});
  return a;
}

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
  std::vector<model::RunDiagramCalibration::MergeShare> shares;
  nlohmann::ordered_json shares_json;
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
    const std::filesystem::path base = std::filesystem::absolute(o.scenario).parent_path();
    calibrated = j.dump(2) + "\n";
    const model::Scenario parsed = model::ParseScenario(calibrated, o.scenario + " (calibrated)", base);
    if (!o.ramp_data.empty()) {
      shares = CalibrateMergeShares(o, parsed, j);
      calibrated = j.dump(2) + "\n";
      shares_json = MergeSharesJson(shares, model::ParseScenario(calibrated, o.scenario + " (calibrated)", base));
    }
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
    if (!shares_json.is_null()) {
      nlohmann::ordered_json fit = nlohmann::ordered_json::parse(model::CalibrationJson(summary));
      fit["merge_shares"] = shares_json;
      model::WriteFileAtomically(dir / "fit.json", fit.dump(2) + "\n");
    }
  });
  if (!plotted) std::cerr << "rampart: warning: " << plot_message << "\n";
  if (!o.quiet) {
    std::cout << summary.FullReport();
    for (const auto& m : shares_json)
      std::cout << fmt::format("merge share of on-ramp {} (section {}): xi = {:.3f} m/s ({}: {})\n",
                               m["on_ramp"].get<int>(), m["section"].get<int>(), m["xi_m_per_s"].get<double>(),
                               m["source"].get<std::string>(), m["rule"].get<std::string>());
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
  CLI::Option* scenario_option = sub->add_option("--scenario", options->scenario,
                  "also write DIR/scenario.json: this scenario with the fitted diagram (relative input "
                  "CSV paths stay relative to it)");
  sub->add_option("--ramp-data", options->ramp_data,
                  "also fit each on-ramp's merge share xi from these ramp samples (rampart sumo convert's "
                  "ramp_samples.csv) with the fitted diagram, into DIR/scenario.json's on_ramp_xi_m_per_s "
                  "and fit.json's merge_shares; a ramp that never queued keeps the scenario's xi (needs --scenario)")
      ->needs(scenario_option);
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
