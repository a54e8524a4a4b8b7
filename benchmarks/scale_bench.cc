// Corridor-scale benchmark: the observer design of a corridor of N sections (ramps at every
// third section, section sensors every fourth, every ramp measured; `rampart scenario
// corridor --sections N --ramp-every 3 --sensor-every 4`), multiplier formulation on the
// uncongested region at alpha = 0.05 (certifiable at every N), solved
//   dense ours        the dense formulation (P and L dense), our solver;
//   structured ours   P banded (--bandwidth cells) and gains local (--radius cells), our
//                     solver with its automatic sparse path (chordal conversion);
//   structured dense  the same structured problem, our solver with the sparse path off;
//   csdp, sdpa        the same structured problem (exported .dat-s, equilibrated as ours).
// Every run is its own process (fork; peers by exec) with a wall-time limit; peak memory is
// that process's maximum resident set (wait4). Printed per N and method: states, variables,
// LMI order, largest clique, seconds, peak MiB, iterations, mu, status; then the ratio of
// structured ours to the best of csdp and sdpa, and the exponents of time and memory in N.
//
//   scale_bench [--sizes 10,20,40,100,200,500] [--max-seconds 600] [--dense-max 40]
//               [--bandwidth 2] [--radius 2] [--peers-max 500] [--csv FILE]
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/design/sdp_backend.h"
#include "rampart/model/corridor.h"
#include "rampart/sdp/sdpa_io.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace sdp = rampart::sdp;

