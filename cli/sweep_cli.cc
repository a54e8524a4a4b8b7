// The sweep runner for the CLI (cli/sweep_cli.h).
#include "sweep_cli.h"

#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "rampart/cli/exit_codes.h"
#include "rampart/model/input_error.h"

namespace rampart::cli {

void AddSweepRunOptions(CLI::App* cmd, SweepRunOptions* o) {
  cmd->add_option("--threads", o->threads, "items run at once in this process (default: all cores; under MPI: 1 per rank)")
      ->check(CLI::Range(0, 4096));
  cmd->add_option("--max-time-seconds", o->max_time_seconds,
                  "no item starts after this time (rerun to resume); 0: no limit")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", o->quiet, "no per-item progress lines on stderr");
}

void CheckResultsPath(const std::string& path, const std::string& source) {
  auto ends = [&](const std::string& suffix) {
    return path.size() > suffix.size() && path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (path.empty()) throw InputError(source, "output", "a results file (the spec's 'output' or --out)");
  if (!ends(".csv") && !ends(".jsonl")) throw InputError(source, "output", "a file name ending in .csv or .jsonl", path);
}

std::string SweepOutcome::Report() const {
  std::string out = fmt::format("sweep: {} items on {}: {} already done, {} run now in {:.2f} s{}\n", items, engine,
                                already_done, completed, seconds, output.empty() ? "" : ", results " + output);
  if (errors > 0) out += fmt::format("sweep: {} item(s) failed (status error in their rows)\n", errors);
  if (!complete())
    out += fmt::format("sweep: stopped by the time limit with {} item(s) left: rerun the same command to resume\n",
                       items - already_done - completed);
  return out;
}

int SweepOutcome::ExitCode() const { return complete() && errors == 0 ? kExitSuccess : kExitFailure; }

SweepOutcome RunSweepOnSession(ParallelSession& session, const sweep::SweepSpec& spec, const std::string& output,
                               const SweepRunOptions& options) {
  SweepOutcome outcome;
  outcome.items = static_cast<int>(spec.items.size());
  outcome.output = output;
  std::unique_ptr<sweep::SweepResults> results;
  std::map<int, nlohmann::ordered_json> memory;
  std::mutex memory_mutex;
  std::vector<int> pending;
  if (session.is_root()) {
    if (!output.empty()) results = std::make_unique<sweep::SweepResults>(output, spec);
    for (const sweep::SweepItem& item : spec.items)
      if (!results || !results->done().count(item.index)) pending.push_back(item.index);
    outcome.already_done = outcome.items - static_cast<int>(pending.size());
  }
  sweep::EngineOptions eo;
  eo.threads = session.size() > 1 ? 1 : options.threads;
  eo.max_time_seconds = options.max_time_seconds;
  eo.progress = !options.quiet;
  const int threads = eo.threads > 0 ? eo.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  outcome.engine = session.Describe(threads);
  const sweep::EngineReport report = session.Run(
      pending, [&](int index) { return sweep::RunSweepItem(spec, spec.items[index]); },
      [&](int index, const nlohmann::ordered_json& row) {
        if (results) {
          results->Append(row);
        } else {
          std::lock_guard<std::mutex> lock(memory_mutex);
          memory[index] = row;
        }
      },
      eo);
  if (!session.is_root()) return outcome;
  outcome.completed = report.completed;
  outcome.time_limit_reached = report.time_limit_reached;
  outcome.seconds = report.seconds;
  if (results) {
    if (outcome.complete()) results->Finalize();
    outcome.rows = results->Rows();
  } else {
    for (auto& [index, row] : memory) outcome.rows.push_back(row);
  }
  for (const auto& row : outcome.rows)
    if (row.contains("status") && row["status"] == "error") ++outcome.errors;
  return outcome;
}

}  // namespace rampart::cli
