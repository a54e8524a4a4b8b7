// SDPLIB 1.2 problems (read in place from RAMPART_SDPLIB_DIR): every problem solved to
// its reference objective, infp1 / infd1 reported infeasible on the correct side (SDPA
// convention), at most 40 iterations each. Skipped with a message when the folder is absent.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <boost/test/unit_test.hpp>
#include <Eigen/Eigenvalues>

#include "rampart/sdp/sdpa_io.h"
#include "rampart/sdp/solver.h"

namespace sdp = rampart::sdp;

namespace {

std::string SdplibDir() {
  const char* dir = std::getenv("RAMPART_SDPLIB_DIR");
  return dir != nullptr ? dir : "";
}

bool Available(const std::string& name) {
  const std::string dir = SdplibDir();
  if (dir.empty() || !std::filesystem::exists(dir + "/" + name + ".dat-s")) {
    BOOST_TEST_MESSAGE("skipped: " << name << ".dat-s not found (RAMPART_SDPLIB_DIR='" << dir << "')");
    return false;
  }
  return true;
}

// Reference optimal values: the table in the README that comes with SDPLIB 1.2 (Borchers,
// "as published with SDPLIB 1.2"), with the number of significant digits printed there.
struct Reference {
  const char* name;
  double objective;
  int digits;
  double relative_tolerance;
  /// Must end Solved (all tolerances 1e-8). The others must reach the objective; they
  /// may end AlmostSolved (control3 and the ill-posed hinf problems: see
  /// docs/sdp-solver.md, "Known limitations"), never InsufficientProgress: hinf3 did before
  /// the conjugate-gradient refinement of the dual direction ("Method" 7), its dual
  /// infeasibility stuck at ~1e-6 by directions the plain refinement could not correct.
  bool must_be_solved;
};
const Reference kReferences[] = {
    {"control1", 1.778463e+01, 7, 1e-6, true},  {"control2", 8.300000e+00, 7, 1e-6, true},
    {"control3", 1.363327e+01, 7, 1e-6, false}, {"hinf1", 2.0326e+00, 5, 1e-3, false},
    {"hinf2", 1.0967e+01, 5, 1e-3, false},      {"hinf3", 5.69e+01, 3, 1e-3, false},
    {"truss1", -8.999996e+00, 7, 1e-6, true},   {"truss2", -1.233804e+02, 7, 1e-6, true},
    {"truss3", -9.109996e+00, 7, 1e-6, true},   {"truss4", -9.009996e+00, 7, 1e-6, true},
    {"theta1", 2.300000e+01, 7, 1e-6, true},    {"theta2", 3.287917e+01, 7, 1e-6, true},
    {"qap5", -4.360e+02, 4, 1e-6, true},        {"gpp100", -4.49435e+01, 6, 1e-6, true},
    {"mcp100", 2.261574e+02, 7, 1e-6, true},    {"arch0", 5.66517e-01, 6, 1e-6, true},
};

/// An SDPLIB file read in place and solved with the default options.
struct SolvedSdplibFile {
  sdp::Problem p;
  sdp::Solution s;
  sdp::SolverSummary summary;
  explicit SolvedSdplibFile(const std::string& name)
      : p(sdp::ReadSdpa(SdplibDir() + "/" + name + ".dat-s")), summary(sdp::Solve(p, sdp::SolverOptions{}, &s)) {
    BOOST_TEST_MESSAGE(name << ": " << summary.BriefReport());
  }
};

void CheckSolved(const Reference& r) {
  if (!Available(r.name)) return;
  const SolvedSdplibFile solved(r.name);
  const sdp::SolverSummary& summary = solved.summary;
  // Allowed error: the stated relative tolerance plus half a unit in the last printed
  // digit of the reference (the table's own rounding).
  const double half_unit =
      0.5 * std::pow(10.0, std::floor(std::log10(std::fabs(r.objective))) - (r.digits - 1));
  const double allowed = r.relative_tolerance * std::fabs(r.objective) + half_unit;
  const sdp::SolverStatus st = summary.status;
  if (r.must_be_solved) {
    BOOST_TEST(st == sdp::SolverStatus::kSolved, r.name << " status " << ToString(st));
  } else {
    BOOST_TEST(sdp::IsSolutionUsable(st), r.name << " status " << ToString(st));
  }
  BOOST_TEST(std::fabs(summary.primal_objective - r.objective) <= allowed,
             r.name << " primal " << summary.primal_objective << " vs " << r.objective);
  BOOST_TEST(std::fabs(summary.dual_objective - r.objective) <= allowed,
             r.name << " dual " << summary.dual_objective << " vs " << r.objective);
  BOOST_TEST(summary.iterations <= 40, r.name << " iterations " << summary.iterations);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sdplib_test)

BOOST_AUTO_TEST_CASE(control) {
  for (const Reference& r : kReferences) {
    if (std::string(r.name).rfind("control", 0) == 0) CheckSolved(r);
  }
}
BOOST_AUTO_TEST_CASE(hinf) {
  for (const Reference& r : kReferences) {
    if (std::string(r.name).rfind("hinf", 0) == 0) CheckSolved(r);
  }
}
BOOST_AUTO_TEST_CASE(truss_theta_qap_gpp_mcp_arch, *boost::unit_test::label("heavy")) {
  for (const Reference& r : kReferences) {
    const std::string n = r.name;
    if (n.rfind("control", 0) != 0 && n.rfind("hinf", 0) != 0) CheckSolved(r);
  }
}

// infp1: no x with sum F_i x_i - F_0 >= 0 (CSDP 6.2 reports the same file "dual
// infeasible" in its own convention, where our primal is its dual).
BOOST_AUTO_TEST_CASE(infp1_primal_infeasible) {
  if (!Available("infp1")) return;
  const auto& [p, s, summary] = SolvedSdplibFile("infp1");
  BOOST_TEST(summary.status == sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(summary.certificate_residual <= 1e-8);
  // Detected in the main run by the projected-ray test (docs/sdp-solver.md), without the
  // phase-1 fallback: CSDP 6.2 needs 7 iterations on this file.
  BOOST_TEST(summary.iterations <= 10);
  // Independent check of the ray: tr(F_0 Y) = 1, ||tr(F_i Y)|| small, Y >= 0.
  double f0y = 0.0;
  Eigen::VectorXd aty = Eigen::VectorXd::Zero(p.num_variables());
  for (int k = 0; k <= p.num_variables(); ++k) {
    double v = 0.0;
    for (const sdp::Entry& e : p.constraint_matrices[k]) {
      v += (e.row == e.col ? 1.0 : 2.0) * e.value * s.Y.blocks[e.block](e.row, e.col);
    }
    if (k == 0) f0y = v; else aty[k - 1] = v;
  }
  BOOST_TEST(std::fabs(f0y - 1.0) < 1e-10);
  BOOST_TEST(aty.norm() <= 1e-8);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s.Y.blocks[0]);
  BOOST_TEST(eig.eigenvalues()(0) >= -1e-12);
}

// infd1: no Y >= 0 with tr(F_i Y) = c_i; the ray x has sum F_i x_i >= 0 and c'x = -1.
BOOST_AUTO_TEST_CASE(infd1_dual_infeasible) {
  if (!Available("infd1")) return;
  const auto& [p, s, summary] = SolvedSdplibFile("infd1");
  BOOST_TEST(summary.status == sdp::SolverStatus::kDualInfeasible);
  BOOST_TEST(summary.iterations <= 40);
  BOOST_TEST(std::fabs(p.c.dot(s.x) + 1.0) < 1e-10);
  Eigen::MatrixXd ax = Eigen::MatrixXd::Zero(p.blocks[0].size, p.blocks[0].size);
  for (int i = 0; i < p.num_variables(); ++i) {
    for (const sdp::Entry& e : p.constraint_matrices[i + 1]) {
      ax(e.row, e.col) += s.x[i] * e.value;
      if (e.row != e.col) ax(e.col, e.row) += s.x[i] * e.value;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(ax);
  BOOST_TEST(eig.eigenvalues()(0) >= -1e-8 * (1.0 + ax.norm()));
  BOOST_TEST(summary.certificate_residual <= 1e-8 * (1.0 + ax.norm()));
}

BOOST_AUTO_TEST_SUITE_END()
