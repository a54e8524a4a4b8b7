// Randomized L-infinity verification (docs/verification.md): it passes a
// certificate that holds, flags one that does not, accounts for region exits, and
// gives the same report whatever the thread count.
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "rampart/design/gain_file.h"
#include "rampart/model/actm.h"
#include "rampart/model/random.h"
#include "rampart/verify/linf_check.h"
#include "rampart/verify/lipschitz.h"

namespace {

using namespace rampart;

/// N = 3 sections, an on-ramp at section 2 and an off-ramp at section 3 (n = 5),
/// the paper's fundamental diagram.
model::Network SmallNetwork() {
  model::Network net;
  net.num_sections = 3;
  net.on_ramp_sections = {1};
  net.off_ramp_sections = {2};
  return net;
}

model::StepInputs Nominal(const model::ActmModel& m) {
  model::StepInputs in;
  in.u = Eigen::VectorXd::Constant(m.num_inputs(), 0.3);
  in.beta = Eigen::VectorXd::Constant(m.network().NumOffRamps(), 0.1);
  in.xi = Eigen::VectorXd::Constant(m.network().NumOnRamps(), m.network().fd.congestion_wave_speed / 2);
  return in;
}

/// A certificate that holds by construction (derivation in the comments): every
/// state measured (C = I), L = I, A = I, so e[k+1] = Delta f + Phi w with
/// Phi = B_w - L D_w = [I, -I] (|Phi|_2 = sqrt 2) and |Delta f| <= gamma |e| on the
/// full box (gamma = the model's certified enclosure bound). With P = I and any t > 0,
///   V[k+1] = |Delta f + Phi w|^2 <= (1 + t) gamma^2 V[k] + 2 (1 + 1/t) |w|^2,
/// so 1 - alpha = (1 + t) gamma^2 and alpha mu0 = 2 (1 + 1/t); Z = I gives
/// |z|^2 = V (mu1 = 1, mu2 = 0).
design::GainFile HandCertifiedGains(const model::ActmModel& m, const model::StepInputs& in) {
  const int n = m.num_states();
  design::GainFile g;
  g.formulation = "derived";
  g.region = m.FullRegion();
  const double gamma = m.EncloseJacobian(g.region, in).SpectralNormUpperBound();
  BOOST_REQUIRE_LT(gamma, 1.0);
  const double t = 0.5 * (1.0 / (gamma * gamma) - 1.0);
  g.gamma = gamma;
  g.alpha = 1.0 - (1.0 + t) * gamma * gamma;
  g.mu0 = 2.0 * (1.0 + 1.0 / t) / g.alpha;
  g.mu1 = 1.0;
  g.mu2 = 0.0;
  g.mu = std::sqrt(g.mu0 * g.mu1 + g.mu2);
  g.C = Eigen::MatrixXd::Identity(n, n);
  g.L = Eigen::MatrixXd::Identity(n, n);
  g.P = Eigen::MatrixXd::Identity(n, n);
  g.Y = g.P * g.L;
  g.A = Eigen::MatrixXd::Identity(n, n);
  g.Bw = Eigen::MatrixXd::Zero(n, 2 * n);
  g.Bw.leftCols(n).setIdentity();
  g.Dw = Eigen::MatrixXd::Zero(n, 2 * n);
  g.Dw.rightCols(n).setIdentity();
  g.Z = Eigen::MatrixXd::Identity(n, n);
  return g;
}

/// Not a certificate: no output injection (L = 0) yet a claimed fast decay and a
/// tiny disturbance gain. With A = I the error of the open-loop copy decays only
/// as fast as the traffic forgets its state, far slower than (1 - alpha)^(k/2).
design::GainFile BadGains(const model::ActmModel& m, const model::StepInputs& in) {
  design::GainFile g = HandCertifiedGains(m, in);
  g.formulation = "printed";
  g.L.setZero();
  g.Y.setZero();
  g.alpha = 0.5;
  g.mu0 = 1e-6;
  g.mu = std::sqrt(g.mu0 * g.mu1);
  return g;
}

/// 16 runs x 300 steps with disturbances of 0.05 veh/m on light traffic (densities
/// near zero): estimates and, without the projection of the true state, true states
/// are pushed out of [0, rho_m].
verify::VerifyOptions LightTrafficLargeDisturbances() {
  return {.runs = 16, .steps = 300, .disturbance_bound = 0.05, .demand_max_fraction = 0.1};
}

/// The small network at its nominal inputs, the setting of most cases below.
struct SmallNetworkCase {
  const model::ActmModel m{SmallNetwork()};
  const model::StepInputs in = Nominal(m);
};

}  // namespace

BOOST_AUTO_TEST_SUITE(linf_check_test)

