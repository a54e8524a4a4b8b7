// Cost of the load-time recheck of a gain file (design::RecheckGains: derive n, C, the
// region, A, Bw, Dw, Z and the multiplier structure from the embedded scenario, then the
// LMIs), against its peer measured in the same run: the LMI evaluation alone
// (design::RecheckCertificate, what check-gains did before).
//
//   gain_recheck_bench [--quick] [--sections N ...]
//
// Networks: N sections, an on-ramp and an off-ramp at every section for the paper's
// N = 10 (n = 30, its 13 sensors), at every fourth section beyond (n = 1.5 N), sensors on
// every third section and every other ramp; the paper's generator inputs and 3000 steps;
// the multiplier formulation on the uncongested region. The gain file is consistent but
// not solved for (P = I, L = 0): the recheck does the same work whatever the numbers.
#include <chrono>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/problem_data.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/model/scenario.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
using nlohmann::json;

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

rm::Scenario MakeScenario(int sections) {
  json j = json::parse(rm::DefaultScenarioJson());
  const int every = sections <= 10 ? 1 : 4;
  json ramps = json::array(), sensed_sections = json::array(), sensed_on = json::array(), sensed_off = json::array();
  for (int i = 1; i <= sections; i += every) ramps.push_back(i);
  j["network"]["num_sections"] = sections;
  j["network"]["on_ramp_sections"] = ramps;
  j["network"]["off_ramp_sections"] = ramps;
  if (sections > 10) {
    for (int i = 2; i <= sections; i += 3) sensed_sections.push_back(i);
    for (int k = 1; k <= static_cast<int>(ramps.size()); k += 2) sensed_on.push_back(k);
    for (int k = 2; k <= static_cast<int>(ramps.size()); k += 2) sensed_off.push_back(k);
    j["sensors"]["sections"] = sensed_sections;
    j["sensors"]["on_ramps"] = sensed_on;
    j["sensors"]["off_ramps"] = sensed_off;
    // The estimation protocol gives one period per sensor of the paper's layout.
    if (j.contains("estimation")) j["estimation"].erase("sensor_periods_s");
  }
  j["name"] = fmt::format("bench N = {}", sections);
  return rm::ParseScenario(j.dump(), "benchmark scenario");
}

/// A gain file as the design writes it, with P = I and L = 0 instead of a solution.
rd::GainFile MakeGains(const rm::Scenario& scenario) {
  const rd::DesignContext context = rd::MakeDesignContext(scenario);
  const rm::ActmModel model(scenario.network);
  const rm::Network& net = scenario.network;
  const int n = net.NumStates();
  rd::GainFile g;
  g.formulation = "multiplier";
  g.region = rd::MakeRegionForProfile("uncongested", model, context);
  const Eigen::MatrixXd C = scenario.sensors.OutputMatrix(net);
  rd::ProblemOptions po;
  po.lipschitz_samples = 0;
  rd::ProblemInfo info;
  const rd::ObserverProblem d = rd::MakeObserverProblem(model, context.inputs, C, g.region, po, &info);
  rd::StoreProblemData(d, true, &g);
  g.a_source = info.a_source;
  g.multipliers = Eigen::VectorXd::Zero(d.structure.num_free());
  g.P = Eigen::MatrixXd::Identity(n, n);
  g.L = Eigen::MatrixXd::Zero(n, C.rows());
  g.Y = g.L;
  g.alpha = 0.05;
  g.mu0 = 1.0;
  g.mu1 = 1.0;
  g.mu2 = 1.0;
  g.mu = std::sqrt(2.0);
  g.mu0_normalised = 1.0;
  g.scenario_json = scenario.json_text;
  for (int k = 0; k < scenario.sensors.NumSensors(); ++k) g.sensor_names.push_back(scenario.sensors.SensorName(net, k));
  g.certificate.margin_factor = 1e-6;
  g.certificate = rd::RecheckCertificate(g);  // fails (L = 0 is no observer), the work is the same
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {10, 20, 40, 80, 160};
  bool quick = false;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[a], "--sections") == 0) {
      sizes.clear();
      while (a + 1 < argc && argv[a + 1][0] != '-') sizes.push_back(std::atoi(argv[++a]));
    }
  }
  if (quick) sizes = {10, 20};
  std::cout << fmt::format("{:>6} {:>6} {:>5} {:>12} {:>14} {:>14}\n", "N", "n", "F", "LMIs [s]", "recheck [s]",
                           "recheck/LMIs");
  for (int sections : sizes) {
    const rm::Scenario scenario = MakeScenario(sections);
    const rd::GainFile g = MakeGains(scenario);
    auto t0 = std::chrono::steady_clock::now();
    const rd::Certificate cert = rd::RecheckCertificate(g);
    const double lmis = Seconds(t0);
    t0 = std::chrono::steady_clock::now();
    const rd::GainRecheck r = rd::RecheckGains(g, scenario);
    const double recheck = Seconds(t0);
    if (r.mismatch) std::cerr << "unexpected mismatch: " << r.mismatch->Describe() << "\n";
    if (!r.lmis_checked || r.certificate.blocks.size() != cert.blocks.size()) std::cerr << "the LMIs were not checked\n";
    std::cout << fmt::format("{:>6} {:>6} {:>5} {:>12.4f} {:>14.4f} {:>14.2f}\n", sections, scenario.network.NumStates(),
                             g.d_free.cols(), lmis, recheck, recheck / lmis);
  }
  return 0;
}
