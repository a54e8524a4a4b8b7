// The switched certificate (docs/lmi-derivations.md, "switched"): a design on the N = 3
// network with the uncongested region at a decay and the full box with a growth slack,
// its recheck, the gain file round trip, and tampered files that must not recheck: a rate
// or disturbance gain claimed too small a bound, a tampered P, and a class claimed on a
// region whose branch geometry is not the stored one.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/certify.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/design/switched.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "design/three_cells_scenario.h"
#include "multiplier_request.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace fs = std::filesystem;

namespace {

rd::DesignContext Context() { return rampart::testing::ThreeCellsContext("switched_test"); }

rd::DesignRequest Request() {
  const rd::DesignContext c = Context();
  rd::DesignRequest r = rampart::testing::MultiplierRequest(c);
  r.switched = true;
  r.classes = {{"full", rd::MakeRegionForProfile("full", rm::ActmModel(c.scenario.network), c)}};
  r.find_witnesses = false;
  return r;
}

const rd::DesignOutcome& Certified() {
  static const rd::DesignOutcome out = rd::RunDesign(Context(), Request());
  return out;
}

bool Holds(const rd::GainFile& g) { return rd::RecheckCertificate(g).holds; }

}  // namespace

BOOST_AUTO_TEST_SUITE(switched_test)

BOOST_AUTO_TEST_CASE(certified_with_decay_and_growth) {
  const rd::DesignOutcome& out = Certified();
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  const rd::GainFile& g = out.gains;
  BOOST_CHECK_EQUAL(g.formulation, "switched");
  BOOST_REQUIRE_EQUAL(g.classes.size(), 2u);
  BOOST_CHECK_EQUAL(g.classes[0].alpha, 0.05);
  BOOST_CHECK_EQUAL(g.alpha, 0.05);
  // Sections 1 and 2 are unmeasured and decouple somewhere on the full box (a queue tail):
  // no class containing such a regime can have alpha >= 0 (docs/lmi-derivations.md).
  BOOST_CHECK_LT(g.classes[1].alpha, 0.0);
  BOOST_CHECK_GT(g.classes[1].alpha, -1.0);
  BOOST_CHECK(g.certificate.holds);
  BOOST_CHECK(Holds(g));
  // The recheck's blocks: one decrease block per class and the output block.
  BOOST_CHECK_EQUAL(rd::RecheckCertificate(g).blocks.size(), 3u);
}

// The switched LMIs do not use A, but a file designed with another A_source must still
// pass the recheck on load, which derives A from A_source (it used to store A = I).
BOOST_AUTO_TEST_CASE(a_from_the_uncongested_regime_is_stored_and_rechecks) {
  rd::DesignRequest r = Request();
  r.problem.a.source = "regime:uncongested";
  const rd::DesignContext c = Context();
  const rd::DesignOutcome out = rd::RunDesign(c, r);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  BOOST_CHECK_EQUAL(out.gains.a_source, "regime:uncongested");
  const int n = static_cast<int>(out.gains.P.rows());
  BOOST_CHECK(!out.gains.A.isApprox(Eigen::MatrixXd::Identity(n, n)));
  const rd::GainRecheck recheck = rd::RecheckGains(out.gains, c.scenario);
  BOOST_CHECK_MESSAGE(!recheck.mismatch.has_value(), (recheck.mismatch ? recheck.mismatch->Describe() : std::string()));
  BOOST_CHECK_MESSAGE(recheck.is_certified(), recheck.Verdict());
}

