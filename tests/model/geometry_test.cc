// Geometry in the model (docs/model.md, "Geometry" and "Upstream queue"): per-cell
// lengths, per-ramp lengths, the CFL check per cell, the upstream insertion queue,
// and the uniform special case (the paper's) unchanged bit for bit.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <random>
#include <string>

#include "rampart/model/actm.h"
#include "rampart/model/input_error.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"

namespace rm = rampart::model;

namespace {

// Five sections, on-ramps on 2 and 4, off-ramps on 3 and 5, two lanes but a lane drop at 5.
rm::Network GeometryNetwork() {
  rm::Network net;
  net.num_sections = 5;
  net.on_ramp_sections = {1, 3};
  net.off_ramp_sections = {2, 4};
  net.lanes = {2, 2, 2, 2, 1};
  net.cell_lengths = {200.0, 350.0, 120.0, 410.0, 180.0};
  net.on_ramp_lengths = {319.0, 90.0};
  net.off_ramp_lengths = {250.0, 60.0};
  return net;
}

rm::StepInputs GeometryRandomInputs(std::mt19937_64& rng, const rm::Network& net) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  rm::StepInputs in;
  in.u = Eigen::VectorXd(net.NumInputs());
  for (int k = 0; k < in.u.size(); ++k) in.u[k] = 1.2 * unit(rng) * net.fd.Capacity();
  in.beta = Eigen::VectorXd(net.NumOffRamps());
  for (int k = 0; k < in.beta.size(); ++k) in.beta[k] = unit(rng);
  in.xi = Eigen::VectorXd(net.NumOnRamps());
  for (int k = 0; k < in.xi.size(); ++k) in.xi[k] = unit(rng) * net.fd.congestion_wave_speed;
  return in;
}

Eigen::VectorXd GeometryRandomState(std::mt19937_64& rng, const rm::Network& net) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd x(net.NumStates());
  for (int j = 0; j < x.size(); ++j) x[j] = unit(rng) * net.JamDensity(j);
  return x;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(geometry_test)

// sum_j l_j x_j changes by exactly T (inflow - outflow) (eq. CTM_flow_conservation with
// l_j per cell), to 1e-12 relative; and the box [0, rho_m] stays invariant.
BOOST_AUTO_TEST_CASE(per_cell_lengths_conserve_vehicles_and_keep_the_box) {
  const rm::Network net = GeometryNetwork();
  const rm::ActmModel model(net);
  std::mt19937_64 rng(14);
  Eigen::VectorXd x = GeometryRandomState(rng, net), next(x.size());
  const double initial = net.Vehicles(x);
  double boundary = 0.0, throughput = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const rm::StepInputs in = GeometryRandomInputs(rng, net);
    boundary += net.time_step * model.NetBoundaryFlow(x, in);
    throughput += net.time_step * in.u.sum();
    model.Step(x, in, next);
    x.swap(next);
    BOOST_REQUIRE((x.array() >= 0.0).all());
    BOOST_REQUIRE((x.array() <= net.JamDensities().array() * (1 + 1e-12)).all());
  }
  BOOST_TEST(std::abs(net.Vehicles(x) - initial - boundary) <= 1e-12 * throughput);
}

// The min graph (and its in-place update) carries the per-cell scale T / l_j: its
// generic evaluation equals the kernel to 1e-15 (reference: the kernel).
BOOST_AUTO_TEST_CASE(min_graph_matches_kernel_with_per_cell_lengths) {
  const rm::Network net = GeometryNetwork();
  const rm::ActmModel model(net);
  std::mt19937_64 rng(15);
  rm::MinGraph updated = model.BuildMinGraph(GeometryRandomInputs(rng, net));
  for (int trial = 0; trial < 100; ++trial) {
    const rm::StepInputs in = GeometryRandomInputs(rng, net);
    const Eigen::VectorXd x = GeometryRandomState(rng, net);
    Eigen::VectorXd f(x.size());
    model.EvaluateF(x, in, f);
    const rm::MinGraph g = model.BuildMinGraph(in);
    model.UpdateMinGraph(in, &updated);
    BOOST_TEST((g.EvaluateF(x) - f).cwiseAbs().maxCoeff() <= 1e-15);
    BOOST_TEST((updated.output - g.output).cwiseAbs().maxCoeff() == 0.0);
  }
}

// Lengths equal to cell_length everywhere give the same bits as no lengths at all.
BOOST_AUTO_TEST_CASE(uniform_lengths_are_the_paper_case_bit_for_bit) {
  rm::Network plain = GeometryNetwork();
  plain.cell_lengths.clear();
  plain.on_ramp_lengths.clear();
  plain.off_ramp_lengths.clear();
  rm::Network same = plain;
  same.cell_lengths.assign(5, plain.cell_length);
  same.on_ramp_lengths.assign(2, plain.cell_length);
  same.off_ramp_lengths.assign(2, plain.cell_length);
  BOOST_TEST(same.UniformLengths());
  const rm::ActmModel a(plain), b(same);
  std::mt19937_64 rng(16);
  for (int trial = 0; trial < 50; ++trial) {
    const rm::StepInputs in = GeometryRandomInputs(rng, plain);
    const Eigen::VectorXd x = GeometryRandomState(rng, plain);
    Eigen::VectorXd xa(x.size()), xb(x.size());
    a.Step(x, in, xa);
    b.Step(x, in, xb);
    BOOST_TEST((xa - xb).cwiseAbs().maxCoeff() == 0.0);
    BOOST_TEST((a.BuildMinGraph(in).output - b.BuildMinGraph(in).output).cwiseAbs().maxCoeff() == 0.0);
  }
}

