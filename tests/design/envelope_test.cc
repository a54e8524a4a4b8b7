// Time-varying split ratios in design (design/src/context.cc, design.cc): the certified
// Lipschitz bound covers the envelope of every (beta, xi) of the profile, not step 1's.
#include <boost/test/unit_test.hpp>

#include "rampart/design/design.h"
#include "rampart/model/actm.h"
#include "small_network.h"

namespace rd = rampart::design;
namespace rm = rampart::model;

BOOST_AUTO_TEST_SUITE(envelope_test)

// Reference: the bound at each beta alone. The envelope's bound (hull of the enclosures)
// is at least the larger of the two, and the nominal-only bound is the smaller one.
BOOST_FIXTURE_TEST_CASE(gamma_covers_every_split_ratio, rampart::testing::SmallNetworkSetup) {
  rm::StepInputs low = inputs, high = low;
  high.beta[0] = 0.9;
  const rm::Region region = model.FullRegion();
  const Eigen::MatrixXd C = rd::SensorMatrix(5, {2});
  rd::ProblemOptions po;
  po.lipschitz_samples = 0;
  rd::ProblemInfo a, b, both;
  rd::MakeObserverProblem(model, low, C, region, po, &a);
  rd::MakeObserverProblem(model, high, C, region, po, &b);
  po.envelope = {high};
  const rd::ObserverProblem d = rd::MakeObserverProblem(model, low, C, region, po, &both);
  BOOST_TEST_MESSAGE("gamma: beta 0.1 " << a.gamma_upper_bound << ", beta 0.9 " << b.gamma_upper_bound
                                        << ", envelope " << both.gamma_upper_bound);
  BOOST_TEST(a.gamma_upper_bound != b.gamma_upper_bound);
  BOOST_TEST(both.gamma_upper_bound >= std::max(a.gamma_upper_bound, b.gamma_upper_bound) * (1 - 1e-12));
  BOOST_TEST(d.gamma == both.gamma_upper_bound);
}

BOOST_AUTO_TEST_SUITE_END()
