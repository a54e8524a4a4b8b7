// `rampart sweep SPEC`: many independent certify / design / verify-shard evaluations
// from one JSON spec, one result row per item, on threads or MPI ranks, restartable
// (docs/sweeps.md, docs/file-formats.md "sweep spec", "sweep results").
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "parallel_session.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/model/input_error.h"
#include "rampart/sweep/sweep.h"
#include "sweep_cli.h"

namespace rampart::cli {
namespace {

struct SweepCliOptions {
  std::string spec;
  std::string out;
  SweepRunOptions run;
};

int RunSweepCommand(const SweepCliOptions& o) {
  // The spec is checked on every rank before MPI starts: a bad spec ends every rank with 2.
  const sweep::SweepSpec spec = sweep::LoadSweepSpec(o.spec);
  const std::string output = o.out.empty() ? spec.output : o.out;
  CheckResultsPath(output, spec.source);
  ParallelSession session;
  int code = kExitFailure;
  try {
    const SweepOutcome outcome = RunSweepOnSession(session, spec, output, o.run);
    if (session.is_root()) {
      std::cout << outcome.Report();
      code = outcome.ExitCode();
    }
  } catch (const std::exception& e) {
    if (session.size() <= 1) throw;
    const int abort_code = dynamic_cast<const std::invalid_argument*>(&e) ? kExitBadInput : kExitFailure;
    std::cerr << "rampart: error: " << e.what() << "\n";
    session.Abort(abort_code);
  }
  return session.AgreeExitCode(code);
}

}  // namespace

void RegisterSweep(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<SweepCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "Run the items of a sweep spec (a grid or list of layout, region, alpha, formulation, scenario, seed; task "
      "certify, design, verify shards, or estimate: the certified observer's RMSE on a protocol run) and write one "
      "row per item to a CSV or JSON-lines file. Threads by "
      "default; under mpirun/srun the items are handed out over the ranks, rank 0 writes. Restartable: rerun the "
      "same command and finished items are skipped. Exit 0 all items ran, 1 some item failed (status error, see "
      "its row) or the time limit stopped the sweep, 2 bad spec (nothing run).");
  sub->add_option("spec", o->spec, "sweep spec (JSON, docs/file-formats.md)")->required();
  sub->add_option("--out", o->out, "results file (.csv or .jsonl), overrides the spec's 'output'");
  AddSweepRunOptions(sub, &o->run);
  sub->callback([o, &result]() { result.exit_code = RunSweepCommand(*o); });
}

}  // namespace rampart::cli
