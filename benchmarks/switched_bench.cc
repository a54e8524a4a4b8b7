// Design time of the switched certificate against the uncongested multiplier design,
// measured in the same run on the paper's case study (docs/benchmarks.md, issue 13's
// target: at most 3 times). Usage: switched_bench [--growth-weight W] [--uncongested-only] [CLASS ...]
// (default classes: envelope full).
#include <chrono>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/model/actm.h"
#include "rampart/model/scenario.h"

namespace rd = rampart::design;

int main(int argc, char** argv) {
  std::vector<std::string> classes;
  double growth_weight = rd::SwitchedOptions().growth_weight;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--growth-weight" && a + 1 < argc) {
      growth_weight = std::stod(argv[++a]);
    } else {
      classes.push_back(arg);
    }
  }
  if (classes.empty()) classes = {"envelope", "full"};
  const rd::DesignContext context = rd::MakeDesignContext(rampart::model::DefaultScenario());
  auto timed = [&](const rd::DesignRequest& r, rd::DesignOutcome* out) {
    const auto start = std::chrono::steady_clock::now();
    *out = rd::RunDesign(context, r);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  rd::DesignRequest plain;
  plain.region = rd::MakeRegionForProfile("uncongested", rampart::model::ActmModel(context.scenario.network), context);
  plain.design.formulation = rd::Formulation::kMultiplier;
  plain.find_witnesses = false;
  rd::DesignRequest switched = plain;
  switched.switched = true;
  switched.classes = classes;
  switched.switched_options.growth_weight = growth_weight;
  rd::DesignOutcome a, b;
  const double ta = timed(plain, &a);
  const double tb = timed(switched, &b);
  std::cout << fmt::format("uncongested multiplier design: {} in {:.2f} s (solver {:.2f} s, LMI order {})\n",
                           rd::ToString(a.summary.status), ta, a.summary.seconds, a.summary.lmi_size);
  std::cout << fmt::format("switched design ({} extra classes): {} in {:.2f} s (solver {:.2f} s, LMI orders summed {})\n",
                           classes.size(), rd::ToString(b.summary.status), tb, b.summary.seconds, b.summary.lmi_size);
  for (const rd::RegimeClass& c : b.gains.classes)
    std::cout << fmt::format("  class '{}': alpha = {:.6g}, beta = {:.6g}\n", c.region.name, c.alpha, c.beta);
  std::cout << fmt::format("growth weight {:g}\n", growth_weight);
  std::cout << fmt::format("ratio switched / uncongested: {:.2f} (target <= 3)\n", tb / ta);
  return a.summary.is_certified() && b.summary.is_certified() ? 0 : 1;
}
