// A capacity per cell (docs/model.md, "Capacity per cell"; Network::capacities): the
// simulator caps a cell's flow at its own capacity, the min graph carries it, the scenario
// field round-trips and is refused when impossible, and the lane-scaled special case (the
// paper's) is unchanged bit for bit.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "rampart/model/actm.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"

namespace rm = rampart::model;

namespace {

// Four sections of two lanes, an on-ramp at 3 and an off-ramp at 2; section 3 (the
// merge) has 0.9 veh/s, below its lane-scaled 2 v_f rho_c = 1.4387 veh/s.
rm::Network CapacityNetwork() {
  rm::Network net;
  net.num_sections = 4;
  net.on_ramp_sections = {2};
  net.off_ramp_sections = {1};
  net.lanes = {2, 2, 2, 2};
  return net;
}

constexpr double kMergeCapacity = 0.9;

rm::Network WithMergeCapacity() {
  const rm::Network lane_scaled = CapacityNetwork();
  rm::Network net = lane_scaled;
  for (int i = 0; i < net.num_sections; ++i) net.capacities.push_back(lane_scaled.SectionCapacity(i));
  net.capacities[2] = kMergeCapacity;
  return net;
}

rm::StepInputs CapacityRandomInputs(std::mt19937_64& rng, const rm::Network& net) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  rm::StepInputs in;
  in.u = Eigen::VectorXd(net.NumInputs());
  for (int k = 0; k < in.u.size(); ++k) in.u[k] = 2.5 * unit(rng) * net.fd.Capacity();
  in.beta = Eigen::VectorXd::Constant(net.NumOffRamps(), 0.3 * unit(rng));
  in.xi = Eigen::VectorXd::Constant(net.NumOnRamps(), unit(rng) * net.fd.congestion_wave_speed);
  return in;
}

Eigen::VectorXd CapacityRandomState(std::mt19937_64& rng, const rm::Network& net) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::VectorXd x(net.NumStates());
  for (int j = 0; j < x.size(); ++j) x[j] = unit(rng) * net.JamDensity(j);
  return x;
}

// The scenario of CapacityNetwork with `capacity` as network.capacity_veh_per_s.
std::string CapacityScenarioText(const nlohmann::json& capacity) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "network": {"num_sections": 4, "cell_length_m": 200, "time_step_s": 1,
      "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
      "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
      "on_ramp_sections": [3], "off_ramp_sections": [2], "lanes": 2},
    "split_ratio": 0.1, "sensors": {"sections": [1], "noise_variance": 0}, "steps": 10,
    "inputs": {"generator": {}}})");
  j["network"]["capacity_veh_per_s"] = capacity;
  return j.dump();
}

}  // namespace

BOOST_AUTO_TEST_SUITE(capacity_test)

// Demand of 1.2 veh/s (two lanes could take 1.44) into a merge cell of 0.9 veh/s, the
// ramp empty: after the queue has formed the stretch lets out exactly 0.9 veh/s (the
// trapezoid's flat top; reference: the capacity itself, to 1e-9), the cells upstream of
// the merge queue above rho_c, and with the lane-scaled capacity nothing queues.
BOOST_AUTO_TEST_CASE(flow_is_capped_at_the_cells_capacity) {
  const int K = 1500;
  rm::InputProfile profile;
  auto run = [&](const rm::Network& net) {
    profile.u = Eigen::MatrixXd::Zero(net.NumInputs(), K);
    profile.u.row(0).setConstant(1.2);   // f_in
    profile.u.row(1).setConstant(10.0);  // f_out: no downstream limit
    profile.u.row(3).setConstant(10.0);  // fcheck
    profile.beta = Eigen::MatrixXd::Zero(1, K);
    profile.xi = Eigen::MatrixXd::Constant(1, K, net.fd.congestion_wave_speed / 2);
    return rm::Simulate(rm::ActmModel(net), profile, Eigen::VectorXd::Zero(net.NumStates()),
                        nullptr);
  };
  const rm::Network capped = WithMergeCapacity();
  const rm::Simulation sim = run(capped);
  for (int k = 0; k < K; ++k)
    BOOST_REQUIRE(sim.boundary_outflow[k] <= kMergeCapacity * (1 + 1e-12));
  BOOST_TEST(std::abs(sim.boundary_outflow[K - 1] - kMergeCapacity) <= 1e-9);
  BOOST_TEST(sim.states(1, K) > capped.CriticalDensity(1));  // the queue behind the merge
  const rm::Simulation free = run(CapacityNetwork());
  BOOST_TEST(std::abs(free.boundary_outflow[K - 1] - 1.2) <= 1e-9);
  BOOST_TEST(free.states.topRows(4).col(K).maxCoeff() < capped.CriticalDensity(1));
}