// CFL v_f T / l_j <= 1 in every cell: a 25 m off-ramp with T = 1 s is refused, naming it.
BOOST_AUTO_TEST_CASE(cfl_is_checked_per_cell) {
  rm::Network net = GeometryNetwork();
  net.off_ramp_lengths[1] = 25.0;
  try {
    net.Validate("net");
    BOOST_FAIL("a 25 m cell with v_f T = 28.9 m was accepted");
  } catch (const rampart::InputError& e) {
    BOOST_TEST(std::string(e.what()).find("off_ramp_length_m[2]") != std::string::npos, e.what());
    BOOST_TEST(e.field() == "time_step_s");
  }
  net.off_ramp_lengths = {250.0};  // wrong size
  BOOST_CHECK_THROW(net.Validate("net"), rampart::InputError);
}

// Upstream queue: demand above supply waits. With the queue, vehicles in the cells plus
// vehicles waiting equal the demand served in minus what left (to 1e-9 relative); without
// it the excess demand is lost.
BOOST_AUTO_TEST_CASE(upstream_queue_keeps_excess_demand) {
  rm::Network net = GeometryNetwork();
  net.upstream_queue = true;
  const int K = 600;
  rm::InputProfile profile;
  profile.u = Eigen::MatrixXd::Zero(net.NumInputs(), K);
  profile.u.row(0).head(300).setConstant(3.0 * net.fd.Capacity());  // 1.5 x two lanes
  profile.u.row(1).setConstant(0.3);                                 // a downstream bottleneck
  profile.u.row(2).head(300).setConstant(0.2);
  profile.u.row(3).head(300).setConstant(0.2);
  profile.u.bottomRows(2).setConstant(1.0);
  profile.beta = Eigen::MatrixXd::Constant(2, K, 0.2);
  profile.xi = Eigen::MatrixXd::Constant(2, K, net.fd.congestion_wave_speed / 2);
  const rm::ActmModel model(net);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(net.NumStates());
  const rm::Simulation sim = rm::Simulate(model, profile, x0, nullptr);
  double demand = 0.0;
  for (int k = 0; k < K; ++k) demand += net.time_step * (profile.u(0, k) + profile.u(2, k) + profile.u(3, k));
  const double out = net.time_step * sim.boundary_outflow.sum();
  const double inside = net.Vehicles(sim.states.col(K)) + sim.queues.col(K).sum();
  BOOST_TEST(sim.queues(0, 300) > 100.0);  // the mainline queue built up
  BOOST_TEST(std::abs(inside - (demand - out)) <= 1e-9 * demand);

  rm::Network lossy = net;
  lossy.upstream_queue = false;
  const rm::Simulation lost = rm::Simulate(rm::ActmModel(lossy), profile, x0, nullptr);
  BOOST_TEST(lost.queues.size() == 0);
  BOOST_TEST(net.time_step * lost.boundary_inflow.sum() < demand - 100.0);
}

// Scenario fields: cell_length_m as an array, ramp lengths, upstream_queue.
BOOST_AUTO_TEST_CASE(scenario_reads_geometry) {
  const std::string text = R"({
    "network": {"num_sections": 3, "cell_length_m": [200, 319, 150], "time_step_s": 1,
      "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
      "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
      "on_ramp_sections": [2], "off_ramp_sections": [3], "lanes": [2, 3, 2],
      "on_ramp_length_m": 319, "off_ramp_length_m": [90], "upstream_queue": true},
    "split_ratio": 0.1, "sensors": {"sections": [1], "noise_variance": 0}, "steps": 10,
    "inputs": {"generator": {}}})";
  const rm::Scenario s = rm::ParseScenario(text, "geom.json");
  BOOST_TEST(s.network.Length(1) == 319.0);
  BOOST_TEST(s.network.Length(3) == 319.0);  // on-ramp 1
  BOOST_TEST(s.network.Length(4) == 90.0);   // off-ramp 1
  BOOST_TEST(s.network.upstream_queue);
  std::string bad = text;
  bad.replace(bad.find("[200, 319, 150]"), 15, "[200, 319, 20]");
  try {
    rm::ParseScenario(bad, "geom.json");
    BOOST_FAIL("a 20 m cell was accepted with T = 1 s");
  } catch (const rampart::InputError& e) {
    BOOST_TEST(std::string(e.what()).find("cell_length_m[3]") != std::string::npos, e.what());
  }
}

BOOST_AUTO_TEST_SUITE_END()
