// SDPLIB benchmark: rampart's SDP solver against csdp, sdpa and dsdp5 (Debian
// packages, run as subprocesses on the same files in the same run).
//
//   sdplib_bench [--sdplib DIR] [--dir EXTRA_DIR]... [--only NAME]... [--repeat K]
//
// For each .dat-s file prints each solver's objective (SDPA sign convention: c'x of
// min c'x s.t. sum F_i x_i - F_0 >= 0), iterations, wall seconds and two time ratios:
// rampart / csdp with rampart's in-process time (reading the file and solving), and
// rampart / best with rampart timed as a whole process (`rampart sdp FILE`, start-up
// included, as the peers are) against the fastest of csdp, sdpa and dsdp5 that reached a
// verdict (an optimum or an infeasibility certificate; not a partial or feasible-only
// stop). Every time is the best of K runs (default 3). Peer objectives are parsed from
// their output.
// Each peer run happens in a fresh temporary directory, removed afterwards (dsdp5 writes
// results-dsdp-5.8 and sdpa its -o file into the working directory); its creation and
// removal are outside the timed interval.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/sdp/sdpa_io.h"
#include "rampart/sdp/solver.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Result {
  bool ran = false;
  std::string status = "-";
  double objective = 0.0;
  int iterations = -1;
  double seconds = 0.0;
};

/// A directory made by mkdtemp under the system temporary directory, removed (with its
/// contents) by the destructor. path() is empty when it could not be made.
class ScratchDirectory {
 public:
  ScratchDirectory() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "rampart_sdplib_bench_XXXXXX").string();
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~ScratchDirectory() {
    if (path_.empty()) return;
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Runs `command` through the shell with working directory `dir` (so the file paths in
/// it must be absolute); returns stdout and stderr, and the wall time of the run in
/// `seconds` (from popen to pclose, as before the working directory was added).
std::string RunCommand(const std::string& command, const std::string& dir, double* seconds) {
  if (dir.empty()) {
    *seconds = 0.0;
    return "could not create a temporary directory";
  }
  const std::string line = "cd '" + dir + "' && " + command + " 2>&1";
  const Clock::time_point t0 = Clock::now();
  FILE* pipe = popen(line.c_str(), "r");
  std::string out;
  if (pipe != nullptr) {
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) out.append(buf, n);
    pclose(pipe);
  }
  *seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

bool Search(const std::string& text, const std::string& pattern, std::string* group) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) return false;
  *group = m[1].str();
  return true;
}

std::string LastMatch(const std::string& text, const std::string& pattern) {
  std::string last;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    last = (*it)[1].str();
  }
  return last;
}

std::string Absolute(const std::string& file) {
  return std::filesystem::absolute(file).string();
}

// Runs a peer solver's command line in a scratch directory: a Result with its time, and
// its output in *out.
Result RunPeer(const std::string& command, std::string* out) {
  Result r;
  const ScratchDirectory dir;
  *out = RunCommand(command, dir.path(), &r.seconds);
  r.ran = true;
  return r;
}

Result RunCsdp(const std::string& file) {
  std::string out, g;
  Result r = RunPeer("/usr/bin/csdp '" + Absolute(file) + "'", &out);
  // CSDP's primal is our dual (max tr(F_0 Y)); same sign.
  if (Search(out, R"(Dual objective value:\s*(\S+))", &g)) r.objective = std::stod(g);
  const std::string it = LastMatch(out, R"(Iter:\s*(\d+))");
  if (!it.empty()) r.iterations = std::stoi(it);
  if (out.find("SDP solved") != std::string::npos) r.status = "solved";
  else if (out.find("primal infeasible") != std::string::npos) r.status = "dual-inf";  // CSDP's primal = our dual
  else if (out.find("dual infeasible") != std::string::npos) r.status = "primal-inf";
  else if (out.find("Partial Success") != std::string::npos) r.status = "partial";
  else r.status = "failed";
  return r;
}

Result RunSdpa(const std::string& file) {
  std::string out, g;
  Result r = RunPeer("/usr/bin/sdpa -ds '" + Absolute(file) + "' -o sdpa.out", &out);
  if (Search(out, R"(objValPrimal\s*=\s*(\S+))", &g)) r.objective = std::stod(g);
  if (Search(out, R"(Iteration\s*=\s*(\d+))", &g)) r.iterations = std::stoi(g);
  if (Search(out, R"(phase\.value\s*=\s*(\S+))", &g)) r.status = g;
  return r;
}

Result RunDsdp(const std::string& file) {
  std::string out, g;
  Result r = RunPeer("/usr/bin/dsdp5 '" + Absolute(file) + "'", &out);
  // DSDP maximises -c'x: its "DSDP Solution" is -(our primal objective).
  if (Search(out, R"(DSDP Solution:\s*(\S+))", &g)) r.objective = -std::stod(g);
  const std::string it = LastMatch(out, R"(\n\s*(\d+)\s+-?\d\.\d+e[+-]\d+)");
  if (!it.empty()) r.iterations = std::stoi(it);
  if (out.find("DSDP Converged") != std::string::npos) r.status = "converged";
  if (out.find("Dual Infeasible") != std::string::npos) r.status = "primal-unbd/dual-inf";
  if (out.find("Primal Infeasible") != std::string::npos) r.status = "primal-inf";
  return r;
}

Result RunRampart(const std::string& file, rampart::sdp::SolverSummary* summary) {
  Result r;
  const Clock::time_point t0 = Clock::now();
  const rampart::sdp::Problem p = rampart::sdp::ReadSdpa(file);
  *summary = rampart::sdp::Solve(p, rampart::sdp::SolverOptions{}, nullptr);
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.ran = true;
  r.objective = summary->primal_objective;
  r.iterations = summary->iterations;
  r.status = rampart::sdp::ToString(summary->status);
  return r;
}