// The min graph's generic evaluation equals the kernel with a per-cell capacity (1e-15;
// reference: the kernel), and its capacity branches carry C_i.
BOOST_AUTO_TEST_CASE(min_graph_carries_the_cell_capacity) {
  const rm::Network net = WithMergeCapacity();
  const rm::ActmModel model(net);
  std::mt19937_64 rng(141);
  rm::MinGraph updated = model.BuildMinGraph(CapacityRandomInputs(rng, net));
  for (int trial = 0; trial < 200; ++trial) {
    const rm::StepInputs in = CapacityRandomInputs(rng, net);
    const Eigen::VectorXd x = CapacityRandomState(rng, net);
    Eigen::VectorXd f(x.size());
    model.EvaluateF(x, in, f);
    const rm::MinGraph g = model.BuildMinGraph(in);
    model.UpdateMinGraph(in, &updated);
    BOOST_TEST((g.EvaluateF(x) - f).cwiseAbs().maxCoeff() <= 1e-15);
    BOOST_TEST((updated.EvaluateF(x) - f).cwiseAbs().maxCoeff() <= 1e-15);
  }
  const rm::MinGraph g = model.BuildMinGraph(CapacityRandomInputs(rng, net));
  BOOST_TEST(g.nodes[g.section_supply[2]].branches[0].constant == kMergeCapacity);
  BOOST_TEST(g.nodes[g.section_outflow[2]].branches[1].constant == kMergeCapacity);
  BOOST_TEST(g.nodes[g.section_supply[1]].branches[0].constant == net.SectionCapacity(1));
  // The uncongested box ends at the trapezoid's corner C_3 / v_f in section 3 only.
  const rm::Region r = model.UncongestedRegion(CapacityRandomInputs(rng, net));
  BOOST_TEST(r.upper[2] == kMergeCapacity / net.fd.free_flow_speed);
  BOOST_TEST(r.upper[1] == net.CriticalDensity(1));
}

// Capacities equal to lanes v_f rho_c everywhere give the same bits as none (the paper's
// case and every scenario without the field): steps, branch constants and regions.
BOOST_AUTO_TEST_CASE(lane_scaled_capacities_are_the_uniform_case_bit_for_bit) {
  const rm::Network plain = CapacityNetwork();
  rm::Network same = plain;
  for (int i = 0; i < plain.num_sections; ++i)
    same.capacities.push_back(plain.fd.free_flow_speed * plain.CriticalDensity(i));
  const rm::ActmModel a(plain), b(same);
  std::mt19937_64 rng(142);
  for (int trial = 0; trial < 100; ++trial) {
    const rm::StepInputs in = CapacityRandomInputs(rng, plain);
    const Eigen::VectorXd x = CapacityRandomState(rng, plain);
    Eigen::VectorXd xa(x.size()), xb(x.size());
    a.Step(x, in, xa);
    b.Step(x, in, xb);
    BOOST_TEST((xa - xb).cwiseAbs().maxCoeff() == 0.0);
    const rm::MinGraph ga = a.BuildMinGraph(in), gb = b.BuildMinGraph(in);
    for (int v = 0; v < ga.NumNodes(); ++v)
      for (size_t k = 0; k < ga.nodes[v].branches.size(); ++k)
        BOOST_TEST(ga.nodes[v].branches[k].constant == gb.nodes[v].branches[k].constant);
  }
  BOOST_TEST((a.UncongestedRegion(CapacityRandomInputs(rng, plain)).upper -
              b.UncongestedRegion(CapacityRandomInputs(rng, plain)).upper)
                 .cwiseAbs()
                 .maxCoeff() == 0.0);
  // The paper's case study has no per-cell capacity.
  BOOST_TEST(rm::DefaultScenario().network.capacities.empty());
}

// network.capacity_veh_per_s: read as written (the JSON writer's shortest round trip, as
// the import writes it), and refused with the file and the element when impossible.
BOOST_AUTO_TEST_CASE(scenario_field_round_trips_and_is_refused_when_impossible) {
  const rm::Network net = WithMergeCapacity();
  const nlohmann::json written = net.capacities;
  const rm::Scenario s = rm::ParseScenario(CapacityScenarioText(written), "cap.json");
  BOOST_TEST(s.network.capacities == net.capacities, boost::test_tools::per_element());
  const rm::Scenario again =
      rm::ParseScenario(CapacityScenarioText(nlohmann::json(s.network.capacities)), "cap.json");
  BOOST_TEST(again.network.capacities == net.capacities, boost::test_tools::per_element());

  const double top = net.SectionCapacity(1);
  auto refused = [&](const nlohmann::json& capacity, const std::string& field,
                     const std::string& detail) {
    try {
      rm::ParseScenario(CapacityScenarioText(capacity), "cap.json");
      BOOST_FAIL("accepted capacity_veh_per_s = " << capacity.dump());
    } catch (const rampart::InputError& e) {
      const std::string what = e.what();
      BOOST_TEST(what.find("cap.json") != std::string::npos, what);
      BOOST_TEST(what.find(field) != std::string::npos, what);
      BOOST_TEST(what.find(detail) != std::string::npos, what);
    }
  };
  refused({1.0, 0.0, 1.0, 1.0}, "network.capacity_veh_per_s[2]", "(0, lanes v_f rho_c]");
  refused({1.0, 1.0, -0.5, 1.0}, "network.capacity_veh_per_s[3]", "(0, lanes v_f rho_c]");
  refused({1.0, 1.0, 1.0, "NaN"}, "network.capacity_veh_per_s[4]", "a finite number");
  refused({1.0, 1.0, 1.0}, "network.capacity_veh_per_s", "an array of 4");
  refused(1.0, "network.capacity_veh_per_s", "an array of 4 capacities");
  refused({1.0, std::nextafter(top, 2.0), 1.0, 1.0}, "network.capacity_veh_per_s[2]",
          "(0, lanes v_f rho_c]");
  // NaN cannot be written in JSON; the network's own check refuses it.
  rm::Network nan = net;
  nan.capacities[0] = std::numeric_limits<double>::quiet_NaN();
  BOOST_CHECK_THROW(nan.Validate("net"), rampart::InputError);
  // The largest admissible capacity is lanes v_f rho_c itself.
  BOOST_CHECK_NO_THROW(rm::ParseScenario(CapacityScenarioText({top, top, top, top}), "cap.json"));
}

BOOST_AUTO_TEST_SUITE_END()
