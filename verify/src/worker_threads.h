// Internal to rampart::verify: the thread pool of the randomized runs (linf_check.cc,
// coverage_check.cc), written once.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace rampart::verify::detail {

/// The threads to run `jobs` jobs on: `requested`, or the hardware's when 0, at most one a job.
inline int WorkerThreads(int requested, int jobs) {
  const int threads = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::min(threads, jobs);
}

/// Runs work(thread, next) on `threads` threads (the calling thread is thread 0); each takes
/// jobs with next.fetch_add(1) until it reaches `jobs`. The first exception stops the
/// hand-out; once every thread has ended it is rethrown as std::invalid_argument.
template <class Work>
void RunOnThreads(int threads, int jobs, const Work& work) {
  std::atomic<int> next{0};
  std::vector<std::string> errors(threads);
  auto guarded = [&](int thread) {
    try {
      work(thread, next);
    } catch (const std::exception& e) {
      errors[thread] = e.what();
      next.store(jobs);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (auto& th : pool) th.join();
  for (const std::string& e : errors)
    if (!e.empty()) throw std::invalid_argument(e);
}

}  // namespace rampart::verify::detail