BOOST_AUTO_TEST_CASE(bound_formula) {
  verify::LinfBound b;
  b.alpha = 0.05;
  b.mu1 = 4.0;
  b.mu_squared = 2.0;
  // zeta[k]^2 = mu1 (1 - alpha)^k V0 + mu^2 W^2 = 4 * 0.95^10 * 3 + 2 * 0.01.
  BOOST_CHECK_CLOSE(b.Evaluate(10, 3.0, 0.1), std::sqrt(12.0 * std::pow(0.95, 10) + 0.02), 1e-12);
}

BOOST_FIXTURE_TEST_CASE(passes_a_certified_gain, SmallNetworkCase) {
  const verify::VerifySummary s = verify::RunVerification(
      m, HandCertifiedGains(m, in), in, {.runs = 40, .steps = 400, .seed = 11, .disturbance_bound = 1e-3});
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK(!s.has_violation());
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK_GT(s.covered_steps, 0);
  BOOST_CHECK_LE(s.worst_ratio, 1.0);
  BOOST_CHECK_GT(s.worst_ratio, 0.0);
  BOOST_CHECK_EQUAL(s.covered_steps + s.uncovered_steps, int64_t{40} * 401);
}

BOOST_FIXTURE_TEST_CASE(flags_a_gain_that_is_not_certified, SmallNetworkCase) {
  const verify::VerifySummary s =
      verify::RunVerification(m, BadGains(m, in), in, {.runs = 20, .steps = 200, .seed = 11, .disturbance_bound = 1e-3});
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_CHECK(s.has_violation());
  BOOST_CHECK_GT(s.violations, 0);
  BOOST_CHECK_GT(s.worst_ratio, 1.0);
  BOOST_CHECK_GT(s.runs_with_violation, 10);
  // The worst step is a real one of a real run.
  BOOST_REQUIRE_GE(s.worst_run, 0);
  BOOST_CHECK_GE(s.worst_step, 1);
}

BOOST_FIXTURE_TEST_CASE(region_exits_are_counted_apart, SmallNetworkCase) {
  // A disturbance of 0.05 veh/m pushes low densities out of [0, rho_m]: those
  // runs leave the region, and their later steps are not held against the gain.
  const design::GainFile g = HandCertifiedGains(m, in);
  const verify::VerifySummary s = verify::RunVerification(m, g, in, LightTrafficLargeDisturbances());
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_CHECK_GT(s.runs_left_region, 0);
  BOOST_CHECK_GT(s.uncovered_steps, 0);
  BOOST_CHECK_EQUAL(s.covered_steps + s.uncovered_steps, int64_t{16} * 301);
  BOOST_CHECK_EQUAL(s.violations, 0);
  int left = 0;
  for (const auto& r : s.runs) {
    if (r.first_exit_step >= 0) {
      ++left;
      BOOST_CHECK_EQUAL(r.covered_steps, r.first_exit_step);
      BOOST_CHECK_EQUAL(r.uncovered_steps, 301 - r.first_exit_step);
    }
  }
  BOOST_CHECK_EQUAL(left, s.runs_left_region);
}

BOOST_FIXTURE_TEST_CASE(projected_observer_stays_in_the_box_and_keeps_the_bound, SmallNetworkCase) {
  // The runs of region_exits_are_counted_apart (disturbances of 0.05 veh/m on light
  // traffic): the plain observer's estimate leaves [0, rho_m], the one projected in
  // the P-norm onto [0, rho_m] cannot, and the true state is clamped to the box, so
  // every step is covered; the certificate still holds on all of them (the projection
  // never increases V(x - xhat) towards a true state in the box).
  const design::GainFile g = HandCertifiedGains(m, in);
  verify::VerifyOptions o = LightTrafficLargeDisturbances();
  const verify::VerifySummary plain = verify::RunVerification(m, g, in, o);
  o.observer_projection = verify::ObserverProjection::kPhysicalBox;
  const verify::VerifySummary projected = verify::RunVerification(m, g, in, o);
  BOOST_TEST_MESSAGE(projected.FullReport());
  BOOST_CHECK_GT(plain.runs_left_region, 0);
  BOOST_CHECK_EQUAL(plain.runs_true_state_left, 0);  // only estimates leave
  BOOST_CHECK_EQUAL(projected.runs_left_region, 0);
  BOOST_CHECK_EQUAL(projected.covered_steps, int64_t{16} * 301);
  BOOST_CHECK_GT(projected.projected_steps, 0);
  BOOST_CHECK_EQUAL(projected.projection_expansions, 0);
  BOOST_CHECK_EQUAL(projected.violations, 0);
  BOOST_CHECK_LE(projected.worst_ratio, 1.0);
  // A box that does not contain the region is refused (the certificate would not carry over).
  design::GainFile wide = g;
  wide.region.upper *= 2.0;
  BOOST_CHECK_THROW(verify::RunVerification(m, wide, in, o), std::invalid_argument);
}