// The design reads no files (include/rampart/design/certify.h): a class from a region file
// is resolved once by the caller, so the design still runs when the file is gone; an A
// named by its file alone is refused instead of read.
BOOST_AUTO_TEST_CASE(the_design_reads_no_files) {
  const rd::DesignContext c = Context();
  const fs::path path = fs::temp_directory_path() / ("rampart-switched-class-" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"({"name": "whole box", "base": "full"})";
  rd::DesignRequest r = Request();
  r.classes = {{path.string(), rd::MakeRegionForProfile(path.string(), rm::ActmModel(c.scenario.network), c)}};
  fs::remove(path);
  const rd::DesignOutcome out = rd::RunDesign(c, r);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  BOOST_REQUIRE_EQUAL(out.gains.classes.size(), 2u);
  BOOST_CHECK_EQUAL(out.gains.classes[1].spec, path.string());
  BOOST_CHECK_EQUAL(out.gains.classes[1].region.name, "whole box");

  rd::DesignRequest a = Request();
  a.problem.a.source = path.string();
  BOOST_CHECK_THROW(rd::RunDesign(c, a), rampart::InputError);
}

BOOST_AUTO_TEST_CASE(json_round_trip) {
  const rd::GainFile& g = Certified().gains;
  const fs::path path = fs::temp_directory_path() / ("rampart-switched-" + std::to_string(::getpid()) + ".json");
  rd::WriteGainFile(g, path.string());
  const rd::GainFile r = rd::ReadGainFile(path.string());
  fs::remove(path);
  BOOST_REQUIRE_EQUAL(r.classes.size(), g.classes.size());
  for (size_t c = 0; c < g.classes.size(); ++c) {
    BOOST_CHECK_EQUAL(r.classes[c].alpha, g.classes[c].alpha);
    BOOST_CHECK_EQUAL(r.classes[c].beta, g.classes[c].beta);
    BOOST_CHECK(r.classes[c].branch_a == g.classes[c].branch_a);
    BOOST_CHECK(r.classes[c].region.allowed == g.classes[c].region.allowed);
  }
  BOOST_CHECK(r.P == g.P);
  BOOST_CHECK(Holds(r));
}

BOOST_AUTO_TEST_CASE(too_small_a_bound_is_refused) {
  const rd::GainFile& g = Certified().gains;
  // Non-expansion on the full box: impossible with the strict margin (a decoupled error
  // e = t e_j is a fixed point), so the recheck must fail.
  rd::GainFile a = g;
  a.classes[1].alpha = 0.0;
  BOOST_CHECK(!Holds(a));
  // No disturbance gain in the decay class: the w block would be 0 with Phi != 0.
  rd::GainFile b = g;
  b.classes[0].beta = 0.0;
  BOOST_CHECK(!Holds(b));
  // The full box's growth claimed as the uncongested decay.
  rd::GainFile c = g;
  c.classes[1].alpha = g.classes[0].alpha;
  c.classes[1].beta = g.classes[0].beta;
  BOOST_CHECK(!Holds(c));
  // The top-level claim (alpha, mu0) stronger than class 1's.
  rd::GainFile d = g;
  d.mu0 = 0.5 * g.mu0;
  d.mu = std::sqrt(d.mu0 * d.mu1 + d.mu2);
  BOOST_CHECK(!Holds(d));
}

BOOST_AUTO_TEST_CASE(tampered_p_is_refused) {
  const rd::GainFile& g = Certified().gains;
  rd::GainFile a = g;
  a.P(0, 0) = -a.P(0, 0);  // not positive definite
  BOOST_CHECK(!Holds(a));
  rd::GainFile b = g;
  b.P *= 0.5;  // P >= Z'Z / mu1 no longer holds, or LMI 1 at the stored multipliers
  BOOST_CHECK(!Holds(b));
  rd::GainFile c = g;
  const double big = g.P.diagonal().maxCoeff();
  c.P(0, 1) += 0.5 * big;  // still symmetric, a large change of the Lyapunov function
  c.P(1, 0) += 0.5 * big;
  BOOST_CHECK(!Holds(c));
}

BOOST_AUTO_TEST_CASE(wrong_region_for_the_geometry_is_refused) {
  const rd::GainFile& g = Certified().gains;
  // The decay class claimed on the full box with the uncongested geometry: the geometry
  // derived from the scenario and the full box differs, so the recheck fails.
  rd::GainFile a = g;
  a.classes[0].region = g.classes[1].region;
  a.region = g.classes[1].region;
  BOOST_CHECK(!Holds(a));
  const rd::Certificate ca = rd::RecheckCertificate(a);
  BOOST_REQUIRE(!ca.blocks.empty());
  BOOST_CHECK(ca.blocks.front().name.find("branch geometry") != std::string::npos);
  // Without a scenario the geometry cannot be derived: no certificate.
  rd::GainFile b = g;
  b.scenario_json.clear();
  BOOST_CHECK(!Holds(b));
  // The geometry of the full box with the decay class's numbers: the LMI fails.
  rd::GainFile c = g;
  c.classes[0].region = g.classes[1].region;
  c.region = g.classes[1].region;
  c.classes[0].a_eff = g.classes[1].a_eff;
  c.classes[0].d_free = g.classes[1].d_free;
  c.classes[0].branch_a = g.classes[1].branch_a;
  c.classes[0].branch_b = g.classes[1].branch_b;
  c.classes[0].multipliers = g.classes[1].multipliers;
  BOOST_CHECK(!Holds(c));
}

BOOST_AUTO_TEST_CASE(two_stage_keeps_the_first_class_gain_and_finds_each_class_rate) {
  // docs/lmi-derivations.md, "switched", "Two stages": the observer is the multiplier design
  // of class 1; the full box's rate is the best one for that P, L, so no better than the
  // joint design's (whose P, L are chosen for all classes), and still a growth.
  const rd::DesignContext c = Context();
  rd::DesignRequest plain = Request();
  plain.switched = false;
  plain.classes.clear();
  const rd::DesignOutcome first = rd::RunDesign(c, plain);
  BOOST_REQUIRE_MESSAGE(first.summary.is_certified(), first.summary.FullReport());
  rd::DesignRequest r = Request();
  r.switched_options.two_stage = true;
  const rd::DesignOutcome out = rd::RunDesign(c, r);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  const rd::GainFile& g = out.gains;
  BOOST_CHECK_EQUAL(g.formulation, "switched");
  BOOST_REQUIRE_EQUAL(g.classes.size(), 2u);
  BOOST_CHECK((g.L - first.gains.L).cwiseAbs().maxCoeff() <= 1e-9 * first.gains.L.cwiseAbs().maxCoeff());
  BOOST_CHECK_EQUAL(g.classes[0].alpha, 0.05);
  // Class 1 at its alpha for the same P: its disturbance gain is at most the design's alpha mu0.
  BOOST_CHECK_LE(g.classes[0].beta, first.gains.alpha * first.gains.mu0 * (1.0 + 1e-6));
  BOOST_CHECK_LT(g.classes[1].alpha, 0.0);
  BOOST_CHECK_LE(g.classes[1].alpha, Certified().gains.classes[1].alpha + 1e-6);
  BOOST_CHECK(Holds(g));
  // The rate is the best for that P, L (up to the solve margin): a growth 20 % smaller is refused.
  rd::GainFile t = g;
  t.classes[1].alpha += 0.2 * std::abs(g.classes[1].alpha);
  BOOST_CHECK(!Holds(t));
}

BOOST_AUTO_TEST_CASE(bound_recursion_takes_the_best_applicable_class) {
  const rd::GainFile& g = Certified().gains;
  const rd::SwitchedBound b = rd::SwitchedBound::FromGains(g);
  BOOST_REQUIRE_EQUAL(b.num_classes(), 2);
  int chosen = -1;
  const double both = b.Step(1.0, 0.0, {1, 1}, &chosen);
  BOOST_CHECK_EQUAL(chosen, 0);
  BOOST_CHECK_CLOSE(both, 1.0 - g.classes[0].alpha, 1e-12);
  const double growth = b.Step(1.0, 0.0, {0, 1}, &chosen);
  BOOST_CHECK_EQUAL(chosen, 1);
  BOOST_CHECK_GT(growth, 1.0);
  BOOST_CHECK_LT(b.Step(1.0, 0.0, {0, 0}, &chosen), 0.0);
  BOOST_CHECK_EQUAL(chosen, -1);
  // |e_i| <= sqrt(B (P^-1)_ii) is attained on the ellipsoid e'P e = B.
  const Eigen::MatrixXd Pi = g.P.inverse();
  const Eigen::VectorXd e = Pi.col(0) / std::sqrt(Pi(0, 0));  // e'P e = 1, e_0 = sqrt((P^-1)_00)
  BOOST_CHECK_CLOSE(e.dot(g.P * e), 1.0, 1e-8);
  BOOST_CHECK_CLOSE(b.CellBound(1.0, 0), std::abs(e(0)), 1e-8);
}

// Disturbance groups (docs/lmi-derivations.md, "Disturbance groups"): one gain per group
// of w. On the uncongested region alone (one class), the single-ball solution is feasible
// for the grouped program (every group gain = beta), so the grouped optimum of
// sum_g beta_g wbar_g^2 is at most beta sum_g wbar_g^2 of the single-ball design.
namespace {

rd::DesignOutcome SwitchedGroupedDesign(const std::string& groups, const std::string& scale) {
  rd::DesignRequest r = Request();
  r.classes.clear();
  r.switched_options.disturbance_groups = groups;
  r.disturbance_scale = scale;
  return rd::RunDesign(Context(), r);
}

const rd::DesignOutcome& SwitchedPerChannelDesign() {
  static const rd::DesignOutcome out = SwitchedGroupedDesign("per-channel", "protocol");
  return out;
}

}  // namespace

BOOST_AUTO_TEST_CASE(grouped_bound_is_at_most_the_single_ball_bound) {
  const rd::DesignOutcome single = SwitchedGroupedDesign("single", "protocol");
  BOOST_REQUIRE_MESSAGE(single.summary.is_certified(), single.summary.FullReport());
  BOOST_CHECK(single.gains.disturbance_groups == "single");
  BOOST_CHECK_EQUAL(single.gains.classes.front().beta_groups.size(), 0);
  const rd::DesignOutcome& per = SwitchedPerChannelDesign();
  BOOST_REQUIRE_MESSAGE(per.summary.is_certified(), per.summary.FullReport());
  const rd::GainFile& g = per.gains;
  const int n = static_cast<int>(g.P.rows()), p = static_cast<int>(g.C.rows());
  BOOST_CHECK_EQUAL(g.disturbance_groups, "per-channel");
  BOOST_REQUIRE_EQUAL(g.disturbance_scale.size(), n + p);
  BOOST_REQUIRE_EQUAL(g.classes.front().beta_groups.size(), n + p);
  BOOST_CHECK(Holds(g));
  // The one-ball claim that readers ignoring the groups get: beta = max_g beta_g.
  BOOST_CHECK_EQUAL(g.classes.front().beta, g.classes.front().beta_groups.maxCoeff());
  const Eigen::VectorXd w2 = g.disturbance_scale.cwiseAbs2();
  const double grouped = g.classes.front().beta_groups.dot(w2);
  const double ball = single.gains.classes.front().beta * w2.sum();
  BOOST_TEST_MESSAGE("per-channel " << grouped << ", one ball " << ball);
  BOOST_CHECK_LE(grouped, ball * (1.0 + 1e-5));
  // Readings and process: the same inequality with two groups.
  const rd::DesignOutcome two = SwitchedGroupedDesign("readings-process", "protocol");
  BOOST_REQUIRE_MESSAGE(two.summary.is_certified(), two.summary.FullReport());
  BOOST_REQUIRE_EQUAL(two.gains.classes.front().beta_groups.size(), 2);
  const Eigen::VectorXd s2 = two.gains.disturbance_scale.cwiseAbs2();
  BOOST_CHECK_CLOSE(s2.sum(), w2.sum(), 1e-9);  // the same channel scales, grouped
  BOOST_CHECK_LE(two.gains.classes.front().beta_groups.dot(s2), ball * (1.0 + 1e-5));
  BOOST_CHECK(Holds(two.gains));
}

BOOST_AUTO_TEST_CASE(grouped_file_round_trip_and_tampering_is_refused) {
  const rd::GainFile& g = SwitchedPerChannelDesign().gains;
  BOOST_REQUIRE(g.certificate.holds);
  const fs::path path = fs::temp_directory_path() / ("rampart-grouped-" + std::to_string(::getpid()) + ".json");
  rd::WriteGainFile(g, path.string());
  const rd::GainFile r = rd::ReadGainFile(path.string());
  fs::remove(path);
  BOOST_CHECK(r.disturbance_group_of == g.disturbance_group_of);
  BOOST_CHECK(r.classes.front().beta_groups == g.classes.front().beta_groups);
  BOOST_CHECK(Holds(r));
  // Every group gain halved: the bound claimed is too small.
  rd::GainFile a = g;
  a.classes.front().beta_groups *= 0.5;
  BOOST_CHECK(!Holds(a));
  // The gain of the channel with the largest gain set to 0.
  rd::GainFile b = g;
  Eigen::Index largest = 0;
  g.classes.front().beta_groups.maxCoeff(&largest);
  b.classes.front().beta_groups(largest) = 0.0;
  BOOST_CHECK(!Holds(b));
  // The one-ball beta below the largest group gain.
  rd::GainFile c = g;
  c.classes.front().beta = 0.5 * g.classes.front().beta;
  c.mu0 = c.classes.front().beta / c.alpha;
  c.mu = std::sqrt(c.mu0 * c.mu1 + c.mu2);
  BOOST_CHECK(!Holds(c));
  // A stored group map that is not the mode's (two channels swapped).
  rd::GainFile d = g;
  std::swap(d.disturbance_group_of[0], d.disturbance_group_of[1]);
  BOOST_CHECK(!Holds(d));
  // Another mode with these gains, or the groups dropped while the gains stay.
  rd::GainFile e = g;
  e.disturbance_groups = "readings-process";
  e.disturbance_group_of = rm::DisturbanceGroupMap("readings-process", static_cast<int>(g.P.rows()),
                                                   static_cast<int>(g.C.rows()));
  BOOST_CHECK(!Holds(e));
  rd::GainFile f = g;
  f.disturbance_groups = "single";
  BOOST_CHECK(!Holds(f));
  // The bound recursion with the groups: sum_g beta_g w_g^2, not beta |w|^2.
  const rd::SwitchedBound bound = rd::SwitchedBound::FromGains(g);
  const Eigen::VectorXd w = g.disturbance_scale;
  BOOST_CHECK_CLOSE(bound.StepWith(0.0, w, {1}), g.classes.front().beta_groups.dot(w.cwiseAbs2()), 1e-10);
  BOOST_CHECK_LE(bound.StepWith(0.0, w, {1}), bound.Step(0.0, w.squaredNorm(), {1}) * (1.0 + 1e-12));
}

BOOST_AUTO_TEST_CASE(grouped_two_stage_keeps_the_grouped_class_one_gain) {
  // docs/lmi-derivations.md, "Disturbance groups", two stages: class 1's P and L are the
  // one-class grouped design's, the full box gets its growth rate and group gains for them.
  rd::DesignRequest r = Request();
  r.switched_options.two_stage = true;
  r.switched_options.disturbance_groups = "per-channel";
  const rd::DesignOutcome out = rd::RunDesign(Context(), r);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  const rd::GainFile& g = out.gains;
  const rd::GainFile& first = SwitchedPerChannelDesign().gains;
  BOOST_REQUIRE_EQUAL(g.classes.size(), 2u);
  BOOST_CHECK((g.L - first.L).cwiseAbs().maxCoeff() <= 1e-9 * first.L.cwiseAbs().maxCoeff());
  BOOST_CHECK_LT(g.classes[1].alpha, 0.0);
  BOOST_REQUIRE_EQUAL(g.classes[1].beta_groups.size(), g.classes[0].beta_groups.size());
  BOOST_CHECK(Holds(g));
  // No disturbance gain at all in the growth class (Phi != 0 couples w), or class 1's halved.
  rd::GainFile t = g;
  t.classes[1].beta_groups.setZero();
  BOOST_CHECK(!Holds(t));
  rd::GainFile u = g;
  u.classes[0].beta_groups *= 0.5;
  BOOST_CHECK(!Holds(u));
  // The growth rate claimed 20 % smaller than the best for that P, L.
  rd::GainFile v = g;
  v.classes[1].alpha += 0.2 * std::abs(g.classes[1].alpha);
  BOOST_CHECK(!Holds(v));
}

BOOST_AUTO_TEST_SUITE_END()
