// `rampart lipschitz`: bracket the Lipschitz constant of f on a region and judge an
// assumed gamma (docs/cli.md, docs/verification.md "Lipschitz constants").
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/lipschitz.h"
#include "verify_cli.h"

namespace rampart::cli {
namespace {

struct LipschitzCliOptions {
  std::string scenario;
  std::string region = "full";
  std::string gains;
  std::string linear_part;  // empty: identity, or the gain file's A with --gains
  double gamma = -1.0;
  int samples = 20000;
  long long seed = 1;
  int local_starts = 8;
  int local_evaluations = 4000;
  std::string json;
  bool allow_uncertified = false;
};

void RunLipschitz(const LipschitzCliOptions& o, CommandResult& result) {
  if (!o.json.empty()) io::CheckOutputFile(o.json, "--json");  // before the work, not after
  const bool with_gains = !o.gains.empty();
  std::optional<design::LoadedGains> loaded;
  if (with_gains) loaded = LoadGainsForRun(o.gains, "", o.allow_uncertified);
  const design::GainFile gains = with_gains ? loaded->gains : design::GainFile();
  const design::DesignContext context =
      with_gains ? loaded->context
                 : design::MakeDesignContext(o.scenario.empty() ? model::DefaultScenario() : model::LoadScenario(o.scenario));
  const model::Scenario& scenario = context.scenario;
  for (const auto& w : scenario.warnings) std::cerr << "rampart: warning: " << w << "\n";
  const model::ActmModel plain(scenario.network);

  // The linear part A: f = F - A x.
  std::string a_name = o.linear_part.empty() ? (with_gains ? "gains" : "identity") : o.linear_part;
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(plain.num_states(), plain.num_states());
  if (a_name == "regime") {
    A += verify::FreeFlowJacobian(plain, context.inputs);
    a_name = "regime (uncongested: I + J_free)";
  } else if (a_name == "gains") {
    if (!with_gains) throw InputError("--linear-part", "", "identity or regime without --gains", "gains");
    A = gains.A;
    a_name = "gains (A of " + o.gains + ")";
  } else if (a_name != "identity") {
    throw InputError("--linear-part", "", "identity, regime or gains", a_name);
  }
  const model::ActmModel model(scenario.network, A);
  const model::Region region =
      with_gains ? gains.region : design::MakeRegionForProfile(o.region, plain, context);

  double gamma = o.gamma;
  if (with_gains && gamma < 0.0) {
    gamma = gains.gamma > 0.0 ? gains.gamma : -1.0;
    if (gamma < 0.0)
      std::cout << fmt::format("(the gain file's formulation '{}' uses no scalar gamma)\n", gains.formulation);
  }
  verify::LipschitzOptions lo;
  lo.samples = o.samples;
  lo.seed = static_cast<uint64_t>(o.seed);
  lo.local_starts = o.local_starts;
  lo.local_max_evaluations = o.local_evaluations;
  std::string error;
  if (!lo.IsValid(model.num_states(), &error)) throw InputError("lipschitz options", "", error);
  verify::LipschitzSummary s = verify::EstimateLipschitz(model, region, context.inputs, lo);
  s.linear_part_name = a_name;
  std::cout << fmt::format("scenario '{}' ({}), region '{}'\n", scenario.name, scenario.source, region.name);
  std::cout << s.FullReport(gamma);
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson(gamma) + "\n");
  result.exit_code = s.Verdict(gamma) == verify::LipschitzVerdict::kUnsound ? kExitRefuted : kExitSuccess;
}

}  // namespace

void RegisterLipschitz(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<LipschitzCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "lipschitz",
      "Bracket the Lipschitz constant of f (or of f minus a linear part A - I) on a region: "
      "lower bounds from real pairs of region states (random pairs, sampled Jacobians, NLopt "
      "local searches) and the certified upper bound from the Jacobian enclosure; judge an "
      "assumed gamma (unsound below the lower bound, unproven between, certified above). "
      "Exit 0, or 3 when gamma is unsound, 2 on bad input.");
  sub->add_option("--scenario", o->scenario, "scenario JSON file (default: the paper's case study)");
  sub->add_option("--region", o->region, "full | uncongested | region JSON file (default full)");
  auto* gains = sub->add_option("--gains", o->gains,
                                "gain file: its scenario, region, A and gamma (docs/file-formats.md)");
  auto* gamma = sub->add_option("--gamma", o->gamma, "assumed Lipschitz constant to judge")
                    ->check(CLI::NonNegativeNumber);
  (void)gamma;
  gains->excludes(sub->get_option("--scenario"));
  gains->excludes(sub->get_option("--region"));
  sub->add_option("--linear-part", o->linear_part,
                  "identity (A = I, the paper) | regime (A = I + the uncongested regime's Jacobian) | "
                  "gains (the gain file's A; default with --gains)")
      ->check(CLI::IsMember({"identity", "regime", "gains"}));
  sub->add_option("--samples", o->samples, "random pairs and random Jacobian points (default 20000)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--seed", o->seed, "seed (default 1)")->check(CLI::Range(0LL, 9223372036854775807LL));
  sub->add_option("--local-starts", o->local_starts, "NLopt local searches of each kind (default 8)")
      ->check(CLI::Range(0, 10000));
  sub->add_option("--local-evaluations", o->local_evaluations, "evaluations per local search (default 4000)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--json", o->json, "write the bracket as JSON");
  AddAllowUncertified(sub, &o->allow_uncertified);
  sub->callback([o, &result]() { RunLipschitz(*o, result); });
}

}  // namespace rampart::cli
