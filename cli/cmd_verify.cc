// `rampart verify`: randomized L-infinity runs of a gain file's observer against the
// true model, checking the certificate's bound at every step (docs/cli.md,
// docs/verification.md "Randomized L-infinity runs").
#include <algorithm>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/multirate.h"
#include "rampart/io/file.h"
#include "rampart/verify/coverage_check.h"
#include "rampart/verify/linf_check.h"
#include "rampart/verify/multirate_check.h"
#include "rampart/sweep/sweep.h"
#include "parallel_session.h"
#include "sweep_cli.h"
#include "verify_cli.h"

namespace rampart::cli {
namespace {

struct VerifyCliOptions {
  sweep::VerifyCampaign campaign;
  std::string json;
  /// Sharded through the sweep runner (docs/sweeps.md): given, or under MPI, or runs >=
  /// kShardedFromRuns. 0: not given.
  int shard_runs = 0;
  std::string results;
  SweepRunOptions run;
  bool allow_uncertified = false;
  std::vector<double> sensor_periods_s;
  double reading_noise_std = 1e-3;
  int trace_run = 0;        ///< 1-based, 0: none
  std::string trace_csv;
  /// --protocol: coverage under the scenario's estimation protocol (verify/coverage_check.h).
  bool protocol = false;
  bool paper_setting = false;
  double claim_level = verify::CoverageOptions().claim_level_veh_per_km;
  bool componentwise = false;
  int componentwise_window = verify::CoverageOptions().componentwise_window;
};

// --protocol: the certificate's claims along runs of the estimation protocol.
void RunCoverage(const VerifyCliOptions& o, const design::LoadedGains& loaded, CommandResult& result) {
  verify::CoverageOptions co;
  const verify::VerifyOptions& vo = o.campaign.options;
  co.runs = vo.runs;
  co.steps = std::max(1, vo.steps);
  co.seed = vo.seed;
  co.threads = vo.threads;
  co.claim_level_veh_per_km = o.claim_level;
  co.projection = o.campaign.observer != "plain";
  co.paper_setting = o.paper_setting;
  co.componentwise = o.componentwise;
  co.componentwise_window = o.componentwise_window;
  if (co.componentwise && co.projection)
    throw InputError("--componentwise", "", "with --observer plain (the bound holds for the unprojected estimate)",
                     o.campaign.observer);
  if (o.trace_run > 0) {
    if (o.trace_run > co.runs) throw InputError("--trace-run", "", fmt::format("a run in [1, {}]", co.runs), std::to_string(o.trace_run));
    co.trace_runs = {o.trace_run - 1};
  }
  const verify::CoverageSummary s = verify::RunCoverageCheck(loaded.scenario(), loaded.gains, co);
  std::cout << fmt::format("gain file {} (scenario '{}')\n", o.campaign.gains, loaded.scenario().name) << s.FullReport();
  if (!o.trace_csv.empty() && !s.traces.empty()) {
    const verify::CoverageTrace& t = s.traces.front();
    const bool cw = t.componentwise_bound.size() > 0;
    std::string csv = "step,cell_bound_veh_per_km,cell_error_veh_per_km,box_bound_veh_per_km,w_norm_veh_per_m,congested_sections,class,reset";
    csv += cw ? ",componentwise_bound_veh_per_km\n" : "\n";
    for (int k = 0; k < t.cell_bound.size(); ++k) {
      csv += fmt::format("{},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{}", k, t.cell_bound[k], t.cell_error[k], t.box_bound[k],
                         t.w_norm[k], t.congested[k], t.regime_class[k], int(t.reset[k]));
      csv += cw ? fmt::format(",{:.9g}\n", t.componentwise_bound[k]) : "\n";
    }
    model::WriteFileAtomically(o.trace_csv, csv);
    std::cout << fmt::format("wrote the trace of run {} to {}\n", o.trace_run, o.trace_csv);
  }
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson() + "\n");
  result.exit_code = s.has_violation() ? kExitViolation : kExitSuccess;
}

// --sensor-periods: the certificate's claim for multi-rate corrections.
void RunMultirate(const VerifyCliOptions& o, const design::GainFile& gains, const model::Scenario& scenario,
                  CommandResult& result) {
  const int p = static_cast<int>(gains.C.rows());
  std::vector<double> periods = o.sensor_periods_s;
  if (periods.size() == 1) periods.assign(p, periods[0]);
  model::SensorSchedule schedule;
  schedule.period_steps = model::PeriodsInSteps(periods, scenario.network.time_step, "--sensor-periods", "--sensor-periods");
  schedule.Validate(p, "--sensor-periods", "--sensor-periods");
  verify::MultirateCheckOptions mo;
  mo.runs = std::min(o.campaign.options.runs, 50);
  mo.steps = std::max(1, std::min(o.campaign.options.steps, 3000));
  mo.seed = o.campaign.options.seed;
  mo.noise_std_veh_per_m = o.reading_noise_std;
  const verify::MultirateCheck c = verify::CheckMultirate(scenario, gains, schedule, mo, [](const model::GainFile& masked) {
    return design::RecheckCertificate(masked);
  });
  std::cout << fmt::format("gain file {} (scenario '{}')\n", o.campaign.gains, scenario.name) << c.FullReport();
  if (!o.json.empty()) model::WriteFileAtomically(o.json, c.ToJson());
  result.exit_code = !c.certified_for_schedule ? kExitRefuted : c.has_violation() ? kExitViolation : kExitSuccess;
}

// From this many runs on, verify keeps totals only (per-run records would take
// ~100 bytes each) and runs through the sweep runner.
constexpr int kShardedFromRuns = 100000;

void PrintReport(const verify::VerifySummary& s, const design::LoadedGains& loaded, const VerifyCliOptions& o,
                 CommandResult& result) {
  const design::GainFile& gains = loaded.gains;
  std::cout << fmt::format("gain file {} (scenario '{}')\n", o.campaign.gains, loaded.scenario().name);
  std::cout << s.FullReport();
  if (!o.trace_csv.empty() && !s.traces.empty()) {
    // One row per step of the traced run (docs/verification.md, "Switched certificates").
    const verify::RunTrace& t = s.traces.front();
    const bool switched = gains.formulation == "switched";
    std::string csv = "step,z_norm,zeta,covered,cell_bound_veh_per_km,cell_error_veh_per_km,class\n";
    for (int k = 0; k < t.z_norm.size(); ++k)
      csv += fmt::format("{},{:.9g},{:.9g},{},{:.9g},{:.9g},{}\n", k, t.z_norm[k], t.zeta[k], int(t.covered[k]),
                         switched ? 1e3 * t.cell_bound[k] : 0.0,
                         switched ? 1e3 * t.cell_error[k] : 1e3 * (t.x.col(k) - t.xhat.col(k)).cwiseAbs().maxCoeff(),
                         switched ? t.regime_class[k] + 1 : 0);
    model::WriteFileAtomically(o.trace_csv, csv);
    std::cout << fmt::format("wrote the trace of run {} to {}\n", o.trace_run, o.trace_csv);
  }
  if (s.covered_steps == 0)
    std::cerr << "rampart: warning: no step stayed in the certificate's region; nothing was tested\n";
  if (!o.json.empty()) model::WriteFileAtomically(o.json, s.ToJson() + "\n");
  result.exit_code = s.has_violation() ? kExitViolation : kExitSuccess;
}

/// The campaign in shards through the sweep runner: threads or MPI ranks, restartable
/// with --results; the report has the totals (no per-run records).
int RunShardedVerify(const VerifyCliOptions& o, const design::LoadedGains& loaded, ParallelSession& session,
                     CommandResult& result) {
  sweep::VerifyCampaign campaign = o.campaign;
  campaign.shard_runs = o.shard_runs > 0 ? o.shard_runs : std::max(1, std::min(1000, campaign.options.runs / 64));
  const sweep::SweepSpec spec = sweep::MakeVerifySweep(campaign);
  const SweepOutcome outcome = RunSweepOnSession(session, spec, o.results, o.run);
  if (!session.is_root()) return kExitSuccess;
  std::cerr << outcome.Report();
  for (const auto& row : outcome.rows)
    if (row["status"] == "error") throw InputError(campaign.gains, "", row["message"].get<std::string>());
  if (!outcome.complete()) return kExitFailure;
  // The header fields (formulation, region, mu, projection) from a one-run summary.
  verify::VerifySummary s = sweep::RunVerifyShard(campaign, 0, 1, 1);
  s.options.runs = 0;
  s.worst_ratio = 0.0;
  s.worst_run = s.worst_step = -1;
  s.violations = s.covered_steps = s.uncovered_steps = s.uncovered_violations = 0;
  s.projected_steps = s.projection_expansions = 0;
  s.runs_with_violation = s.runs_left_region = s.runs_true_state_left = 0;
  s.uncovered_worst_ratio = 0.0;
  s.runs.clear();
  for (const auto& row : outcome.rows) s.AddShardTotals(sweep::VerifyTotalsFromRow(row));
  s.SetVerdictMessage();
  s.seconds = outcome.seconds;
  s.threads_used = session.size() > 1 ? session.size() : 0;
  PrintReport(s, loaded, o, result);
  return result.exit_code;
}

void RunVerify(const VerifyCliOptions& o, CommandResult& result) {
  if (!o.json.empty()) io::CheckOutputFile(o.json, "--json");  // before the work, not after
  if (o.componentwise && !o.protocol) throw InputError("--componentwise", "", "with --protocol", "without it");
  // The recheck that derives, never trusts (LoadGainsForRun): on every rank, before any run.
  const design::LoadedGains loaded = LoadGainsForRun(o.campaign.gains, "", o.allow_uncertified);
  const design::GainFile& gains = loaded.gains;
  if (!o.sensor_periods_s.empty()) return RunMultirate(o, gains, loaded.scenario(), result);
  if (o.protocol) return RunCoverage(o, loaded, result);
  if (!o.results.empty()) CheckResultsPath(o.results, "--results");
  ParallelSession session;
  if (session.size() > 1 || o.shard_runs > 0 || !o.results.empty() || o.campaign.options.runs >= kShardedFromRuns) {
    int code = kExitFailure;
    try {
      code = RunShardedVerify(o, loaded, session, result);
    } catch (const std::exception& e) {
      if (session.size() <= 1) throw;
      std::cerr << "rampart: error: " << e.what() << "\n";
      session.Abort(dynamic_cast<const std::invalid_argument*>(&e) ? kExitBadInput : kExitFailure);
    }
    result.exit_code = session.AgreeExitCode(code);
    return;
  }
  sweep::VerifyCampaign campaign = o.campaign;
  if (o.trace_run > 0) campaign.options.trace_runs = {o.trace_run - 1};
  const verify::VerifySummary s = sweep::RunVerifyShard(campaign, 0, campaign.options.runs, campaign.options.threads);
  PrintReport(s, loaded, o, result);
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
  sub->add_option("--gains", o->campaign.gains, "gain file (docs/file-formats.md)")->required();
  sub->add_option("--runs", o->campaign.options.runs, "number of runs (default 200)")->check(CLI::Range(1, 100000000));
  sub->add_option("--steps", o->campaign.options.steps, "steps per run (default 3000)")->check(CLI::Range(0, 100000000));
  sub->add_option("--seed", o->campaign.options.seed, "seed (default 1)");
  sub->add_option("--disturbance-bound", o->campaign.options.disturbance_bound,
                  "W [veh/m]: |w[k]|_2 <= W (default 2.875e-3, the paper's |w|_Linf)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--threads", o->campaign.options.threads, "threads (default: all cores)")->check(CLI::Range(0, 4096));
  sub->add_option("--inputs", o->campaign.inputs,
                  "generator (the scenario's profile generator, reseeded per run; default) | uniform "
                  "(piecewise-constant uniform levels)")
      ->check(CLI::IsMember({"generator", "uniform"}));
  sub->add_flag("--no-episodes", o->campaign.no_episodes,
                "generator inputs without the scenario's bottleneck and demand-peak episodes (the "
                "traffic an uncongested-region certificate is about)");
  sub->add_option("--trace-run", o->trace_run, "run (1-based) whose steps --trace-csv writes")
      ->check(CLI::PositiveNumber);
  sub->add_option("--trace-csv", o->trace_csv,
                  "CSV of the traced run: step, |z|, zeta, covered, per-cell bound and max |e_i| [veh/km], class");
  sub->add_flag("--no-projection", o->campaign.no_projection,
                "do not keep the true state in [0, rho_m] (by default x+ = clamp(F(x) + Bw w), an "
                "effective disturbance no larger than w)");
  sub->add_option("--observer", o->campaign.observer,
                  "physical-box (default: the estimate projected in the P-norm onto [0, rho_m]; the "
                  "certificate applies unchanged, docs/verification.md) | region-box (onto the "
                  "region's box) | plain (the paper's observer, no projection)")
      ->check(CLI::IsMember({"plain", "physical-box", "region-box"}));
  sub->add_option("--bang-bang-share", o->campaign.options.bang_bang_share,
                  "share of runs with bang-bang disturbances (default 0.5)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--demand-max", o->campaign.options.demand_max_fraction,
                  "uniform inputs: demands in [0, this * capacity] (default 1)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--exit-capacity-min", o->campaign.options.exit_capacity_min_fraction,
                  "uniform inputs: exit capacities in [this * capacity, capacity] (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--json", o->json, "write the verify report (docs/file-formats.md)");
  AddAllowUncertified(sub, &o->allow_uncertified);
  sub->add_option("--sensor-periods", o->sensor_periods_s,
                  "multi-rate corrections: sensor periods [s] (one for all or one per sensor). Checks the LMIs "
                  "with L restricted to each arrival pattern (docs/lmi-derivations.md, \"Multi-rate corrections\") "
                  "and, when all hold, the bound on runs of the multi-rate observer (at most 50 runs x 3000 "
                  "steps). Exit 3 when a pattern fails, 4 on a violation")
      ->delimiter(',');
  sub->add_option("--reading-noise", o->reading_noise_std,
                  "with --sensor-periods: standard deviation of one reading [veh/m] (default 1e-3)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--protocol", o->protocol,
                 "coverage under the scenario's estimation protocol (docs/verification.md, \"Coverage under the "
                 "estimation protocol\"): the share of steps at which the certificate's per-cell bound, reset to the "
                 "physical box when smaller, is at most --claim-level, and V(e) <= bound at every step (exit 4 if not)");
  sub->add_flag("--paper-setting", o->paper_setting,
                "with --protocol: the seed paper's setting (true inputs, every sensor every step) instead");
  sub->add_option("--claim-level", o->claim_level,
                  "with --protocol: per-cell bound [veh/km] at or below which the certificate makes a claim (default 20)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--componentwise", o->componentwise,
                "with --protocol and --observer plain: also the componentwise bound |e_i| <= b_i along each run "
                "(docs/lmi-derivations.md, \"Componentwise bound\"), its coverage at --claim-level and its violations "
                "(exit 4 if any)");
  sub->add_option("--componentwise-window", o->componentwise_window,
                  "with --componentwise: also the bound over windows of this many steps (the product of the steps' "
                  "matrices; 0: one step only; default 10)")
      ->check(CLI::Range(0, 100000));
  sub->add_option("--shard-runs", o->shard_runs,
                  "run through the sweep runner in shards of this many runs (threads, or MPI ranks under "
                  "mpirun/srun; automatic under MPI and from 100000 runs on); the report keeps totals only")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--results", o->results,
                  "sharded: the shards' rows (.csv or .jsonl); rerun the same command to resume a killed campaign");
  sub->add_option("--max-time-seconds", o->run.max_time_seconds,
                  "sharded: no shard starts after this time (exit 1; resume with --results)")
      ->check(CLI::NonNegativeNumber);
  sub->callback([o, &result]() {
    o->run.threads = o->campaign.options.threads;
    o->run.quiet = true;
    RunVerify(*o, result);
  });
}

}  // namespace rampart::cli