BOOST_FIXTURE_TEST_CASE(same_seed_same_report_whatever_the_thread_count, SmallNetworkCase) {
  design::GainFile g = HandCertifiedGains(m, in);
  g.region = m.UncongestedRegion(in);  // exercises the graph-based region test too
  verify::VerifyOptions o{
      .runs = 13, .steps = 250, .seed = 5, .threads = 1, .demand_max_fraction = 0.3, .exit_capacity_min_fraction = 1.0};
  const std::string one = verify::RunVerification(m, g, in, o).ToJson(false);
  o.threads = 2;
  const std::string two = verify::RunVerification(m, g, in, o).ToJson(false);
  o.threads = 5;
  const std::string five = verify::RunVerification(m, g, in, o).ToJson(false);
  BOOST_CHECK(one == two);
  BOOST_CHECK(one == five);
  // The projected observer is deterministic per run too.
  o.observer_projection = verify::ObserverProjection::kPhysicalBox;
  o.threads = 1;
  const std::string projected_one = verify::RunVerification(m, g, in, o).ToJson(false);
  o.threads = 2;
  BOOST_CHECK(verify::RunVerification(m, g, in, o).ToJson(false) == projected_one);
  BOOST_CHECK(projected_one != one);
  o.observer_projection = verify::ObserverProjection::kNone;
  o.seed = 6;
  BOOST_CHECK(verify::RunVerification(m, g, in, o).ToJson(false) != one);
  // Per-run seeds depend on (seed, run) only.
  BOOST_CHECK_EQUAL(verify::RunSeed(5, 3), verify::RunSeed(5, 3));
  BOOST_CHECK_NE(verify::RunSeed(5, 3), verify::RunSeed(5, 4));
  BOOST_CHECK_NE(verify::RunSeed(5, 3), verify::RunSeed(6, 3));
}

BOOST_AUTO_TEST_CASE(fast_region_test_equals_the_model_one) {
  const model::ActmModel m(SmallNetwork());
  model::StepInputs in = Nominal(m);
  const model::Region region = m.UncongestedRegion(in);
  const model::MinGraph graph = m.BuildMinGraph(in);
  model::Random rng(9);
  Eigen::VectorXd x(m.num_states()), values;
  model::Regime regime;
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    for (int k = 0; k < x.size(); ++k) x[k] = 0.03 * rng.Uniform() - 0.002;
    const bool fast = verify::InRegionWithGraph(region, graph, x, &values, &regime);
    BOOST_REQUIRE_EQUAL(fast, m.InRegion(region, x, in));
    inside += fast;
  }
  BOOST_CHECK_GT(inside, 0);
  BOOST_CHECK_LT(inside, 2000);
}

BOOST_AUTO_TEST_CASE(refreshed_graph_gives_the_model_region_test) {
  // What RunVerification relies on: one min graph per worker, built once and then
  // refreshed in place with ActmModel::UpdateMinGraph at every input change (inputs
  // drawn as the runs draw them: uniform in [0, u_max], plus the ends 0 and u_max),
  // decides region membership exactly as the model's own InRegion at those inputs.
  // The refreshed constants must be bitwise those of a fresh build (the reports are
  // compared byte for byte across versions and thread counts).
  const model::ActmModel m(SmallNetwork());
  const model::StepInputs nominal = Nominal(m);
  const Eigen::VectorXd u_max = verify::InputUpperBounds(m);
  model::Random rng(4);
  model::StepInputs in = nominal;
  model::MinGraph graph = m.BuildMinGraph(in);
  const model::Region region = m.UncongestedRegion(nominal);
  Eigen::VectorXd x(m.num_states()), values;
  model::Regime regime;
  int inside = 0, states = 0;
  for (int trial = 0; trial < 300; ++trial) {
    for (int k = 0; k < in.u.size(); ++k) {
      const double r = rng.Uniform();
      in.u[k] = trial % 10 == 0 ? 0.0 : (trial % 10 == 1 ? u_max[k] : r * u_max[k]);
    }
    m.UpdateMinGraph(in, &graph);
    const model::MinGraph fresh = m.BuildMinGraph(in);
    BOOST_REQUIRE_EQUAL(graph.NumNodes(), fresh.NumNodes());
    for (int j = 0; j < fresh.NumNodes(); ++j)
      for (size_t b = 0; b < fresh.nodes[j].branches.size(); ++b)
        BOOST_REQUIRE_EQUAL(graph.nodes[j].branches[b].constant, fresh.nodes[j].branches[b].constant);
    // States on both sides of the region's faces: the box [0, rho_c] and slightly beyond.
    for (int s = 0; s < 20; ++s, ++states) {
      for (int k = 0; k < x.size(); ++k) x[k] = 0.03 * rng.Uniform() - 0.002;
      const bool fast = verify::InRegionWithGraph(region, graph, x, &values, &regime);
      BOOST_REQUIRE_EQUAL(fast, m.InRegion(region, x, in));
      inside += fast;
    }
  }
  // Both outcomes occur, so the comparison is not vacuous.
  BOOST_CHECK_GT(inside, 0);
  BOOST_CHECK_LT(inside, states);
}

