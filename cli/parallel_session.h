// The engine of the sweep runner for the CLI (docs/sweeps.md): threads in one process,
// or, when rampart was built with MPI and started by mpirun or srun, items handed out
// dynamically over the ranks, rank 0 writing the results. MPI is loaded only then
// (rampart/sweep/mpi_transport.h).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rampart/sweep/mpi_transport.h"
#include "rampart/sweep/sweep.h"

namespace rampart::cli {

/// MPI initialised for the lifetime of the object when the process was launched by an
/// MPI starter (mpirun, srun) and rampart was built with MPI; otherwise one rank.
class ParallelSession {
 public:
  ParallelSession();
  ~ParallelSession();
  ParallelSession(const ParallelSession&) = delete;
  ParallelSession& operator=(const ParallelSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_root() const { return rank_ == 0; }

  /// Runs the items of `pending` (known on rank 0; other ranks ignore it): on threads
  /// with one rank, else over the ranks (one item at a time per rank; rank 0 serves the
  /// others from its main thread and runs items on a second thread). `sink` is called
  /// on rank 0 only, one row at a time. The report is rank 0's.
  sweep::EngineReport Run(const std::vector<int>& pending, const sweep::ItemRunner& run,
                           const sweep::RowSink& sink, const sweep::EngineOptions& options);
  /// Rank 0's `text` on every rank (no-op with one rank).
  void Broadcast(std::string* text) const;
  /// Rank 0's exit code, on every rank.
  int AgreeExitCode(int code) const;
  /// With several ranks, ends every rank with `code` (an error on rank 0 alone, e.g. a
  /// results file of another spec, would otherwise leave the others waiting).
  void Abort(int code) const;
  /// "threads" or "MPI, K ranks".
  std::string Describe(int threads) const;

 private:
  std::unique_ptr<sweep::MpiTransport> mpi_;  ///< set under an MPI starter
  int rank_ = 0, size_ = 1;
};

}  // namespace rampart::cli
