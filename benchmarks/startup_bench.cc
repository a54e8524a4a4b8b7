// Start-up benchmark: the `rampart` program as a whole process against `csdp` (Debian
// coinor-csdp) in the same run, as docs/benchmarks.md "Start-up" reports it.
//
//   startup_bench [--runs N] [--rampart PATH] [--problem FILE.dat-s]
//
// Commands, each run N times (default 100) in turn, output discarded:
//   rampart --help
//   rampart sdp --max-iterations 1 FILE   (one interior-point iteration)
//   csdp FILE                             (param.csdp: maxiter=1, one iteration)
//   /bin/true                             (the cost of fork + exec + wait itself)
// and prints, per command, the median and the 10 % / 90 % quantiles of the wall time of
// fork + exec + wait, and the median user + system CPU time of the child, then the
// ratios of rampart's medians to csdp's. FILE defaults to SDPLIB's truss1
// (RAMPART_SDPLIB_DIR); csdp runs in a temporary folder holding its param.csdp.
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Timing {
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
};

/// One run of `argv` in `directory`, stdout and stderr to /dev/null.
Timing RunOnce(const std::vector<std::string>& argv, const fs::path& directory) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    if (!directory.empty() && chdir(directory.c_str()) != 0) _exit(126);
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  Timing t;
  t.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  t.cpu_seconds = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) >= 126) {
    std::fprintf(stderr, "startup_bench: %s did not run (status %d)\n", argv[0].c_str(), status);
    std::exit(1);
  }
  return t;
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

struct Row {
  std::string name;
  double wall_median = 0.0, wall_p10 = 0.0, wall_p90 = 0.0, cpu_median = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  int runs = 100;
  std::string rampart = RAMPART_CLI_PATH;
  std::string problem = std::string(RAMPART_SDPLIB_DIR) + "/truss1.dat-s";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--runs") runs = std::max(1, std::atoi(argv[i + 1]));
    else if (flag == "--rampart") rampart = argv[i + 1];
    else if (flag == "--problem") problem = argv[i + 1];
  }
  if (!fs::exists(problem)) {
    std::fprintf(stderr, "startup_bench: %s not found (--problem FILE.dat-s)\n", problem.c_str());
    return 2;
  }
  problem = fs::absolute(problem).string();
  const fs::path csdp_dir = fs::temp_directory_path() / fmt::format("rampart-startup-{}", getpid());
  fs::create_directories(csdp_dir);
  std::ofstream(csdp_dir / "param.csdp") << "maxiter=1\n";

  struct Command {
    std::string name;
    std::vector<std::string> argv;
    fs::path directory;
  };
  const std::vector<Command> commands = {
      {"rampart --help", {rampart, "--help"}, {}},
      {"rampart sdp (1 iteration)", {rampart, "sdp", "--max-iterations", "1", problem}, {}},
      {"csdp (1 iteration)", {"csdp", problem}, csdp_dir},
      {"/bin/true", {"/bin/true"}, {}},
  };
  // Interleaved rounds: every command sees the same machine load.
  std::vector<std::vector<Timing>> times(commands.size());
  for (int r = 0; r < runs; ++r)
    for (size_t c = 0; c < commands.size(); ++c) times[c].push_back(RunOnce(commands[c].argv, commands[c].directory));
  fs::remove_all(csdp_dir);

  std::vector<Row> rows;
  for (size_t c = 0; c < commands.size(); ++c) {
    std::vector<double> wall, cpu;
    for (const Timing& t : times[c]) {
      wall.push_back(1e3 * t.wall_seconds);
      cpu.push_back(1e3 * t.cpu_seconds);
    }
    rows.push_back({commands[c].name, Quantile(wall, 0.5), Quantile(wall, 0.1), Quantile(wall, 0.9), Quantile(cpu, 0.5)});
  }
  fmt::print("{} runs each, interleaved; problem {}\n", runs, problem);
  fmt::print("{:<28} {:>12} {:>10} {:>10} {:>12}\n", "command", "wall median", "p10", "p90", "cpu median");
  for (const Row& r : rows)
    fmt::print("{:<28} {:>9.2f} ms {:>7.2f} ms {:>7.2f} ms {:>9.2f} ms\n", r.name, r.wall_median, r.wall_p10, r.wall_p90,
               r.cpu_median);
  const Row& csdp = rows[2];
  fmt::print("ratio rampart --help / csdp: wall {:.2f}, cpu {:.2f}\n", rows[0].wall_median / csdp.wall_median,
             rows[0].cpu_median / csdp.cpu_median);
  fmt::print("ratio rampart sdp / csdp:    wall {:.2f}, cpu {:.2f}\n", rows[1].wall_median / csdp.wall_median,
             rows[1].cpu_median / csdp.cpu_median);
  return 0;
}
