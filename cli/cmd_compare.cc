// `rampart compare`: the observer and the UKF on the same simulated run, the paper's
// Table II with our numbers beside it (docs/cli.md, docs/verification.md "Comparison").
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/compare.h"
#include "verify_cli.h"

namespace rampart::cli {
namespace {

struct CompareCliOptions {
  std::string scenario;
  std::string gains;
  long long seed = -1;
  std::string json;
  verify::CompareOptions compare;
};

void RunCompare(const CompareCliOptions& o, CommandResult& result) {
  if (!o.json.empty()) io::CheckOutputFile(o.json, "--json");  // before the work, not after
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
      "Run the gain file's observer and the UKF (Merwe sigma points, the paper's settings by "
      "default) on the same simulated run and print the paper's Table II with our numbers "
      "beside the paper's: RMSE = sum_i sqrt((1/k_f) sum_k e_i[k]^2), running times, gain "
      "computation time. Exit 0, 2 on bad input.");
  sub->add_option("--scenario", o->scenario, "scenario JSON file (default: the gain file's scenario)");
  sub->add_option("--gains", o->gains, "gain file (docs/file-formats.md)")->required();
  sub->add_option("--seed", o->seed, "seed of the simulation (default: the scenario's)")
      ->check(CLI::Range(0LL, 9223372036854775807LL));
  sub->add_option("--json", o->json, "write the compare report with per-state RMSE (docs/file-formats.md)");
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
