// The sweep runner as the CLI uses it (`rampart sweep`, `rampart verify` sharded,
// `rampart layout`): results file, resume, engine, report (docs/sweeps.md).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "parallel_session.h"
#include "rampart/sweep/sweep.h"

namespace rampart::cli {

struct SweepRunOptions {
  int threads = 0;                 ///< 0: all cores (threads engine; under MPI one item per rank)
  double max_time_seconds = 0.0;   ///< 0: no limit
  bool quiet = false;              ///< no per-item progress lines
};
void AddSweepRunOptions(CLI::App* cmd, SweepRunOptions* o);

/// A results path must end in .csv or .jsonl; throws InputError naming `source`'s output.
void CheckResultsPath(const std::string& path, const std::string& source);

struct SweepOutcome {
  int items = 0;              ///< in the spec
  int already_done = 0;       ///< found in the results file at start
  int completed = 0;          ///< run now
  int errors = 0;             ///< rows with status "error" (all rows)
  bool time_limit_reached = false;
  std::string engine;
  std::string output;
  double seconds = 0.0;
  std::vector<nlohmann::ordered_json> rows;  ///< rank 0: every row, by item
  bool complete() const { return already_done + completed == items; }
  std::string Report() const;
  /// 0 complete without error rows, 1 otherwise.
  int ExitCode() const;
};

/// Runs the spec's unfinished items on the session; `output` empty keeps the rows in
/// memory only. Rows and counts are filled on rank 0.
SweepOutcome RunSweepOnSession(ParallelSession& session, const sweep::SweepSpec& spec, const std::string& output,
                               const SweepRunOptions& options);

}  // namespace rampart::cli