// `rampart sdp FILE` as a whole process, timed like the peers (the binary is the build's).
Result RunRampartProcess(const std::string& file) {
  std::string out, g;
  Result r = RunPeer(std::string("'") + RAMPART_CLI_PATH + "' sdp '" + Absolute(file) + "'", &out);
  if (Search(out, R"(rampart::sdp:\s*(\w+))", &g)) r.status = g;
  return r;
}

// A peer's status that is a verdict: an optimum, or a certificate of infeasibility (in
// the peer's own primal/dual words); pFEAS, dFEAS, partial stops and failures are not.
bool IsVerdict(const Result& r) {
  static const std::vector<std::string> verdicts = {"solved", "pdOPT", "pdFEAS", "converged", "primal-inf",
                                                    "dual-inf", "pUNBD", "dUNBD", "pdINF", "primal-unbd/dual-inf"};
  return r.ran && std::find(verdicts.begin(), verdicts.end(), r.status) != verdicts.end();
}

template <class F>
Result Best(int repeat, F run) {
  Result best = run();
  for (int k = 1; k < repeat; ++k) {
    Result r = run();
    if (r.seconds < best.seconds) best = r;
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sdplib = RAMPART_SDPLIB_DIR;
  std::vector<std::string> extra_dirs, only;
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sdplib" && i + 1 < argc) sdplib = argv[++i];
    else if (a == "--dir" && i + 1 < argc) extra_dirs.push_back(argv[++i]);
    else if (a == "--only" && i + 1 < argc) only.push_back(argv[++i]);
    else if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else {
      fmt::print(stderr, "usage: {} [--sdplib DIR] [--dir DIR]... [--only NAME]... [--repeat K]\n", argv[0]);
      return 2;
    }
  }
  std::vector<std::string> files;
  std::vector<std::string> dirs = {sdplib};
  dirs.insert(dirs.end(), extra_dirs.begin(), extra_dirs.end());
  for (const std::string& d : dirs) {
    if (!std::filesystem::is_directory(d)) {
      fmt::print(stderr, "skipping {}: not a directory\n", d);
      continue;
    }
    std::vector<std::string> here;
    for (const auto& e : std::filesystem::directory_iterator(d)) {
      if (e.path().extension() == ".dat-s") {
        const std::string stem = e.path().stem().string();
        if (only.empty() || std::find(only.begin(), only.end(), stem) != only.end()) {
          here.push_back(e.path().string());
        }
      }
    }
    std::sort(here.begin(), here.end());
    files.insert(files.end(), here.begin(), here.end());
  }
  fmt::print("{:<10} | {:>16} {:>3} {:>8} {:>14} | {:>16} {:>3} {:>8} | {:>16} {:>3} {:>8} | {:>16} {:>3} {:>8} | {:>6} | {:>8} {:>6}\n",
             "problem", "rampart obj", "it", "s", "status", "csdp obj", "it", "s", "sdpa obj", "it",
             "s", "dsdp5 obj", "it", "s", "r/csdp", "process", "r/best");
  double worst = 0.0, worst_best = 0.0;
  std::string worst_best_name;
  for (const std::string& f : files) {
    const std::string name = std::filesystem::path(f).stem().string();
    rampart::sdp::SolverSummary summary;
    Result ours;
    try {
      ours = Best(repeat, [&] { return RunRampart(f, &summary); });
    } catch (const std::exception& e) {
      fmt::print("{:<10} | rampart error: {}\n", name, e.what());
      continue;
    }
    const Result csdp = Best(repeat, [&] { return RunCsdp(f); });
    const Result sdpa = Best(repeat, [&] { return RunSdpa(f); });
    const Result dsdp = Best(repeat, [&] { return RunDsdp(f); });
    const Result process = Best(repeat, [&] { return RunRampartProcess(f); });
    const double ratio = csdp.seconds > 0 ? ours.seconds / csdp.seconds : 0.0;
    double best_peer = 0.0;
    for (const Result* r : {&csdp, &sdpa, &dsdp})
      if (IsVerdict(*r) && (best_peer == 0.0 || r->seconds < best_peer)) best_peer = r->seconds;
    const double ratio_best = best_peer > 0.0 ? process.seconds / best_peer : 0.0;
    if (ratio_best > worst_best) {
      worst_best = ratio_best;
      worst_best_name = name;
    }
    // A peer that did not report an optimum shows its status instead of an objective.
    auto obj = [](const Result& r) {
      const bool optimal = r.status == "solved" || r.status == "pdOPT" || r.status == "converged" ||
                           r.status == "Solved";
      return optimal ? fmt::format("{:.9g}", r.objective) : r.status;
    };
    worst = std::max(worst, ratio);
    fmt::print("{:<10} | {:>16.9g} {:>3} {:>8.4f} {:>14} | {:>16} {:>3} {:>8.4f} | {:>16} {:>3} {:>8.4f} | {:>16} {:>3} {:>8.4f} | {:>6.2f} | {:>8.4f} {:>6}\n",
               name, ours.objective, ours.iterations, ours.seconds, ours.status, obj(csdp),
               csdp.iterations, csdp.seconds, obj(sdpa), sdpa.iterations, sdpa.seconds,
               obj(dsdp), dsdp.iterations, dsdp.seconds, ratio, process.seconds,
               best_peer > 0.0 ? fmt::format("{:.2f}", ratio_best) : "-");
    std::fflush(stdout);
  }
  fmt::print("worst time ratio rampart/csdp: {:.2f}\n", worst);
  fmt::print("worst time ratio rampart (whole process) / best peer with a verdict: {:.2f} ({})\n", worst_best,
             worst_best_name);
  return 0;
}
