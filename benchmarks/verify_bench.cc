// Throughput of `rampart verify`: runs x steps per second on every core of the
// machine, and on one core for the parallel speed-up; target 1000 runs of 3000 steps
// at n = 30 (the paper's network) in under 10 s.
// The gain is a fixed L = 0.5 C' with a made-up certificate on the uncongested
// region (the per-step work does not depend on the numbers: two model steps, two
// region tests, the products with L, Bw, Dw, Z).
// Usage: verify_bench [runs] [steps]
#include <fmt/format.h>

#include <cstdlib>
#include <thread>

#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/linf_check.h"

namespace rm = rampart::model;
namespace rv = rampart::verify;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 1000;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 3000;
  const rm::Scenario scenario = rm::DefaultScenario();
  const rm::ActmModel model(scenario.network);
  const rampart::design::DesignContext context = rampart::design::MakeDesignContext(scenario);
  const int n = model.num_states();
  rampart::design::GainFile g;
  g.formulation = "multiplier";
  g.region = model.UncongestedRegion(context.inputs);
  g.C = scenario.sensors.OutputMatrix(scenario.network);
  const int p = static_cast<int>(g.C.rows());
  g.L = 0.5 * g.C.transpose();
  g.P = Eigen::MatrixXd::Identity(n, n);
  g.Z = 0.1 * Eigen::MatrixXd::Identity(n, n);
  g.Bw = Eigen::MatrixXd::Zero(n, n + p);
  g.Bw.leftCols(n).setIdentity();
  g.Dw = Eigen::MatrixXd::Zero(p, n + p);
  g.Dw.rightCols(p).setIdentity();
  g.alpha = 0.05;
  g.mu0 = 1e-3;
  g.mu1 = 1e4;
  rv::VerifyOptions o;
  o.runs = runs;
  o.steps = steps;
  o.input_mode = rv::InputMode::kGenerator;
  o.generator = scenario.generator;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  o.threads = static_cast<int>(cores);
  const rv::VerifySummary all = rv::RunVerification(model, g, context.inputs, o);
  o.threads = 1;
  o.runs = std::max(1, runs / 4);
  const rv::VerifySummary one = rv::RunVerification(model, g, context.inputs, o);
  const double steps_all = static_cast<double>(runs) * (steps + 1);
  const double steps_one = static_cast<double>(o.runs) * (steps + 1);
  fmt::print("verify throughput, paper network (n = {}, p = {}), uncongested-region checks, generator inputs\n", n, p);
  fmt::print("  {} threads: {} runs x {} steps in {:.3f} s = {:.3g} run-steps/s ({:.3f} us per run-step)\n", cores,
             runs, steps, all.seconds, steps_all / all.seconds, 1e6 * all.seconds / steps_all);
  fmt::print("  1 thread:   {} runs x {} steps in {:.3f} s = {:.3g} run-steps/s\n", o.runs, steps, one.seconds,
             steps_one / one.seconds);
  fmt::print("  parallel speed-up {:.2f} on {} cores; 1000 x 3000 extrapolated: {:.2f} s (target < 10 s)\n",
             (steps_all / all.seconds) / (steps_one / one.seconds), cores, 1000.0 * 3001.0 * all.seconds / steps_all);
  return 0;
}