namespace {

using Clock = std::chrono::steady_clock;

// One method's row at one size, as the table prints it.
struct Run {
  std::string status = "-";  ///< the solver's status, or "-" when it did not run
  double seconds = 0.0;      ///< wall time of the whole child process
  double peak_mib = 0.0;     ///< the child's peak resident memory (ru_maxrss)
  int iterations = -1;       ///< -1: not reported
  double mu = 0.0;           ///< the certified bound, ours only
  int variables = 0;         ///< free variables m of the SDP
  int order = 0;             ///< total order of the LMI blocks
  int largest_clique = 0;    ///< chordal path only
  std::string note;          ///< a time-out, a crash, or the SDPA file a peer read
};

// Runs `child` (which writes one line to fd) in a forked process, or execs argv when
// `argv` is nonempty (its stdout and stderr read back); kills it after max_seconds.
std::string Isolated(const std::function<void(int)>& child, const std::vector<std::string>& argv,
                     double max_seconds, double* seconds, double* peak_mib, bool* timed_out) {
  int fds[2];
  if (pipe(fds) != 0) return "";
  const Clock::time_point t0 = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    if (!argv.empty()) {
      dup2(fds[1], 1);
      dup2(fds[1], 2);
      std::vector<char*> args;
      for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    child(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  fcntl(fds[0], F_SETFL, O_NONBLOCK);
  std::string out;
  *timed_out = false;
  for (;;) {
    const double left = max_seconds - std::chrono::duration<double>(Clock::now() - t0).count();
    if (left <= 0) {
      kill(pid, SIGKILL);
      *timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    poll(&p, 1, static_cast<int>(std::min(left, 1.0) * 1000) + 1);
    char buf[4096];
    const ssize_t n = read(fds[0], buf, sizeof(buf));
    if (n > 0) out.append(buf, n);
    if (n == 0) break;  // the child closed its end
  }
  close(fds[0]);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  *seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  *peak_mib = ru.ru_maxrss / 1024.0;
  return out;
}

void WriteLine(int fd, const std::string& s) {
  const std::string line = s + "\n";
  ssize_t off = 0;
  while (off < static_cast<ssize_t>(line.size())) {
    const ssize_t w = write(fd, line.data() + off, line.size() - off);
    if (w <= 0) break;
    off += w;
  }
}

struct Setup {
  rm::Scenario scenario;
  rd::DesignContext context;
  rm::ActmModel model;
  rm::Region region;
  explicit Setup(int sections)
      : scenario(Make(sections)),
        context(rd::MakeDesignContext(scenario)),
        model(scenario.network),
        region(rd::MakeRegion("uncongested", model, context.inputs)) {}
  static rm::Scenario Make(int sections) {
    rm::CorridorSpec spec;
    spec.num_sections = sections;
    spec.ramp_every = 3;
    spec.sensor_every = 4;
    spec.steps = 100;
    return rm::GenerateCorridor(spec);
  }
  rd::ObserverProblem Problem(int bandwidth, int radius) const {
    rd::ProblemOptions o;
    o.lipschitz_samples = 0;
    o.p_bandwidth_cells = bandwidth;
    o.gain_radius_cells = radius;
    return rd::MakeObserverProblem(model, context.inputs, scenario.sensors.OutputMatrix(scenario.network), region, o,
                                   nullptr);
  }
};

rd::DesignOptions Options(bool sparse_path) {
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  o.alpha = 0.05;
  o.backend.solver.chordal = sparse_path ? sdp::ChordalMode::kAutomatic : sdp::ChordalMode::kOff;
  return o;
}

// Ours: design (compile, equilibrate, solve, recheck) in a child; one line back.
Run Ours(const Setup& s, int bandwidth, int radius, bool sparse_path, double max_seconds) {
  Run r;
  bool timed_out = false;
  const std::string out = Isolated(
      [&](int fd) {
        const rd::ObserverProblem d = s.Problem(bandwidth, radius);
        rd::GainFile g;
        const rd::DesignSummary ds = rd::SolveTheoremOne(d, Options(sparse_path), &g);
        WriteLine(fd, fmt::format("{} {} {} {} {} {:.10g} {}", rd::ToString(ds.status), ds.solver.iterations,
                                  ds.num_variables, ds.lmi_size, ds.solver.largest_clique, ds.mu,
                                  ds.solver.chordal_used ? "chordal" : "dense"));
      },
      {}, max_seconds, &r.seconds, &r.peak_mib, &timed_out);
  std::istringstream in(out);
  std::string path;
  if (!(in >> r.status >> r.iterations >> r.variables >> r.order >> r.largest_clique >> r.mu >> path)) {
    r.status = timed_out ? "timeout" : "failed";
    r.note = timed_out ? fmt::format("> {:.0f} s", max_seconds) : "child died (memory?)";
    return r;
  }
  r.note = path;
  return r;
}

std::string Match(const std::string& text, const std::string& pattern) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(pattern)) ? m[1].str() : "";
}

std::string LastMatch(const std::string& text, const std::string& pattern) {
  std::string last;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    last = (*it)[1].str();
  return last;
}

Run Peer(const std::string& name, const std::string& file, double sigma, double max_seconds) {
  Run r;
  bool timed_out = false;
  const std::string dir = std::filesystem::path(file).parent_path().string();
  const std::vector<std::string> argv =
      name == "csdp" ? std::vector<std::string>{"/usr/bin/csdp", file}
                     : std::vector<std::string>{"/usr/bin/sdpa", "-ds", file, "-o", dir + "/sdpa.out"};
  if (!std::filesystem::exists(argv[0])) {
    r.status = "absent";
    return r;
  }
  const std::string out = Isolated({}, argv, max_seconds, &r.seconds, &r.peak_mib, &timed_out);
  if (timed_out) {
    r.status = "timeout";
    r.note = fmt::format("> {:.0f} s", max_seconds);
    return r;
  }
  std::string obj;
  if (name == "csdp") {
    obj = Match(out, R"(Dual objective value:\s*(\S+))");
    const std::string it = LastMatch(out, R"(Iter:\s*(\d+))");
    if (!it.empty()) r.iterations = std::stoi(it);
    r.status = out.find("SDP solved") != std::string::npos ? "solved" : "failed";
  } else {
    obj = Match(out, R"(objValPrimal\s*=\s*(\S+))");
    const std::string it = Match(out, R"(Iteration\s*=\s*(\d+))");
    if (!it.empty()) r.iterations = std::stoi(it);
    r.status = Match(out, R"(phase\.value\s*=\s*(\S+))");
    if (r.status.empty()) r.status = "failed";
  }
  // The objective of the equilibrated problem is (mu0' + mu2) / sigma; mu = sqrt(mu0' + mu2).
  if (!obj.empty()) r.mu = std::sqrt(std::max(0.0, std::stod(obj) * sigma));
  return r;
}

std::vector<int> ParseSizes(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) out.push_back(std::stoi(tok));
  return out;
}

// Least-squares slope of log y against log x over the points with y > 0.
double Exponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (!(y[i] > 0)) continue;
    const double a = std::log(x[i]), b = std::log(y[i]);
    sx += a;
    sy += b;
    sxx += a * a;
    sxy += a * b;
    ++k;
  }
  if (k < 2) return NAN;
  return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {10, 20, 40, 100, 200, 500};
  double max_seconds = 600;
  int dense_max = 40, peers_max = 500, bandwidth = 2, radius = 2;
  std::string csv;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--sizes") sizes = ParseSizes(v);
    else if (k == "--max-seconds") max_seconds = std::stod(v);
    else if (k == "--dense-max") dense_max = std::stoi(v);
    else if (k == "--peers-max") peers_max = std::stoi(v);
    else if (k == "--bandwidth") bandwidth = std::stoi(v);
    else if (k == "--radius") radius = std::stoi(v);
    else if (k == "--csv") csv = v;
    else {
      std::cerr << "scale_bench: unknown option " << k << "\n";
      return 2;
    }
  }
  std::string scratch = (std::filesystem::temp_directory_path() / "rampart_scale_bench_XXXXXX").string();
  if (mkdtemp(scratch.data()) == nullptr) return 1;
  std::ofstream table;
  if (!csv.empty()) {
    table.open(csv);
    table << "N,n,method,status,variables,order,largest_clique,seconds,peak_mib,iterations,mu\n";
  }
  fmt::print("corridor: ramps every 3rd section, section sensors every 4th, every ramp measured; multiplier, "
             "uncongested, alpha = 0.05; structured: P bandwidth {} cells, gains within {} cells; limit {:.0f} s\n",
             bandwidth, radius, max_seconds);
  fmt::print("{:>4} {:>5} {:<17} {:<14} {:>7} {:>6} {:>6} {:>9} {:>8} {:>4} {:>11} {}\n", "N", "n", "method", "status",
             "vars", "order", "clique", "seconds", "MiB", "it", "mu", "note");
  std::vector<double> xs, t_ours, m_ours;
  for (int N : sizes) {
    const Setup s(N);
    const int n = s.scenario.network.NumStates();
    std::vector<std::pair<std::string, Run>> runs;
    if (N <= dense_max) runs.emplace_back("dense ours", Ours(s, -1, -1, true, max_seconds));
    const Run ours = Ours(s, bandwidth, radius, true, max_seconds);
    runs.emplace_back("structured ours", ours);
    runs.emplace_back("structured dense", Ours(s, bandwidth, radius, false, max_seconds));
    double best_peer = 0.0;
    if (N <= peers_max) {
      // The structured problem as our backend sees it: compiled and equilibrated.
      const rd::TheoremOneProgram t =
          rd::BuildNormalised(s.Problem(bandwidth, radius), rd::Formulation::kMultiplier, 0.05, 1e-5);
      const rd::CompiledLmiProgram c = t.program.Compile();
      const rd::Equilibration e = rd::ComputeEquilibration(c.problem);
      const std::string file = fmt::format("{}/corridor_{}.dat-s", scratch, N);
      sdp::WriteSdpa(e.Apply(c.problem), file);
      for (const std::string peer : {"csdp", "sdpa"}) {
        Run r = Peer(peer, file, e.objective_scale, max_seconds);
        r.variables = c.problem.num_variables();
        r.order = c.problem.blocks[t.decrease_block].size;
        // SDPA's pdFEAS (primal and dual feasible, gap above its tolerance) counts as a
        // verdict: on these problems its objective agrees with the others' to 6 digits,
        // and leaving it out would compare with CSDP alone.
        const bool verdict = r.status == "solved" || r.status == "pdOPT" || r.status == "pdFEAS";
        if (verdict && (best_peer == 0.0 || r.seconds < best_peer))
          best_peer = r.seconds;
        runs.emplace_back(peer, r);
      }
      std::filesystem::remove(file);
    }
    for (const auto& [method, r] : runs) {
      fmt::print("{:>4} {:>5} {:<17} {:<14} {:>7} {:>6} {:>6} {:>9.2f} {:>8.0f} {:>4} {:>11.6g} {}\n", N, n, method,
                 r.status, r.variables, r.order, r.largest_clique, r.seconds, r.peak_mib, r.iterations, r.mu, r.note);
      if (table.is_open())
        table << fmt::format("{},{},{},{},{},{},{},{:.3f},{:.1f},{},{:.10g}\n", N, n, method, r.status, r.variables,
                             r.order, r.largest_clique, r.seconds, r.peak_mib, r.iterations, r.mu);
    }
    if (best_peer > 0.0 && ours.status == "Certified")
      fmt::print("{:>4} ratio structured ours / best of csdp, sdpa: {:.3f}\n", N, ours.seconds / best_peer);
    std::cout.flush();
    if (ours.status == "Certified") {
      xs.push_back(N);
      t_ours.push_back(ours.seconds);
      m_ours.push_back(ours.peak_mib);
    }
  }
  fmt::print("structured ours: time ~ N^{:.2f}, peak memory ~ N^{:.2f} (least squares over the certified sizes)\n",
             Exponent(xs, t_ours), Exponent(xs, m_ours));
  std::filesystem::remove_all(scratch);
  return 0;
}
