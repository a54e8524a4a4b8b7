// The NLopt search over (alpha, log10 mu0) on a small network (N = 3): it finds a point
// at least as good as the paper's fixed constants, infeasible points are flagged, and
// mu does not depend on mu0 (docs/paper-notes.md section 2, homogeneity).
#include <cmath>
#include <sstream>

#include <boost/test/unit_test.hpp>

#include "rampart/design/design.h"
#include "rampart/design/search.h"
#include "design/small_network.h"

namespace rd = rampart::design;
namespace rm = rampart::model;

BOOST_AUTO_TEST_SUITE(search_test)

BOOST_FIXTURE_TEST_CASE(search_improves_on_fixed_constants_and_mu0_is_flat, rampart::testing::SmallNetworkSetup) {
  const rm::StepInputs& in = inputs;
  const rm::Region region = rd::MakeRegion("uncongested", model, in);
  rd::ProblemOptions po;
  po.lipschitz_samples = 50;
  const rd::ObserverProblem d = rd::MakeObserverProblem(model, in, rd::SensorMatrix(5, {2}), region, po, nullptr);
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  rd::SearchOptions so;
  so.grid_points = 5;
  so.max_evaluations = 12;
  so.progress = false;
  const rd::SearchSummary s = rd::SearchAlphaMu0(d, o, so);
  BOOST_REQUIRE(s.found);
  BOOST_REQUIRE_GT(s.fixed_mu, 0.0);
  // The search starts from a grid and keeps the best certified evaluation, so it is no
  // worse than alpha = 0.05 up to solver accuracy (1e-4 relative).
  BOOST_CHECK_LE(s.best_mu, s.fixed_mu * (1.0 + 1e-4));
  BOOST_CHECK_GT(s.best_alpha, 0.0);
  BOOST_CHECK_LT(s.best_alpha, 1.0);
  // alpha close to 1 asks V to vanish in one step: with one sensor on 5 states that is
  // infeasible, so the grid's last point (alpha = 0.999) must be flagged, not scored.
  bool flagged = false;
  for (const rd::SearchEvaluation& e : s.evaluations)
    if (e.phase == "grid" && e.alpha > 0.99) flagged = !e.feasible && e.mu == 0.0;
  BOOST_CHECK(flagged);
  // Homogeneity: the three mu0 probes (1e-3, 1, 1e3) agree to solver accuracy.
  BOOST_CHECK_LT(s.mu0_flatness, 1e-3);
  // Table and CSV: a header plus one line per evaluation.
  std::istringstream csv(s.Csv());
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  BOOST_CHECK_EQUAL(lines, static_cast<int>(s.evaluations.size()) + 1);
  BOOST_CHECK_EQUAL(s.Csv().rfind("evaluation,phase,alpha,mu0,mu,mu1,feasible,status,seconds\n", 0), 0u);
}

BOOST_AUTO_TEST_SUITE_END()
