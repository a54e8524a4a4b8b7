// The largest certified sub-region (include/rampart/design/largest_region.h) on the N = 3
// network with one sensor (section 3): the region found certifies and has no witness, every
// branch it forbids comes back with a witness verified here on the model or a design that
// does not certify, it contains the
// uncongested regime, and its region file reads back to the same region.
#include <filesystem>
#include <fstream>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/gain_file.h"
#include "rampart/design/largest_region.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "design/three_cells_scenario.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
namespace fs = std::filesystem;

namespace {

struct LargestRegionCase {
  rd::DesignContext context = rampart::testing::ThreeCellsContext("largest_region_test");
  rm::ActmModel model{context.scenario.network};
  rd::DesignRequest request;
  rd::LargestRegionSummary summary;
  LargestRegionCase() {
    request.region = rd::MakeRegionForProfile("full", model, context);
    request.design.formulation = rd::Formulation::kMultiplier;
    summary = rd::FindLargestRegion(context, request);
  }
};

const LargestRegionCase& LargestRegionFound() {
  static const LargestRegionCase c;
  return c;
}

fs::path LargestRegionScratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("rampart_largest_region_test_" + name);
  fs::remove(p);
  return p;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(largest_region_test)

BOOST_AUTO_TEST_CASE(region_certifies_and_has_no_witness) {
  const LargestRegionCase& c = LargestRegionFound();
  const rd::LargestRegionSummary& s = c.summary;
  BOOST_REQUIRE_MESSAGE(s.is_certified(), s.FullReport());
  BOOST_CHECK(s.maximal);
  BOOST_CHECK(rd::RecheckCertificate(s.outcome.gains).holds);
  BOOST_CHECK(s.outcome.gains.region.allowed == s.region.allowed);
  // The full box is refuted for this layout, so something was removed; the box is kept.
  BOOST_CHECK(!s.forbidden.empty());
  BOOST_CHECK_EQUAL((s.region.lower - c.request.region.lower).norm(), 0.0);
  BOOST_CHECK_EQUAL((s.region.upper - c.request.region.upper).norm(), 0.0);
  const std::vector<int> unmeasured = c.context.scenario.sensors.UnmeasuredStates(c.context.scenario.network);
  BOOST_CHECK(rd::FindDecouplingWitnesses(c.model, c.context.inputs, s.region, unmeasured).empty());
  // Free flow stays in: every node keeps its free-flow branch (index 0).
  for (size_t v = 0; v < s.region.allowed.size(); ++v) BOOST_CHECK(s.region.allowed[v][0]);
}

BOOST_AUTO_TEST_CASE(every_forbidden_branch_brings_back_a_witness_or_a_refusal) {
  // Inclusion-maximal: allowing any forbidden branch back gives a region with a witness
  // (then no certificate exists there, docs/lmi-derivations.md "Theorem W"), checked here
  // on the model itself, or one on which the design does not certify, checked again here.
  const LargestRegionCase& c = LargestRegionFound();
  const rd::LargestRegionSummary& s = c.summary;
  BOOST_REQUIRE(s.is_certified());
  const int n = c.context.scenario.network.NumStates();
  const std::vector<int> unmeasured = c.context.scenario.sensors.UnmeasuredStates(c.context.scenario.network);
  int by_witness = 0;
  for (const rd::ForbiddenBranch& f : s.forbidden) {
    BOOST_CHECK(f.tested);
    BOOST_CHECK(!s.region.allowed[f.node][f.branch]);
    rm::Region wider = s.region;
    wider.allowed[f.node][f.branch] = true;
    wider = rd::TightenForProfile(wider, c.model, c.context);
    const auto w = rd::FindDecouplingWitnesses(c.model, c.context.inputs, wider, unmeasured);
    BOOST_CHECK_EQUAL(f.proved_by_witness, !w.empty());
    if (!f.proved_by_witness) {
      // Refused by the design alone: the wider region indeed does not certify.
      rd::DesignRequest q = c.request;
      q.region = wider;
      q.find_witnesses = false;
      BOOST_CHECK_MESSAGE(!rd::RunDesign(c.context, q).summary.is_certified(), f.node_name + ": " + f.reason);
      continue;
    }
    ++by_witness;
    for (const rd::DecouplingWitness& x : w) {
      BOOST_CHECK(c.model.InRegion(wider, x.x, c.context.inputs));
      const Eigen::MatrixXd J = c.model.Jacobian(x.x, c.context.inputs) + Eigen::MatrixXd::Identity(n, n);
      BOOST_CHECK_SMALL((J.col(x.state) - Eigen::VectorXd::Unit(n, x.state)).norm(), 1e-14);
    }
  }
  BOOST_CHECK_GT(by_witness, 0);
}

BOOST_AUTO_TEST_CASE(region_file_reads_back_to_the_same_region) {
  const LargestRegionCase& c = LargestRegionFound();
  const rd::LargestRegionSummary& s = c.summary;
  BOOST_REQUIRE(s.is_certified());
  const fs::path p = LargestRegionScratch("round_trip.json");
  std::ofstream(p) << rd::RegionFileText(s.region, "test");
  const rm::Region back = rd::MakeRegionForProfile(p.string(), c.model, c.context);
  BOOST_CHECK_EQUAL(back.name, s.region.name);
  BOOST_CHECK(back.allowed == s.region.allowed);
  BOOST_CHECK_EQUAL((back.lower - s.region.lower).norm(), 0.0);
  BOOST_CHECK_EQUAL((back.upper - s.region.upper).norm(), 0.0);
  fs::remove(p);
}

BOOST_AUTO_TEST_CASE(allowed_table_of_the_wrong_shape_is_bad_input) {
  const LargestRegionCase& c = LargestRegionFound();
  const fs::path p = LargestRegionScratch("bad.json");
  std::ofstream(p) << R"({"allowed": [[true, false]]})";
  BOOST_CHECK_THROW(rd::MakeRegionForProfile(p.string(), c.model, c.context), rampart::InputError);
  std::ofstream(p, std::ios::trunc) << R"({"description": 3})";
  BOOST_CHECK_THROW(rd::MakeRegionForProfile(p.string(), c.model, c.context), rampart::InputError);
  fs::remove(p);
}

BOOST_AUTO_TEST_SUITE_END()
