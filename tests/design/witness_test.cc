// The exhaustive structural witness search (include/rampart/design/witness.h,
// docs/lmi-derivations.md "Witnesses: what the search guarantees") on the N = 3 network:
// every witness it returns is checked here on the model; "no pattern" answers agree with
// hand derivations; and a witness that lives in a 0.5 % window of one density is found.
#include <algorithm>
#include <string>
#include <vector>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/design.h"
#include "rampart/design/witness.h"
#include "design/small_network.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
using Eigen::MatrixXd;
using Eigen::VectorXd;

BOOST_AUTO_TEST_SUITE(witness_test)

namespace {

using Setup = rampart::testing::SmallNetworkSetup;

/// Column j of J_F (F = x + f) is e_j at x and at x +- t e_j, all in the region.
void CheckWitness(const Setup& s, const rm::Region& r, const rd::DecouplingWitness& w) {
  const int n = s.net.NumStates();
  BOOST_REQUIRE_EQUAL(w.x.size(), n);
  BOOST_CHECK(s.model.InRegion(r, w.x, s.inputs));
  for (double t : {0.0, -1e-9, 1e-9}) {
    VectorXd y = w.x;
    y(w.state) += t;
    const MatrixXd J = s.model.Jacobian(y, s.inputs) + MatrixXd::Identity(n, n);
    BOOST_CHECK_SMALL((J.col(w.state) - VectorXd::Unit(n, w.state)).norm(), 1e-14);
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(full_box_every_unmeasured_state_has_a_verified_witness) {
  // One sensor on section 3: on the full box each of s1, s2, on1, off1 decouples in some
  // regime (docs/paper-notes.md section 3: queue tails, ramp queues, off-ramps with constant flows).
  const Setup s;
  const rm::Region r = rd::MakeRegion("full", s.model, s.inputs);
  std::vector<rd::StateWitnessSearch> report;
  const auto w = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {0, 1, 3, 4}, {}, &report);
  BOOST_REQUIRE_EQUAL(w.size(), 4u);
  BOOST_REQUIRE_EQUAL(report.size(), 4u);
  for (const rd::StateWitnessSearch& st : report) {
    BOOST_CHECK_MESSAGE(st.outcome == rd::WitnessOutcome::kWitness, rd::ToString(st.outcome));
    BOOST_CHECK_GT(st.patterns, 0);
    BOOST_CHECK_GT(st.decoupling_patterns, 0);
    BOOST_CHECK_GT(st.regimes_checked, 0);
  }
  for (const rd::DecouplingWitness& x : w) CheckWitness(s, r, x);
}

BOOST_AUTO_TEST_CASE(uncongested_region_has_no_decoupling_pattern) {
  // Uncongested: every node on its free-flow branch, so each density is read by its own
  // free-flow demand v_f rho and df_j/dx_j = -(T/l) v_f != 0 (by hand): one pattern per
  // state, none decoupling, proved without any LP.
  const Setup s;
  const rm::Region r = rd::MakeRegion("uncongested", s.model, s.inputs);
  std::vector<rd::StateWitnessSearch> report;
  const auto w = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {0, 1, 2, 3, 4}, {}, &report);
  BOOST_CHECK(w.empty());
  BOOST_REQUIRE_EQUAL(report.size(), 5u);
  for (const rd::StateWitnessSearch& st : report) {
    BOOST_CHECK_MESSAGE(st.outcome == rd::WitnessOutcome::kNoDecouplingPattern, rd::ToString(st.outcome));
    BOOST_CHECK_EQUAL(st.patterns, 1);
    BOOST_CHECK_EQUAL(st.regimes_checked, 0);
  }
}

BOOST_AUTO_TEST_CASE(thin_window_witness_is_found) {
  // Region: the full box, but section 1's outflow always limited by section 2's supply
  // (o_1 = S_2 - r_2) and section 2's outflow by its demand (o_2 in {v_f rho_2, v_f rho_c}).
  // Then rho_2 decouples only if S_2 = v_f rho_c and o_2 = v_f rho_c, i.e. (by hand)
  //   v_f rho_c <= v_f rho_2  and  v_f rho_c <= w_c (rho_m - rho_2)
  //   <=>  rho_2 in [rho_c, rho_m - v_f rho_c / w_c] = [0.0249, 0.025432] veh/m,
  // 0.4 % of the box: the paper's 0.5 % gap between v_f rho_c and w_c (rho_m - rho_c).
  const Setup s;
  const rm::MinGraph g = s.model.BuildMinGraph(s.inputs);
  rm::Region r = s.model.FullRegion();
  r.name = "thin";
  r.allowed.assign(g.NumNodes(), {});
  for (int v = 0; v < g.NumNodes(); ++v) r.allowed[v].assign(g.nodes[v].branches.size(), true);
  auto restrict = [&](int node, const std::vector<rm::BranchKind>& kinds) {
    for (size_t b = 0; b < g.nodes[node].branches.size(); ++b)
      r.allowed[node][b] =
          std::find(kinds.begin(), kinds.end(), g.nodes[node].branches[b].kind) != kinds.end();
  };
  restrict(g.section_outflow[0], {rm::BranchKind::kDownstreamSupply});
  restrict(g.section_outflow[1], {rm::BranchKind::kFreeFlowDemand, rm::BranchKind::kCapacity});
  std::vector<rd::StateWitnessSearch> report;
  const auto w = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {1}, {}, &report);
  BOOST_REQUIRE_EQUAL(w.size(), 1u);
  BOOST_CHECK_EQUAL(report.at(0).outcome == rd::WitnessOutcome::kWitness, true);
  CheckWitness(s, r, w[0]);
  const rm::FundamentalDiagram& fd = s.net.fd;
  const double lo = fd.critical_density;
  const double hi = fd.jam_density - fd.free_flow_speed * fd.critical_density / fd.congestion_wave_speed;
  BOOST_CHECK_GE(w[0].x(1), lo);
  BOOST_CHECK_LE(w[0].x(1), hi);
  BOOST_TEST_MESSAGE("thin-window witness: rho_2 = " << w[0].x(1) << " in [" << lo << ", " << hi << "], "
                                                    << report[0].decoupling_patterns << " decoupling patterns, "
                                                    << report[0].regimes_checked << " LPs");
  // The sampler alone (line scans and 2000 random states) for comparison, not asserted.
  rd::WitnessSearchOptions sampling;
  sampling.exhaustive = false;
  sampling.samples = 2000;
  const auto ws = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {1}, sampling);
  BOOST_TEST_MESSAGE("sampling (2000 samples) found " << ws.size() << " witness(es) in the same region");
}

BOOST_AUTO_TEST_CASE(pattern_limit_falls_back_to_sampling) {
  // With a limit below the number of patterns the state is not enumerated: the outcome
  // says so (no claim of exhaustiveness), and the sampler still runs.
  const Setup s;
  const rm::Region r = rd::MakeRegion("full", s.model, s.inputs);
  rd::WitnessSearchOptions o;
  o.max_patterns_per_state = 1;
  std::vector<rd::StateWitnessSearch> report;
  const auto w = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {1}, o, &report);
  BOOST_REQUIRE_EQUAL(report.size(), 1u);
  // s2 has more than one pattern on the full box, so no LP ran; the outcome is "not
  // exhaustive" unless the sampler then found a witness.
  BOOST_CHECK_GT(report[0].patterns, 1);
  BOOST_CHECK_EQUAL(report[0].regimes_checked, 0);
  BOOST_CHECK(report[0].outcome == rd::WitnessOutcome::kNotExhaustive ||
              (report[0].outcome == rd::WitnessOutcome::kWitness && w.size() == 1));
  for (const rd::DecouplingWitness& x : w) CheckWitness(s, r, x);
}

BOOST_AUTO_TEST_SUITE_END()
