// Observer versus UKF on the paper's case study, same simulated run: time per step
// of each and the ratio (the paper's Table II ratio is 70.635 / 3.422 = 20.6).
// The observer step is one model evaluation plus an n x p product (target: under
// 2 us at n = 30); the UKF step is 2n + 1 = 61 model evaluations, two Cholesky
// factorisations and the covariance products.
// Usage: observer_ukf_bench [gains.json] (default: a fixed gain L = 0.5 C', which
// costs the same per step; pass a designed gain file to time that one).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <limits>

#include "rampart/design/gain_file.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/compare.h"
#include "rampart/verify/ukf.h"

namespace rm = rampart::model;
namespace rv = rampart::verify;

int main(int argc, char** argv) {
  const rm::Scenario scenario = rm::DefaultScenario();
  const rm::ActmModel model(scenario.network);
  const rm::Simulation sim = rm::Simulate(scenario);
  const int n = model.num_states(), K = sim.NumSteps();
  const Eigen::MatrixXd C = scenario.sensors.OutputMatrix(scenario.network);
  Eigen::MatrixXd L = 0.5 * C.transpose();
  std::string gain_name = "L = 0.5 C' (fixed)";
  if (argc > 1) {
    L = rampart::design::ReadGainFile(argv[1]).L;
    gain_name = argv[1];
  }
  const Eigen::VectorXd xhat0 = 0.5 * scenario.network.CriticalDensities();

  // Observer: fastest of 50 runs of K steps.
  double observer = std::numeric_limits<double>::infinity();
  double checksum = 0.0;
  for (int rep = 0; rep < 50; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::MatrixXd est = rv::RunObserver(model, sim, L, C, xhat0);
    observer = std::min(observer, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    checksum += est(0, K);
  }
  // UKF with the paper's settings: fastest of 5 runs.
  double ukf_time = std::numeric_limits<double>::infinity();
  rv::UnscentedKalmanFilter::Options o;
  o.state_lower = Eigen::VectorXd::Zero(n);
  o.state_upper = scenario.network.JamDensities();
  for (int rep = 0; rep < 5; ++rep) {
    rv::UnscentedKalmanFilter ukf(C, o);
    ukf.Initialize(xhat0);
    rm::StepInputs in;
    const rv::UnscentedKalmanFilter::ProcessFunction process =
        [&](const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) { model.Step(x, in, out); };
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < K; ++k) {
      ukf.Correct(sim.measurements.col(k));
      sim.inputs.Get(k, &in);
      ukf.Predict(process);
    }
    ukf_time = std::min(ukf_time, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    checksum += ukf.state()[0];
  }
  const double obs_us = 1e6 * observer / K, ukf_us = 1e6 * ukf_time / K;
  fmt::print("observer vs UKF on the paper case study (n = {}, p = {}, k_f = {} steps), gain {}\n", n,
             C.rows(), K, gain_name);
  fmt::print("  observer  {:9.3f} us/step   {:8.5f} s per run   (target < 2 us/step)\n", obs_us, observer);
  fmt::print("  UKF       {:9.3f} us/step   {:8.5f} s per run   (paper's settings)\n", ukf_us, ukf_time);
  fmt::print("  ratio UKF / observer: {:.1f}   (paper: 70.635 s / 3.422 s = {:.1f})\n", ukf_time / observer,
             70.635 / 3.422);
  fmt::print("  paper run times: observer 3.422 s, UKF 70.635 s (MATLAB R2019a, i7-6700); ours above\n");
  fmt::print("  (checksum {:.6g})\n", checksum);
  return 0;
}
