// `rampart sdp FILE.dat-s`: solve an SDP in SDPA sparse format with rampart's own
// interior-point solver (docs/sdp-solver.md). Exit 0 solved, 3 primal or dual
// infeasible, 2 bad input (file, option), 1 otherwise (not solved to tolerance).
#include <unistd.h>

#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/sdp/sdpa_io.h"
#include "rampart/sdp/solver.h"

namespace rampart::cli {
namespace {

struct SdpCommandOptions {
  std::string file;
  bool json = false;
  std::string direction = "hkm";
  std::string factorization = "auto";
  std::string chordal = "auto";
  double tolerance = -1.0;  // < 0: the solver's default
  int max_iterations = -1;
  int dense_gram_max_order = -1;
  double max_time_seconds = -1.0;
  bool verbose = false;
};

void RunSdp(const SdpCommandOptions& o, CommandResult& result) {
  sdp::SolverOptions options;
  if (!sdp::FromString(o.direction, &options.direction)) {
    throw std::invalid_argument("--direction: expected hkm or nt, found \"" + o.direction + "\"");
  }
  if (o.factorization == "auto") {
    options.schur_factorization = sdp::SchurFactorization::kAutomatic;
  } else if (o.factorization == "dense") {
    options.schur_factorization = sdp::SchurFactorization::kDenseCholesky;
  } else if (o.factorization == "cholmod") {
    options.schur_factorization = sdp::SchurFactorization::kSparseCholmod;
  } else {
    throw std::invalid_argument("--schur: expected auto, dense or cholmod, found \"" +
                                o.factorization + "\"");
  }
  if (!sdp::FromString(o.chordal, &options.chordal)) {
    throw std::invalid_argument("--chordal: expected auto, on or off, found \"" + o.chordal + "\"");
  }
  if (o.tolerance >= 0.0) {
    options.relative_gap_tolerance = o.tolerance;
    options.primal_infeasibility_tolerance = o.tolerance;
    options.dual_infeasibility_tolerance = o.tolerance;
    options.reduced_relative_gap_tolerance =
        std::max(options.reduced_relative_gap_tolerance, o.tolerance);
    options.reduced_infeasibility_tolerance =
        std::max(options.reduced_infeasibility_tolerance, o.tolerance);
  }
  if (o.max_iterations >= 0) options.max_iterations = o.max_iterations;
  if (o.dense_gram_max_order >= 0) options.dense_gram_max_order = o.dense_gram_max_order;
  if (o.max_time_seconds >= 0.0) options.max_time_seconds = o.max_time_seconds;
  options.verbosity = o.verbose ? 1 : 0;
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("invalid solver options: " + error);

  const sdp::Problem problem = sdp::ReadSdpa(o.file);  // SdpaFormatError -> exit 2
  // A problem whose dense workspace cannot fit is bad input, refused before allocating.
  const double needed = sdp::EstimateWorkspaceBytes(problem);
  const double memory = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  if (memory > 0.0 && needed > memory) {
    throw sdp::SdpaFormatError(fmt::format(
        "{}: expected block sizes and m whose solver workspace fits in this machine's memory ({:.3g} GB), "
        "found about {:.3g} GB (m = {}, {} blocks)",
        o.file, memory / 1e9, needed / 1e9, problem.num_variables(), problem.blocks.size()));
  }
  sdp::Solution solution;
  const sdp::SolverSummary summary = sdp::Solve(problem, options, &solution);
  if (o.json) {
    nlohmann::json j = summary.ToJson();
    j["file"] = o.file;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << (o.verbose ? summary.FullReport() : summary.BriefReport() + "\n");
  }
  // AlmostSolved is a usable solution but not one to the asked tolerance: exit 1.
  result.exit_code = summary.IsSolved()                 ? kExitSuccess
                     : sdp::IsInfeasible(summary.status) ? kExitRefuted
                                                         : kExitFailure;
}

}  // namespace

void RegisterSdp(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<SdpCommandOptions>();
  CLI::App* sub = app.add_subcommand(
      "sdp",
      "Solve FILE.dat-s (SDPA sparse format: min c'x s.t. sum F_i x_i - F_0 >= 0) with "
      "rampart's primal-dual interior-point solver. Exit 0 solved, 3 primal or dual "
      "infeasible (certificate found), 2 bad input, 1 otherwise.");
  sub->add_option("file", o->file, "problem in SDPA sparse format (.dat-s)")->required();
  sub->add_flag("--json", o->json, "print one JSON object with the summary");
  sub->add_option("--direction", o->direction, "search direction: hkm (default) or nt");
  sub->add_option("--schur", o->factorization,
                  "Schur complement factorization: auto (default), dense or cholmod");
  sub->add_option("--chordal", o->chordal,
                  "chordal conversion of large sparse blocks: auto (default), on, off "
                  "(docs/sdp-solver.md, \"Sparse path\")");
  sub->add_option("--tolerance", o->tolerance,
                  "relative gap and relative infeasibility tolerance (default 1e-8)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-iterations", o->max_iterations, "iteration limit (default 100)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--dense-gram-max-order", o->dense_gram_max_order,
                  "largest m with a dense Gram matrix tr(F_i F_j) for the dual restoration; "
                  "sparse above (default 3000; docs/sdp-solver.md, \"Method\" 9)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-time", o->max_time_seconds, "time limit in seconds")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--verbose", o->verbose, "per-iteration log on stderr and the full report");
  sub->callback([o, &result]() { RunSdp(*o, result); });
}

}  // namespace rampart::cli
