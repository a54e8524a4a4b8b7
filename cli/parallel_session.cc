// Thread and MPI engines of the sweep runner (cli/parallel_session.h, docs/sweeps.md).
#include "parallel_session.h"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#ifdef RAMPART_HAVE_MPI
#include <mpi.h>
#endif

namespace rampart::cli {
namespace {

#ifdef RAMPART_HAVE_MPI
constexpr int kTagRequest = 1;  // worker -> rank 0: the previous item's row ("" at first)
constexpr int kTagAssign = 2;   // rank 0 -> worker: the next item, -1 to stop

/// Launched by mpirun (Open MPI) or srun (PMIx / PMI): the environment says so.
bool LaunchedByMpiStarter() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}
#endif

}  // namespace

ParallelSession::ParallelSession() {
#ifdef RAMPART_HAVE_MPI
  if (!LaunchedByMpiStarter()) return;
  int provided = 0;
  // Only the main thread calls MPI (rank 0's item thread does not).
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
#endif
}

ParallelSession::~ParallelSession() {
#ifdef RAMPART_HAVE_MPI
  if (initialised_) MPI_Finalize();
#endif
}

std::string ParallelSession::Describe(int threads) const {
  if (size_ > 1) return fmt::format("MPI, {} ranks", size_);
  return fmt::format("{} thread(s)", threads);
}

int ParallelSession::AgreeExitCode(int code) const {
#ifdef RAMPART_HAVE_MPI
  if (size_ > 1) MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
  return code;
}

void ParallelSession::Broadcast(std::string* text) const {
#ifdef RAMPART_HAVE_MPI
  if (size_ <= 1) return;
  long size = static_cast<long>(text->size());
  MPI_Bcast(&size, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  text->resize(static_cast<size_t>(size));
  MPI_Bcast(text->data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD);
#endif
  (void)text;
}

void ParallelSession::Abort(int code) const {
#ifdef RAMPART_HAVE_MPI
  if (size_ > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  (void)code;
}

verify::EngineReport ParallelSession::Run(const std::vector<int>& pending, const verify::ItemRunner& run,
                                          const verify::RowSink& sink, const verify::EngineOptions& options) {
  if (size_ <= 1) return verify::RunItemsOnThreads(pending, run, sink, options);
#ifdef RAMPART_HAVE_MPI
  verify::EngineReport report;
  report.workers = size_;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  if (rank_ != 0) {
    // Worker: ask, run, send the row back with the next request.
    std::string row_text;
    for (;;) {
      MPI_Send(row_text.data(), static_cast<int>(row_text.size()), MPI_CHAR, 0, kTagRequest, MPI_COMM_WORLD);
      int index = -1;
      MPI_Recv(&index, 1, MPI_INT, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (index < 0) break;
      row_text = run(index).dump();
      ++report.completed;
    }
    report.seconds = elapsed();
    return report;
  }
  // Rank 0: items from one counter, shared by the serving loop and the local item thread.
  std::atomic<size_t> next{0};
  std::atomic<bool> out_of_time{false};
  std::mutex sink_mutex;
  std::string failure;
  auto take = [&]() -> int {
    if (options.max_time_seconds > 0 && elapsed() > options.max_time_seconds) {
      out_of_time = true;
      return -1;
    }
    const size_t k = next.fetch_add(1);
    return k < pending.size() ? pending[k] : -1;
  };
  auto deliver = [&](int index, const nlohmann::ordered_json& row) {
    std::lock_guard<std::mutex> lock(sink_mutex);
    if (!failure.empty()) return;
    try {
      sink(index, row);
    } catch (const std::exception& e) {
      failure = e.what();
      next = pending.size();
      return;
    }
    ++report.completed;
    if (options.progress)
      std::cerr << verify::ProgressLine(report.completed, static_cast<int>(pending.size()), row) << "\n";
  };
  std::thread local([&] {
    for (int index; (index = take()) >= 0;) deliver(index, run(index));
  });
  int active = size_ - 1;
  std::string buffer;
  while (active > 0) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      // Polling with a short sleep: a blocking receive would spin a core Open MPI's way.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    buffer.resize(count);
    MPI_Recv(buffer.data(), count, MPI_CHAR, status.MPI_SOURCE, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (count > 0) {
      const nlohmann::ordered_json row = nlohmann::ordered_json::parse(buffer);
      deliver(row.at("item").get<int>(), row);
    }
    int index = take();
    MPI_Send(&index, 1, MPI_INT, status.MPI_SOURCE, kTagAssign, MPI_COMM_WORLD);
    if (index < 0) --active;
  }
  local.join();
  if (!failure.empty()) throw std::runtime_error(failure);
  report.time_limit_reached = out_of_time && report.completed < static_cast<int>(pending.size());
  report.seconds = elapsed();
  return report;
#else
  return verify::RunItemsOnThreads(pending, run, sink, options);
#endif
}

}  // namespace rampart::cli
