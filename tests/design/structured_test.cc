// Structured formulations (docs/lmi-derivations.md, "Structured formulations"): patterned
// LMI variables, banded P and local gains keep the dense certificate's meaning, and the
// sparse Cholesky recheck agrees with the dense one.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/lmi.h"
#include "rampart/model/corridor.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
using Eigen::MatrixXd;

namespace {

// N = 8, an on- and an off-ramp at sections 2, 4, 6, 8 (n = 16), sections 3, 6, 8 and
// every ramp measured (p = 11).
struct Corridor {
  rm::Scenario scenario;
  rd::DesignContext context;
  rm::ActmModel model;
  Corridor()
      : scenario(Make()), context(rd::MakeDesignContext(scenario)), model(scenario.network) {}
  static rm::Scenario Make() {
    rm::CorridorSpec spec;
    spec.num_sections = 8;
    spec.ramp_every = 2;
    spec.sensor_every = 3;
    spec.steps = 50;
    return rm::GenerateCorridor(spec);
  }
  rd::ObserverProblem Problem(int bandwidth, int radius) const {
    const rm::Region r = rd::MakeRegion("uncongested", model, context.inputs);
    rd::ProblemOptions o;
    o.lipschitz_samples = 0;
    o.p_bandwidth_cells = bandwidth;
    o.gain_radius_cells = radius;
    const MatrixXd C = scenario.sensors.OutputMatrix(scenario.network);
    return rd::MakeObserverProblem(model, context.inputs, C, r, o, nullptr);
  }
};

rd::DesignSummary Design(const rd::ObserverProblem& d, rd::GainFile* g) {
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  o.alpha = 0.05;
  return rd::SolveTheoremOne(d, o, g);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(structured_test)

// A patterned variable has one coordinate per free entry, and its LMI is the dense
// variable's LMI at the same (zero-padded) value.
BOOST_AUTO_TEST_CASE(pattern_variable_equals_dense_restriction) {
  MatrixXd K(3, 3);
  K << 1, 2, 0, -1, 0.5, 3, 0, 1, -2;
  auto build = [&](bool patterned, rd::Variable* v) {
    rd::LmiProgram prog;
    *v = patterned ? prog.AddSymmetricPattern("P", 3, {{0, 0}, {1, 1}, {2, 2}, {0, 1}})
                   : prog.AddSymmetric("P", 3);
    rd::BlockLmi lmi("test", {3});
    lmi.Set(0, 0, K.transpose() * *v + *v * K);
    prog.AddLmi(std::move(lmi));
    return prog.Compile();
  };
  rd::Variable vp, vd;
  const rd::CompiledLmiProgram cp = build(true, &vp), cd = build(false, &vd);
  BOOST_TEST(cp.problem.num_variables() == 4);
  BOOST_TEST(cd.problem.num_variables() == 6);
  MatrixXd value(3, 3);
  value << 2, -1, 0, -1, 3, 0, 0, 0, 1.5;
  Eigen::VectorXd xp = Eigen::VectorXd::Zero(4), xd = Eigen::VectorXd::Zero(6);
  cp.SetValue(vp, value, xp);
  cd.SetValue(vd, value, xd);
  BOOST_TEST((cp.Value(vp, xp) - value).norm() == 0.0);
  BOOST_TEST((cp.LmiValue(0, xp) - cd.LmiValue(0, xd)).norm() <= 1e-14);
  BOOST_TEST((MatrixXd(cp.LmiValueSparse(0, xp)) - cp.LmiValue(0, xp)).norm() <= 1e-14);
  rd::LmiProgram bad;
  BOOST_CHECK_THROW(bad.AddSymmetricPattern("P", 3, {{1, 0}}), std::logic_error);
  BOOST_CHECK_THROW(bad.AddFullPattern("Y", 3, 2, {{0, 2}}), std::logic_error);
}

// Banded P (1 cell) and gains within 1 cell: certified on the uncongested region (a linear,
// stable error system), with the zeros where the structure puts them, and mu no better
// than the dense design's (the structured problem is a restriction of the dense one).
BOOST_AUTO_TEST_CASE(banded_local_design_is_certified_and_structured) {
  const Corridor c;
  const int n = c.scenario.network.NumStates();
  rd::GainFile dense, local;
  const rd::DesignSummary sd = Design(c.Problem(-1, -1), &dense);
  BOOST_TEST_REQUIRE(sd.is_certified(), sd.FullReport());
  const rd::ObserverProblem d = c.Problem(1, 1);
  BOOST_TEST(d.sparsity.dilated);
  const rd::DesignSummary ss = Design(d, &local);
  BOOST_TEST_REQUIRE(ss.is_certified(), ss.FullReport());
  BOOST_TEST(ss.num_variables < sd.num_variables);
  BOOST_TEST(local.mu >= dense.mu * (1.0 - 1e-6));
  const std::vector<int> cell = rd::StateCells(c.scenario.network);
  const std::vector<int> measured = c.scenario.sensors.StateIndices(c.scenario.network);
  int local_nonzeros = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b)
      if (std::abs(cell[a] - cell[b]) > 1) BOOST_TEST(local.P(a, b) == 0.0);
    for (int k = 0; k < static_cast<int>(measured.size()); ++k) {
      if (std::abs(cell[a] - cell[measured[k]]) > 1) {
        BOOST_TEST(local.L(a, k) == 0.0);
      } else {
        local_nonzeros += local.L(a, k) != 0.0;
      }
    }
  }
  BOOST_TEST(local_nonzeros > 0);
}

