// `rampart sweep`: many independent evaluations (certify, design, verify shards, estimates) from
// one JSON spec, one result row per item (docs/sweeps.md, docs/file-formats.md
// "sweep spec", "sweep results").
//
// The pieces, each usable on its own:
//   - SweepSpec / LoadSweepSpec: the spec, validated before any work (InputError naming
//     the spec field), expanded into items in a fixed order;
//   - RunSweepItem: one item -> one row; never throws (a failing item is a row with
//     status "error" and the message);
//   - SweepResults: the results file, appended one whole line at a time and fsynced, so
//     a killed sweep loses no finished row; reopened, it reports the finished items;
//   - RunItemsOnThreads: the thread engine (the MPI engine is in the CLI, same contract).
// Determinism: a row depends on the spec and the item only (each item's seed derives
// from the spec seed and the item index), never on the rank, thread or order of
// completion; rows are written sorted by item when the sweep completes. Only the
// "seconds" column differs between runs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rampart/design/certify.h"
#include "rampart/verify/linf_check.h"

namespace rampart::sweep {

enum class SweepTask { kCertify, kDesign, kVerify, kEstimate };
std::string ToString(SweepTask task);
bool FromString(const std::string& text, SweepTask* task);

/// One evaluation. Certify/design items use scenario..seed; verify items (shards of one
/// campaign) use gains, first_run, runs.
struct SweepItem {
  int index = 0;                      ///< 0-based position in the expanded spec
  std::string scenario;               ///< scenario file; empty: the embedded case study
  std::string layout;                 ///< sensor list; empty: the scenario's layout
  std::string region = "full";        ///< full | uncongested | region file
  std::string formulation = "multiplier";
  double alpha = 0.05;
  uint64_t seed = 0;                  ///< witness sampling (certify/design), campaign seed (verify)
  int first_run = 0, runs = 0;        ///< verify shard
  std::string campaign;               ///< verify: the campaign's options (part of the key)
  /// Canonical text of the item's parameters (index excluded): what resume compares.
  std::string Canonical() const;
  /// 16 hex digits, FNV-1a 64 of Canonical().
  std::string Key() const;
};

/// The verify campaign a spec's "verify" block (or `rampart verify`) describes.
struct VerifyCampaign {
  std::string gains;                  ///< gain file
  verify::VerifyOptions options;             ///< runs, steps, seed, disturbance bound, ...
  std::string inputs = "generator";   ///< generator | uniform
  bool no_episodes = false;
  bool no_projection = false;
  std::string observer = "physical-box";  ///< plain | physical-box | region-box
  int shard_runs = 1000;              ///< runs per item
};

struct SweepDesignOptions {
  double mu1 = 1e4;
  double z_scale = 0.1;
  double margin_factor = 1e-6;
  int witness_samples = 20000;
  bool find_witnesses = true;
  bool search = false;                ///< NLopt search over alpha (design)
  /// "protocol": Bw, Dw weighted by the item's layout on the scenario's training run
  /// (`rampart design --weights-from protocol`); empty: unweighted.
  std::string weights_from;
  int weights_horizon = 0;            ///< H [steps]; 0: the layout's longest sensor period
  /// Structured designs (`rampart design --p-bandwidth / --gain-radius`): P banded to this
  /// many cells, gains local to this many cells of each sensor; -1: dense.
  int p_bandwidth = -1;
  int gain_radius = -1;
  /// > 0: the SDP solver's iteration limit (`rampart design --solver-max-iterations`);
  /// 0: the solver's default (100).
  int solver_max_iterations = 0;
};

/// The "estimate" block: each certified item's observer (and the estimators named) on
/// a run of the scenario's estimation protocol, with the item's layout.
struct SweepEstimateOptions {
  /// "test": the scenario's seed, the tuned UKF / EnKF tuned on the training run;
  /// "training": the protocol's training seed (for choosing layouts; no tuned filters).
  std::string run = "test";
  /// EstimationStudyOptions keys; "observer" is always run and first.
  std::vector<std::string> estimators = {"observer"};
  bool projection = false;  ///< the observer's P-norm projection onto [0, rho_m]
  /// run "componentwise": the coverage of the componentwise bound (theorem C,
  /// docs/lmi-derivations.md "Componentwise bound") of the plain observer along `runs`
  /// protocol runs of `steps` steps (0: the scenario's steps), protocol seeds
  /// RunSeed(seed, r) as `rampart verify --protocol --componentwise`: the share of checked
  /// steps with max_i b_i[k] <= claim_level_veh_per_km (no estimators, no projection).
  int runs = 10;
  int steps = 0;
  uint64_t seed = 1;
  double claim_level_veh_per_km = 20.0;
  /// The bound also over windows of this many steps (`verify --componentwise-window`); 0: one step.
  int componentwise_window = 10;
};

struct SweepSpec {
  std::string source;                 ///< spec file path (messages)
  SweepTask task = SweepTask::kCertify;
  uint64_t seed = 1;
  std::string output;                 ///< results file (.csv or .jsonl), may be empty
  std::string gains_dir;              ///< design: certified gain files go here
  SweepDesignOptions design;
  VerifyCampaign verify;
  SweepEstimateOptions estimate;
  std::vector<SweepItem> items;
  /// The result columns of the task, in order.
  std::vector<std::string> Columns() const;
};

/// Parses and validates a spec. Relative paths are relative to `base_dir`. Throws
/// rampart::InputError(source, field, ...) for unknown keys, wrong types, empty grids,
/// missing files, no items.
SweepSpec ParseSweepSpec(const std::string& text, const std::string& source,
                         const std::filesystem::path& base_dir);
SweepSpec LoadSweepSpec(const std::string& path);

/// The spec of a `rampart verify` campaign run through the sweep runner: one item per
/// shard of campaign.shard_runs runs.
SweepSpec MakeVerifySweep(const VerifyCampaign& campaign);

/// The design request of a certify, design or estimate item, as RunSweepItem solves it:
/// the item's region, formulation, rate and layout (weighted: the layout is the context
/// scenario's own, see the "design" block) with the spec's design options. Throws
/// InputError naming the spec for a formulation or design options it cannot take.
design::DesignRequest MakeDesignRequest(const SweepSpec& spec, const SweepItem& item,
                                        const design::DesignContext& context);

/// Runs one item (single-threaded). Never throws: errors become status "error".
nlohmann::ordered_json RunSweepItem(const SweepSpec& spec, const SweepItem& item);

/// Runs verify runs [first_run, first_run + runs) of a campaign on `threads` threads.
/// Throws InputError / std::invalid_argument for a bad gain file or options.
verify::VerifySummary RunVerifyShard(const VerifyCampaign& campaign, int first_run, int runs, int threads);
/// The totals of a verify row back as a summary (for VerifySummary::AddShardTotals).
verify::VerifySummary VerifyTotalsFromRow(const nlohmann::ordered_json& row);

/// The results file. Rows are JSON objects with the spec's columns; the file is CSV
/// (header + rows) when the path ends in .csv, else JSON lines.
class SweepResults {
 public:
  /// Opens `path` (created when absent). Existing rows are kept when their key matches
  /// the spec's item of the same index; a trailing partial line (a kill mid-write) is
  /// dropped. Throws InputError when the file belongs to another spec.
  SweepResults(const std::string& path, const SweepSpec& spec);
  /// Items already finished.
  const std::set<int>& done() const { return done_; }
  /// Appends one row (one write of the whole line, then fsync). Thread-safe.
  void Append(const nlohmann::ordered_json& row);
  /// Rewrites the file with every row sorted by item (atomically).
  void Finalize();
  /// Rows so far, by item.
  std::vector<nlohmann::ordered_json> Rows() const;

