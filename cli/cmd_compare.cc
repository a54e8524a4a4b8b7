// `rampart compare`: the observer against the baselines on a training and a test run of
// the scenario's estimation protocol (docs/verification.md, "Estimation study"); with
// --table-two, the paper's Table II with our numbers beside it ("Comparison").
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/compare.h"
#include "rampart/verify/estimation_study.h"
#include "verify_cli.h"

namespace rampart::cli {
namespace {

struct CompareCliOptions {
  std::string scenario;
  std::string gains;
  long long seed = -1;
  std::string json;
  std::string protocol = "scenario";
  std::string paper_noise = "variance";
  std::string figures;
  std::vector<std::string> estimators;
  bool projection = false;
  bool table_two = false;
  verify::CompareOptions compare;
};

// The study (default): training and test runs, every estimator.
void RunStudy(const CompareCliOptions& o, model::Scenario scenario, const design::GainFile& gains,
              CommandResult& result) {
  verify::EstimationStudyOptions so;
  so.paper_setting = o.protocol == "paper";
  if (so.paper_setting && o.paper_noise == "std") scenario.noise_variance *= scenario.noise_variance;
  so.projection = o.projection;
  so.estimators = o.estimators;
  so.initial_density_fraction = o.compare.initial_density_fraction;
  so.paper_ukf = o.compare.ukf;
  std::string error;
  if (!so.IsValid(scenario.network.NumStates(), &error)) throw InputError("compare options", "", error);
  const verify::EstimationStudy s = verify::RunEstimationStudy(scenario, &gains, so, &std::cerr);
  std::cout << s.FullReport();
  if (!o.figures.empty())
    model::WriteDirectoryAtomically(o.figures, [&](const std::filesystem::path& dir) {
      verify::WriteEstimationFigures(dir.string(), scenario.network, s);
    });
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson());
  result.exit_code = kExitSuccess;
}

void RunCompare(const CompareCliOptions& o, CommandResult& result) {
  const design::GainFile gains = design::ReadGainFile(o.gains);
  model::Scenario scenario = o.scenario.empty() ? ScenarioOfGains(gains, o.gains) : model::LoadScenario(o.scenario);
  for (const auto& w : scenario.warnings) std::cerr << "rampart: warning: " << w << "\n";
  if (o.seed >= 0) scenario.seed = static_cast<std::uint64_t>(o.seed);
  const model::ActmModel model(scenario.network);
  CheckGainsFit(gains, model, o.gains);
  std::string error;
  if (!o.compare.IsValid(model.num_states(), &error)) throw InputError("compare options", "", error);
  if (!o.compare.ukf.IsValid(model.num_states(), static_cast<int>(gains.C.rows()), &error))
    throw InputError("UKF options", "", error);
  if (!o.table_two) return RunStudy(o, scenario, gains, result);
  const model::Simulation sim = model::Simulate(scenario);
  const verify::CompareSummary s = verify::RunComparison(scenario, sim, gains, o.compare);
  std::cout << s.FullReport();
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson() + "\n");
  result.exit_code = kExitSuccess;
}

}  // namespace

void RegisterCompare(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<CompareCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "compare",
      "Run the gain file's observer and the baselines (open loop, interpolation, holding the upstream "
      "detector, adaptive smoothing, the UKF with the paper's settings, the UKF tuned on a training run, "
      "an EnKF) on a test run of the scenario's estimation protocol, with the same causal readings and "
      "inputs, and print RMSE (the paper's: sum_i sqrt((1/k_f) sum_k e_i[k]^2)), free/congested split, "
      "MAE and time per step. --protocol paper runs the seed paper's setting (a labelled reproduction); "
      "--table-two prints the paper's Table II instead. Exit 0, 2 on bad input.");
  sub->add_option("--scenario", o->scenario, "scenario JSON file (default: the gain file's scenario)");
  sub->add_option("--gains", o->gains, "gain file (docs/file-formats.md)")->required();
  sub->add_option("--seed", o->seed, "seed of the simulation (default: the scenario's)")
      ->check(CLI::Range(0LL, 9223372036854775807LL));
  sub->add_option("--json", o->json, "write the compare report with per-state RMSE (docs/file-formats.md)");
  sub->add_option("--protocol", o->protocol,
                  "scenario (default: the scenario's estimation section, the paper's setting without one) or "
                  "paper (the seed paper's setting, a reproduction)")
      ->check(CLI::IsMember({"scenario", "paper"}));
  sub->add_option("--paper-noise", o->paper_noise,
                  "with --protocol paper: read the scenario's noise_variance r as a variance (default, w ~ N(0, r)) "
                  "or as a standard deviation (w ~ N(0, r^2)), the two readings of the paper's r = 1e-3")
      ->check(CLI::IsMember({"variance", "std"}));
  sub->add_flag("--projection", o->projection,
                "project the observer's estimate onto [0, rho_m] in its certificate's P-norm after every step");
  sub->add_option("--estimators", o->estimators,
                  "run only these: observer, open_loop, interpolation, hold_upstream, asm, ukf_paper, ukf_tuned, enkf")
      ->delimiter(',');
  sub->add_option("--figures", o->figures,
                  "write error time-space diagrams per estimator and a bar chart (CSV, gnuplot, PNG) into DIR");
  sub->add_flag("--table-two", o->table_two, "print the paper's Table II (observer and paper-tuned UKF) instead");
  auto& u = o->compare.ukf;
  sub->add_option("--ukf-alpha", u.alpha, "UKF sigma-point spread alpha (paper 0.01)");
  sub->add_option("--ukf-beta", u.beta, "UKF beta (paper 2)");
  sub->add_option("--ukf-kappa", u.kappa, "UKF kappa (paper -4)");
  sub->add_option("--ukf-q", u.process_noise_variance, "UKF Q = q I (paper 1e-3)");
  sub->add_option("--ukf-r", u.measurement_noise_variance, "UKF R = r I (paper 1e-3)");
  sub->add_option("--ukf-p0", u.initial_covariance_variance, "UKF P0 = p0 I (paper 1e-4)");
  sub->add_flag("--ukf-clamp-sigma-points", u.clamp_sigma_points,
                "project sigma points onto [0, rho_m] before propagation");
  sub->add_option("--initial-density-fraction", o->compare.initial_density_fraction,
                  "xhat[0] = this * critical density on every cell, for both (default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  sub->callback([o, &result]() { RunCompare(*o, result); });
}

}  // namespace rampart::cli