BOOST_AUTO_TEST_CASE(initial_states_are_found_on_the_face_a_zero_merge_share_leaves) {
  // An on-ramp with merge share xi = 0 (what the calibration gives a ramp SUMO jams for good,
  // docs/sumo.md): its merge node min(v_f rhohat, xi (rho_m - rho), (xi / w_c) C) is on the
  // free-flow branch only where rhohat = 0 (the other two branches are 0 and win the ties
  // above it), so the uncongested region is the face rhohat = 0 of its box, of volume 0.
  // Before the sampler tried that face, RunVerification refused the region as empty.
  const model::ActmModel m(SmallNetwork());
  model::StepInputs in = Nominal(m);
  in.xi.setZero();
  design::GainFile g = HandCertifiedGains(m, in);
  g.region = m.UncongestedRegion(in);
  const int ramp = m.network().num_sections;  // the on-ramp's state
  verify::VerifyOptions o{.runs = 6, .steps = 20, .seed = 3, .disturbance_bound = 1e-4, .trace_runs = {0, 5}};
  const verify::VerifySummary s = verify::RunVerification(m, g, in, o);
  BOOST_TEST_MESSAGE(s.BriefReport());
  // Step 0 of every run is covered: both initial states are in the region at its inputs.
  for (const verify::RunResult& r : s.runs) BOOST_CHECK_GE(r.covered_steps, 1);
  for (const verify::RunTrace& t : s.traces) {
    const Eigen::VectorXd x0 = t.x.col(0), xhat0 = t.xhat.col(0);
    BOOST_CHECK_EQUAL(x0[ramp], 0.0);
    BOOST_CHECK_EQUAL(xhat0[ramp], 0.0);
    // Not the box's corner: the draws spread over the face.
    BOOST_CHECK_GT(x0.head(ramp).maxCoeff(), 0.0);
    BOOST_CHECK_GT((x0 - xhat0).norm(), 0.0);
  }
}

BOOST_AUTO_TEST_CASE(an_empty_region_is_reported_with_the_unmet_constraint) {
  // The uncongested region's branches on a box of states all at half the jam density: there
  // section 1's supply w_c (rho_m - rho_1) is below its capacity, so S_1 is on its congested
  // branch at every state of the box. Every node restricted to its free-flow branch makes the
  // region a down-set of its box, so its lower corner being outside proves it empty.
  const model::ActmModel m(SmallNetwork());
  const model::StepInputs in = Nominal(m);
  design::GainFile g = HandCertifiedGains(m, in);
  g.region = m.UncongestedRegion(in);
  g.region.lower = 0.5 * m.network().JamDensities();
  g.region.upper = g.region.lower;
  // The message of the run's refusal (empty when it runs).
  auto refusal = [&](const design::GainFile& gains) {
    try {
      verify::RunVerification(m, gains, in, {.runs = 2, .steps = 10, .seed = 3});
    } catch (const std::invalid_argument& e) {
      BOOST_TEST_MESSAGE(e.what());
      return std::string(e.what());
    }
    return std::string();
  };
  std::string message = refusal(g);
  BOOST_CHECK(message.find("region 'uncongested' is empty") != std::string::npos);
  BOOST_CHECK(message.find("S_1 (supply of section 1) is on its branch 'w_c (rho_m - rho_1)'") != std::string::npos);
  // A region that is not a down-set is not called empty: the same box, every branch allowed
  // for the outflows (states above critical may then take their capacity branch).
  design::GainFile h = g;
  const model::MinGraph graph = m.BuildMinGraph(in);
  for (int j = 0; j < graph.NumNodes(); ++j)
    if (graph.nodes[j].name.rfind("o_", 0) == 0) h.region.allowed[j].assign(h.region.allowed[j].size(), true);
  message = refusal(h);
  BOOST_CHECK(message.find("no state of region 'uncongested' found") != std::string::npos);
  BOOST_CHECK(message.find("S_1 (supply of section 1)") != std::string::npos);
}

BOOST_AUTO_TEST_SUITE_END()