 private:
  std::string FormatLine(const nlohmann::ordered_json& row) const;
  std::string path_;
  bool csv_ = false;
  std::vector<std::string> columns_;
  std::set<int> done_;
  std::vector<std::optional<nlohmann::ordered_json>> rows_;
  int fd_ = -1;
  mutable std::mutex mutex_;
};

/// Engine contract (threads here, MPI in the CLI): run `run(index)` for every index of
/// `pending`, hand each row to `sink` (serialised, on one thread / rank 0 only).
struct EngineOptions {
  int threads = 0;                    ///< 0: hardware concurrency
  double max_time_seconds = 0.0;      ///< 0: none; no item starts after the limit
  bool progress = true;               ///< one stderr line per finished item
};
struct EngineReport {
  int completed = 0;
  int workers = 0;
  bool time_limit_reached = false;
  double seconds = 0.0;
};
using ItemRunner = std::function<nlohmann::ordered_json(int index)>;
using RowSink = std::function<void(int index, const nlohmann::ordered_json& row)>;
EngineReport RunItemsOnThreads(const std::vector<int>& pending, const ItemRunner& run, const RowSink& sink,
                               const EngineOptions& options);
/// The progress line of one finished item.
std::string ProgressLine(int done, int total, const nlohmann::ordered_json& row);

}  // namespace rampart::sweep