// The sparse Cholesky recheck decides as the dense one, its lambda_max is an upper bound on
// the dense value (bisection after a factorization), and a wrong gain fails both.
BOOST_AUTO_TEST_CASE(sparse_recheck_agrees_with_dense) {
  const Corridor c;
  rd::GainFile g;
  const rd::DesignSummary s = Design(c.Problem(2, 1), &g);
  BOOST_TEST_REQUIRE(s.is_certified(), s.FullReport());
  const rd::Certificate dense = rd::RecheckCertificate(g, rd::RecheckMethod::kDense);
  const rd::Certificate sparse = rd::RecheckCertificate(g, rd::RecheckMethod::kSparseCholesky);
  BOOST_TEST(dense.holds);
  BOOST_TEST(sparse.holds);
  BOOST_TEST(sparse.method == "sparse Cholesky (CHOLMOD)");
  BOOST_TEST_REQUIRE(dense.blocks.size() == sparse.blocks.size());
  for (size_t k = 0; k < dense.blocks.size(); ++k) {
    const double scale = std::abs(dense.blocks[k].max_eigenvalue);
    BOOST_TEST(sparse.blocks[k].max_eigenvalue >= dense.blocks[k].max_eigenvalue - 1e-9 * scale);
    // 40 bisection steps on [margin, min diagonal]: within 1e-12 of that range.
    BOOST_TEST(sparse.blocks[k].max_eigenvalue <=
               dense.blocks[k].max_eigenvalue + 1e-3 * scale + 1e-11 * g.P.cwiseAbs().maxCoeff());
  }
  BOOST_TEST(sparse.p_min_eigenvalue >= dense.p_min_eigenvalue * (1.0 - 1e-9));
  BOOST_TEST(sparse.p_min_eigenvalue <= dense.p_min_eigenvalue * (1.0 + 1e-6));
  rd::GainFile wrong = g;
  wrong.L *= 40.0;  // far too much correction: the error dynamics are no longer contractive
  BOOST_TEST(!rd::RecheckCertificate(wrong, rd::RecheckMethod::kDense).holds);
  BOOST_TEST(!rd::RecheckCertificate(wrong, rd::RecheckMethod::kSparseCholesky).holds);
}

// The sparse recheck bisects on shifted matrices, half of which are not positive definite:
// that is an answer, and CHOLMOD must not print a warning for each (it printed 66 lines
// on stdout or stderr at N = 500).
BOOST_AUTO_TEST_CASE(sparse_recheck_prints_nothing) {
  const Corridor c;
  rd::GainFile g;
  const rd::DesignSummary s = Design(c.Problem(2, 1), &g);
  BOOST_TEST_REQUIRE(s.is_certified(), s.FullReport());
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "rampart_structured_test_output.txt";
  std::fflush(stdout);
  std::fflush(stderr);
  const int out = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  BOOST_TEST_REQUIRE(out >= 0);
  const int saved_out = dup(1), saved_err = dup(2);
  dup2(out, 1);
  dup2(out, 2);
  const rd::Certificate sparse = rd::RecheckCertificate(g, rd::RecheckMethod::kSparseCholesky);
  std::fflush(stdout);
  std::fflush(stderr);
  dup2(saved_out, 1);
  dup2(saved_err, 2);
  close(saved_out);
  close(saved_err);
  close(out);
  std::ifstream in(file);
  std::stringstream printed;
  printed << in.rdbuf();
  std::filesystem::remove(file);
  BOOST_TEST(sparse.holds);
  BOOST_TEST(printed.str().empty(), "printed: " << printed.str().substr(0, 200));
}

// The end-game stall of the chordal path (docs/sdp-solver.md, "The swapped layouts that
// still fail"): N = 40 (`rampart scenario corridor --sections 40 --ramp-every 3
// --sensor-every 4`), sensor s8 moved to s14, structured (bandwidth 2, radius 2),
// uncongested. SDPA (pdFEAS) and CSDP (Success) solve it at 1.0915833; the dual-residual
// safeguard held every dual step at its floor 0.035 from iteration 31 and the run ended
// InsufficientProgress (gap 1.6e-5). Now the safeguard lets go after three such steps.
BOOST_AUTO_TEST_CASE(swapped_corridor_layout_certifies_after_a_dual_safeguard_stall) {
  rm::CorridorSpec spec;
  spec.num_sections = 40;
  spec.ramp_every = 3;
  spec.sensor_every = 4;
  spec.steps = 50;
  const rm::Scenario scenario = rm::GenerateCorridor(spec);
  const rd::DesignContext context = rd::MakeDesignContext(scenario);
  const rm::ActmModel model(scenario.network);
  std::string sensors = "s4,s12,s14,s16,s20,s24,s28,s32,s36,s40";
  for (int k = 1; k <= 13; ++k) sensors += ",on" + std::to_string(k) + ",off" + std::to_string(k);
  const rm::SensorLayout layout = rd::ParseSensorList(sensors, scenario.network);
  rd::ProblemOptions o;
  o.lipschitz_samples = 0;
  o.p_bandwidth_cells = 2;
  o.gain_radius_cells = 2;
  const rd::ObserverProblem d =
      rd::MakeObserverProblem(model, context.inputs, layout.OutputMatrix(scenario.network),
                              rd::MakeRegion("uncongested", model, context.inputs), o, nullptr);
  rd::GainFile g;
  const rd::DesignSummary s = Design(d, &g);
  BOOST_TEST_MESSAGE(s.BriefReport() << "; " << s.solver.BriefReport());
  BOOST_TEST(s.is_certified(), s.BriefReport());
  BOOST_TEST(s.solver.chordal_used);
}

BOOST_AUTO_TEST_SUITE_END()
