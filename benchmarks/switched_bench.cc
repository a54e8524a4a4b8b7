// Design time of the switched certificate against the uncongested multiplier design,
// measured in the same run on the paper's case study (docs/benchmarks.md, issue 13's
// target: at most 3 times): the joint design (one SDP over P, Y and every class) and the
// two-stage design (class 1's multiplier design, then one small SDP per class for that P, L;
// docs/lmi-derivations.md, "switched", "Two stages"). Wall-clock and process CPU time are
// both printed: on a shared machine the CPU-time ratio is the one that does not depend on
// the load. Usage: switched_bench [--growth-weight W] [--refinements R] [--joint-only |
// --two-stage-only] [CLASS ...] (default class: full).
#include <chrono>
#include <ctime>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/model/actm.h"
#include "rampart/model/scenario.h"

namespace rd = rampart::design;

namespace {

struct Timing {
  double wall = 0.0, cpu = 0.0;
};

double CpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> classes;
  double growth_weight = rd::SwitchedOptions().growth_weight;
  int refinements = rd::SwitchedOptions().refinements;
  bool joint = true, two_stage = true;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--growth-weight" && a + 1 < argc) {
      growth_weight = std::stod(argv[++a]);
    } else if (arg == "--refinements" && a + 1 < argc) {
      refinements = std::stoi(argv[++a]);
    } else if (arg == "--joint-only") {
      two_stage = false;
    } else if (arg == "--two-stage-only") {
      joint = false;
    } else {
      classes.push_back(arg);
    }
  }
  if (classes.empty()) classes = {"full"};
  const rd::DesignContext context = rd::MakeDesignContext(rampart::model::DefaultScenario());
  auto timed = [&](const rd::DesignRequest& r, rd::DesignOutcome* out) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu = CpuSeconds();
    *out = rd::RunDesign(context, r);
    return Timing{std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), CpuSeconds() - cpu};
  };
  rd::DesignRequest plain;
  plain.region = rd::MakeRegionForProfile("uncongested", rampart::model::ActmModel(context.scenario.network), context);
  plain.design.formulation = rd::Formulation::kMultiplier;
  plain.find_witnesses = false;
  rd::DesignRequest switched = plain;
  switched.switched = true;
  for (const std::string& spec : classes)
    switched.classes.push_back({spec, rd::MakeRegionForProfile(spec, rampart::model::ActmModel(context.scenario.network), context)});
  switched.switched_options.growth_weight = growth_weight;
  switched.switched_options.refinements = refinements;
  rd::DesignOutcome a;
  const Timing ta = timed(plain, &a);
  std::cout << fmt::format("uncongested multiplier design: {} in {:.2f} s wall, {:.2f} s CPU (LMI order {})\n",
                           rd::ToString(a.summary.status), ta.wall, ta.cpu, a.summary.lmi_size);
  bool ok = a.summary.is_certified();
  auto report = [&](const std::string& name, const rd::DesignOutcome& b, const Timing& tb) {
    std::cout << fmt::format("{} ({} extra class(es)): {} in {:.2f} s wall, {:.2f} s CPU (LMI orders summed {})\n", name,
                             classes.size(), rd::ToString(b.summary.status), tb.wall, tb.cpu, b.summary.lmi_size);
    for (const rd::RegimeClass& c : b.gains.classes)
      std::cout << fmt::format("  class '{}': alpha = {:.6g}, beta = {:.6g}\n", c.region.name, c.alpha, c.beta);
    std::cout << fmt::format("  ratio {} / uncongested: wall {:.2f}, CPU {:.2f} (target <= 3)\n", name, tb.wall / ta.wall,
                             tb.cpu / ta.cpu);
    ok = ok && b.summary.is_certified();
  };
  if (joint) {
    rd::DesignOutcome b;
    const Timing tb = timed(switched, &b);
    report(fmt::format("joint switched design (refinements {})", refinements), b, tb);
  }
  if (two_stage) {
    rd::DesignRequest r = switched;
    r.switched_options.two_stage = true;
    rd::DesignOutcome b;
    const Timing tb = timed(r, &b);
    report("two-stage switched design", b, tb);
  }
  std::cout << fmt::format("growth weight {:g}\n", growth_weight);
  return ok ? 0 : 1;
}
