// Observer-design benchmark: the same compiled SDP solved by our solver and by csdp
// (on the exported .dat-s), same run, as a ratio; then the wall time of a whole search.
//
//   design_bench [--quick]
//
// Problems (Theorem 1 at alpha = 0.05, normalised, docs/lmi-derivations.md):
//   paper  N = 10, a ramp pair at every section (n = 30), the paper's 13 sensors;
//   N = 20 ramps at every other section (n = 40), N = 40 ramps at every fourth (n = 60),
//          sensors on every third section and on every other ramp.
// For each: "multiplier / uncongested" (certifiable, F = 0 multipliers) and
// "derived / full, A = I" (infeasible: the solver must find the ray).
#include <chrono>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/design/design.h"
#include "rampart/design/sdp_backend.h"
#include "rampart/design/search.h"

namespace rd = rampart::design;
namespace rm = rampart::model;

namespace {

struct Case {
  std::string name;
  rm::Network net;
  std::vector<int> measured;
};

Case MakeCase(const std::string& name, int sections, int ramp_every, bool paper) {
  Case c;
  c.name = name;
  c.net.num_sections = sections;
  for (int i = 0; i < sections; i += ramp_every) {
    c.net.on_ramp_sections.push_back(i);
    c.net.off_ramp_sections.push_back(i);
  }
  const int ni = c.net.NumOnRamps();
  if (paper) {
    for (int s : {2, 5, 10}) c.measured.push_back(s - 1);
    for (int j : {2, 4, 5, 7, 9}) c.measured.push_back(sections + j - 1);
    for (int l : {1, 3, 6, 8, 10}) c.measured.push_back(sections + ni + l - 1);
  } else {
    for (int i = 1; i < sections; i += 3) c.measured.push_back(i);
    for (int j = 0; j < ni; j += 2) c.measured.push_back(sections + j);
    for (int l = 1; l < c.net.NumOffRamps(); l += 2) c.measured.push_back(sections + ni + l);
  }
  return c;
}

rm::StepInputs Inputs(const rm::Network& net) {
  rm::StepInputs in;
  in.u = Eigen::VectorXd::Zero(net.NumInputs());
  in.u(0) = 0.4;
  in.u(1) = 0.7;
  for (int j = 0; j < net.NumOnRamps(); ++j) in.u(2 + j) = 0.05;
  for (int l = 0; l < net.NumOffRamps(); ++l) in.u(2 + net.NumOnRamps() + l) = 0.5;
  in.beta = Eigen::VectorXd::Constant(net.NumOffRamps(), 0.1);
  in.xi = Eigen::VectorXd::Constant(net.NumOnRamps(), net.fd.congestion_wave_speed / 2);
  return in;
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::vector<Case> cases = {MakeCase("paper (N = 10)", 10, 1, true)};
  if (!quick) {
    cases.push_back(MakeCase("N = 20", 20, 2, false));
    cases.push_back(MakeCase("N = 40", 40, 4, false));
  }
  const bool have_csdp = rd::CsdpAvailable();
  if (!have_csdp) std::cout << "csdp is not installed: no ratio can be measured\n";
  std::cout << fmt::format("{:<16} {:<26} {:>5} {:>6} {:>7} {:>14} {:>10} {:>14} {:>10} {:>8}\n", "case", "problem", "n",
                           "order", "vars", "rampart", "seconds", "csdp", "seconds", "ratio");
  for (const Case& c : cases) {
    const rm::ActmModel model(c.net);
    const rm::StepInputs in = Inputs(c.net);
    const int n = c.net.NumStates();
    for (const std::string problem : {"multiplier / uncongested", "derived / full, A = I"}) {
      const bool multiplier = problem[0] == 'm';
      const rm::Region region = rd::MakeRegion(multiplier ? "uncongested" : "full", model, in);
      rd::ProblemOptions po;
      po.lipschitz_samples = 0;
      const rd::ObserverProblem d = rd::MakeObserverProblem(model, in, rd::SensorMatrix(n, c.measured), region, po, nullptr);
      const rd::TheoremOneProgram t = rd::BuildNormalised(
          d, multiplier ? rd::Formulation::kMultiplier : rd::Formulation::kDerived, 0.05, 1e-5);
      const rd::CompiledLmiProgram compiled = t.program.Compile();
      double seconds[2] = {0, 0};
      std::string status[2] = {"-", "-"};
      for (int b = 0; b < 2; ++b) {
        if (b == 1 && !have_csdp) continue;
        rd::BackendOptions o;
        o.name = b == 0 ? "rampart" : "csdp";
        auto backend = rd::SdpBackend::Create(o);
        rampart::sdp::Solution sol;
        const auto start = std::chrono::steady_clock::now();
        const rampart::sdp::SolverSummary s = backend->Solve(compiled.problem, &sol);
        // csdp's own time (its process), ours including nothing but Solve.
        seconds[b] = b == 0 ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                            : s.total_seconds;
        status[b] = rampart::sdp::ToString(s.status);
      }
      std::cout << fmt::format("{:<16} {:<26} {:>5} {:>6} {:>7} {:>14} {:>10.3f} {:>14} {:>10.3f} {:>8}\n", c.name,
                               problem, n, compiled.problem.blocks[0].size, compiled.problem.num_variables(), status[0],
                               seconds[0], status[1], seconds[1],
                               have_csdp ? fmt::format("{:.2f}", seconds[0] / seconds[1]) : "-");
    }
  }
  // The whole search (grid + NLopt + mu0 probe) on the paper-size certifiable problem.
  {
    const Case c = cases.front();
    const rm::ActmModel model(c.net);
    const rm::StepInputs in = Inputs(c.net);
    const rm::Region region = rd::MakeRegion("uncongested", model, in);
    rd::ProblemOptions po;
    po.lipschitz_samples = 0;
    const rd::ObserverProblem d =
        rd::MakeObserverProblem(model, in, rd::SensorMatrix(c.net.NumStates(), c.measured), region, po, nullptr);
    for (const std::string backend : {"rampart", "csdp"}) {
      if (backend == "csdp" && !have_csdp) continue;
      rd::DesignOptions o;
      o.formulation = rd::Formulation::kMultiplier;
      o.backend.name = backend;
      rd::SearchOptions so;
      so.grid_points = quick ? 3 : 6;
      so.max_evaluations = quick ? 4 : 12;
      so.progress = false;
      const rd::SearchSummary s = rd::SearchAlphaMu0(d, o, so);
      std::cout << fmt::format("search (paper size, multiplier / uncongested, {}): {} evaluations, {:.1f} s wall; {}\n",
                               backend, s.evaluations.size(), s.seconds, s.BriefReport());
    }
  }
  return 0;
}
