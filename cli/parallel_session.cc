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

#include "rampart/sweep/mpi_transport.h"

namespace rampart::cli {
namespace {

constexpr int kTagRequest = 1;  // worker -> rank 0: the previous item's row ("" at first)
constexpr int kTagAssign = 2;   // rank 0 -> worker: the next item, -1 to stop

}  // namespace

ParallelSession::ParallelSession() {
  // MPI's libraries are loaded only here, under an MPI starter (sweep/mpi_transport.h).
  if (!sweep::LaunchedByMpiStarter()) return;
  mpi_ = sweep::LoadMpiTransport();
  if (!mpi_) return;
  rank_ = mpi_->rank();
  size_ = mpi_->size();
}

ParallelSession::~ParallelSession() = default;

std::string ParallelSession::Describe(int threads) const {
  if (size_ > 1) return fmt::format("MPI, {} ranks", size_);
  return fmt::format("{} thread(s)", threads);
}

int ParallelSession::AgreeExitCode(int code) const {
  if (size_ > 1) mpi_->BroadcastInt(&code);
  return code;
}

void ParallelSession::Broadcast(std::string* text) const {
  if (size_ > 1) mpi_->BroadcastText(text);
}

void ParallelSession::Abort(int code) const {
  if (size_ > 1) mpi_->Abort(code);
}

sweep::EngineReport ParallelSession::Run(const std::vector<int>& pending, const sweep::ItemRunner& run,
                                          const sweep::RowSink& sink, const sweep::EngineOptions& options) {
  if (size_ <= 1) return sweep::RunItemsOnThreads(pending, run, sink, options);
  sweep::EngineReport report;
  report.workers = size_;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  if (rank_ != 0) {
    // Worker: ask, run, send the row back with the next request.
    std::string row_text;
    for (;;) {
      mpi_->SendText(0, kTagRequest, row_text);
      const int index = mpi_->ReceiveInt(0, kTagAssign);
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
      std::cerr << sweep::ProgressLine(report.completed, static_cast<int>(pending.size()), row) << "\n";
  };
  std::thread local([&] {
    for (int index; (index = take()) >= 0;) deliver(index, run(index));
  });
  int active = size_ - 1;
  std::string buffer;
  while (active > 0) {
    int source = -1;
    if (!mpi_->TryReceiveText(kTagRequest, &source, &buffer)) {
      // Polling with a short sleep: a blocking receive would spin a core Open MPI's way.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    if (!buffer.empty()) {
      const nlohmann::ordered_json row = nlohmann::ordered_json::parse(buffer);
      deliver(row.at("item").get<int>(), row);
    }
    const int index = take();
    mpi_->SendInt(source, kTagAssign, index);
    if (index < 0) --active;
  }
  local.join();
  if (!failure.empty()) throw std::runtime_error(failure);
  report.time_limit_reached = out_of_time && report.completed < static_cast<int>(pending.size());
  report.seconds = elapsed();
  return report;
}

}  // namespace rampart::cli
