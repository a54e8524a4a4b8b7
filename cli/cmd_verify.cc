// `rampart verify`: randomized L-infinity runs of a gain file's observer against the
// true model, checking the certificate's bound at every step (docs/cli.md,
// docs/verification.md "Randomized L-infinity runs").
#include <iostream>
#include <memory>
#include <stdexcept>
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
#include "rampart/verify/linf_check.h"
#include "verify_cli.h"

namespace rampart::cli {
namespace {

struct VerifyCliOptions {
  std::string gains;
  verify::VerifyOptions verify;
  std::string inputs = "generator";
  bool no_episodes = false;
  bool no_projection = false;
  std::string observer = "physical-box";
  std::string json;
};

void RunVerify(const VerifyCliOptions& o, CommandResult& result) {
  if (!o.json.empty()) io::CheckOutputFile(o.json, "--json");  // before the work, not after
  const design::GainFile gains = design::ReadGainFile(o.gains);
  const model::Scenario scenario = ScenarioOfGains(gains, o.gains);
  const design::DesignContext context = design::MakeDesignContext(scenario);
  const model::ActmModel model(scenario.network);
  CheckGainsFit(gains, model, o.gains);
  verify::VerifyOptions vo = o.verify;
  vo.input_mode = o.inputs == "uniform" ? verify::InputMode::kUniform : verify::InputMode::kGenerator;
  vo.generator = scenario.generator;
  if (o.no_episodes) {
    vo.generator.bottlenecks.clear();
    vo.generator.demand_peaks.clear();
  }
  vo.project_true_state = !o.no_projection;
  vo.observer_projection = o.observer == "physical-box" ? verify::ObserverProjection::kPhysicalBox
                           : o.observer == "region-box" ? verify::ObserverProjection::kRegionBox
                                                        : verify::ObserverProjection::kNone;
  std::string error;
  if (!vo.IsValid(&error)) throw InputError("verify options", "", error);
  verify::VerifySummary s;
  try {
    s = verify::RunVerification(model, gains, context.inputs, vo);
  } catch (const InputError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    // The gain file's numbers do not fit (alpha, mu, sizes, region): name the file.
    throw InputError(o.gains, "", e.what());
  }
  std::cout << fmt::format("gain file {} (scenario '{}')\n", o.gains, scenario.name);
  std::cout << s.FullReport();
  if (s.covered_steps == 0)
    std::cerr << "rampart: warning: no step stayed in the certificate's region; nothing was tested\n";
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson() + "\n");
  result.exit_code = s.has_violation() ? kExitViolation : kExitSuccess;
}

}  // namespace

void RegisterVerify(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<VerifyCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "verify",
      "Run the true model and the gain file's observer side by side over randomized runs "
      "(initial states and estimates in the certificate's region, time-varying inputs, random "
      "and bang-bang disturbances |w|_2 <= W applied as x+ = F(x) + Bw w, y = C x + Dw w) and "
      "check |z[k]| <= sqrt(mu1 (1-alpha)^k e0'P e0 + mu^2 |w|_inf^2) at every step. Steps after "
      "a run left the region are counted apart. Reproducible from --seed whatever --threads. "
      "Exit 0 when no in-region violation, 4 otherwise, 2 on bad input.");
  sub->add_option("--gains", o->gains, "gain file (docs/file-formats.md)")->required();
  sub->add_option("--runs", o->verify.runs, "number of runs (default 200)")->check(CLI::Range(1, 100000000));
  sub->add_option("--steps", o->verify.steps, "steps per run (default 3000)")->check(CLI::Range(0, 100000000));
  sub->add_option("--seed", o->verify.seed, "seed (default 1)");
  sub->add_option("--disturbance-bound", o->verify.disturbance_bound,
                  "W [veh/m]: |w[k]|_2 <= W (default 2.875e-3, the paper's |w|_Linf)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--threads", o->verify.threads, "threads (default: all cores)")->check(CLI::Range(0, 4096));
  sub->add_option("--inputs", o->inputs,
                  "generator (the scenario's profile generator, reseeded per run; default) | uniform "
                  "(piecewise-constant uniform levels)")
      ->check(CLI::IsMember({"generator", "uniform"}));
  sub->add_flag("--no-episodes", o->no_episodes,
                "generator inputs without the scenario's bottleneck and demand-peak episodes (the "
                "traffic an uncongested-region certificate is about)");
  sub->add_flag("--no-projection", o->no_projection,
                "do not keep the true state in [0, rho_m] (by default x+ = clamp(F(x) + Bw w), an "
                "effective disturbance no larger than w)");
  sub->add_option("--observer", o->observer,
                  "physical-box (default: the estimate projected in the P-norm onto [0, rho_m]; the "
                  "certificate applies unchanged, docs/verification.md) | region-box (onto the "
                  "region's box) | plain (the paper's observer, no projection)")
      ->check(CLI::IsMember({"plain", "physical-box", "region-box"}));
  sub->add_option("--bang-bang-share", o->verify.bang_bang_share,
                  "share of runs with bang-bang disturbances (default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--demand-max", o->verify.demand_max_fraction,
                  "uniform inputs: demands in [0, this * capacity] (default 1)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--exit-capacity-min", o->verify.exit_capacity_min_fraction,
                  "uniform inputs: exit capacities in [this * capacity, capacity] (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--json", o->json, "write the verify report (docs/file-formats.md)");
  sub->callback([o, &result]() { RunVerify(*o, result); });
}

}  // namespace rampart::cli
