// Gain files: JSON and MATLAB v5 (include/rampart/design/gain_file.h,
// docs/file-formats.md "gain file"). The certificate recheck evaluates the very LMIs
// the design solved (theorem_one.h, fixed alpha and mu0, no margin) at the stored numbers.
#include "rampart/design/gain_file.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "certificate_detail.h"
#include "design_detail.h"
#include "problem_copy.h"
#include "rampart/design/problem_data.h"
#include "rampart/design/switched.h"
#include "rampart/design/theorem_one.h"
#include "rampart/model/output.h"
#include "sparse_check.h"

namespace rampart::design {
namespace {

constexpr double kMinimumMarginFactor = 1e-9;

using detail::MaxEigenvalue;
using detail::RefuseCertificate;

// The stored mu1, mu2 and multipliers (or epsilon) of a gain file into x, the variables of
// its Theorem 1 program at fixed mu0 (P and Y are set by the caller).
void SetStoredScalars(const CompiledLmiProgram& c, const TheoremOneProgram& t, const GainFile& g, Formulation f,
                      Eigen::VectorXd* x_out) {
  Eigen::VectorXd& x = *x_out;
  c.SetValue(t.mu1, Eigen::MatrixXd::Constant(1, 1, g.mu1), x);
  c.SetValue(t.mu2, Eigen::MatrixXd::Constant(1, 1, g.mu2), x);
  if (f == Formulation::kMultiplier) {
    for (size_t k = 0; k < t.tau.size(); ++k)
      c.SetValue(t.tau[k], Eigen::MatrixXd::Constant(1, 1, g.multipliers(k)), x);
  } else {
    c.SetValue(t.eps, Eigen::MatrixXd::Constant(1, 1, g.epsilon), x);
  }
}

/// The same LMIs as the dense recheck, evaluated as sparse matrices: the program is
/// compiled with the nonzero patterns of the stored P and of Y = P L (the LMI at these
/// numbers is then exactly the dense one), and each rule "B <= -t I" is decided by a
/// CHOLMOD factorization of -B - t I (docs/lmi-derivations.md, "Structured formulations").
Certificate RecheckSparse(const GainFile& g, Formulation f, ObserverProblem d, Certificate cert) {
  cert.method = "sparse Cholesky (CHOLMOD)";
  const int n = static_cast<int>(g.P.rows());
  const Eigen::MatrixXd P = 0.5 * (g.P + g.P.transpose());
  const Eigen::SparseMatrix<double> Ps = P.sparseView(0.0, 0.0);
  const Eigen::SparseMatrix<double> Ls = g.L.sparseView(0.0, 0.0);
  const Eigen::SparseMatrix<double> Ys = Ps * Ls;  // Y := P L from the stored L and P
  d.sparsity = Sparsity();
  for (int j = 0; j < n; ++j) {
    d.sparsity.p_upper.emplace_back(j, j);
    for (Eigen::SparseMatrix<double>::InnerIterator it(Ps, j); it; ++it)
      if (it.row() < j) d.sparsity.p_upper.emplace_back(static_cast<int>(it.row()), j);
  }
  for (int k = 0; k < Ys.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(Ys, k); it; ++it)
      d.sparsity.gain_entries.emplace_back(static_cast<int>(it.row()), k);
  if (d.sparsity.gain_entries.empty()) d.sparsity.gain_entries.emplace_back(0, 0);
  const TheoremOneProgram t = BuildFixedMu0(d, f, g.alpha, g.mu0, 0.0);
  const CompiledLmiProgram c = t.program.Compile();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(c.problem.num_variables());
  c.SetValue(t.P, P, x);
  c.SetValue(t.Y, Eigen::MatrixXd(Ys), x);
  SetStoredScalars(c, t, g, f, &x);
  // lambda_min(P) <= p.upper: the required margin uses the upper end (no less strict).
  const EigenvalueBracket p = BracketMinEigenvalue(Ps, 0.0, 40);
  cert.p_min_eigenvalue = p.upper;
  cert.required_margin = cert.margin_factor * p.upper;
  cert.holds = p.lower_is_proved;
  // lambda_max(B) = -lambda_min(-B) <= -lower once -B - lower I is proved positive definite.
  auto block = [&](const std::string& name, const Eigen::SparseMatrix<double>& b) {
    const Eigen::SparseMatrix<double> minus = -b;
    const EigenvalueBracket e = BracketMinEigenvalue(minus, cert.required_margin, 40);
    cert.blocks.push_back({name, e.lower_is_proved ? -e.lower : INFINITY});
    if (!e.lower_is_proved) cert.holds = false;
  };
  block(c.block_names[t.decrease_block], c.LmiValueSparse(t.decrease_block, x));
  const Eigen::SparseMatrix<double> Zs = g.Z.sparseView(0.0, 0.0);
  const Eigen::SparseMatrix<double> zz = Eigen::SparseMatrix<double>(Zs.transpose()) * Zs;
  block("output (LMI 2, Schur form Z'Z/mu1 - P)", zz / g.mu1 - Ps);
  return cert;
}

}  // namespace

std::string StoredGainProblem(const GainFile& g) {
  const int n = static_cast<int>(g.P.rows());
  if (n == 0 || g.P.cols() != n || g.L.rows() != n || g.L.cols() != g.C.rows() || g.C.cols() != n)
    return "inconsistent sizes of P, L, C";
  if (!g.P.allFinite() || !g.L.allFinite()) return "non-finite P or L";
  if ((g.P - g.P.transpose()).cwiseAbs().maxCoeff() > 1e-12 * g.P.cwiseAbs().maxCoeff()) return "P is not symmetric";
  if (!(g.certificate.margin_factor >= kMinimumMarginFactor))
    return fmt::format("margin_factor below the minimum {}", kMinimumMarginFactor);
  return "";
}

void StoreProblemData(const ObserverProblem& d, bool with_structure, GainFile* g) {
  g->A = d.A;
  detail::CopyOutputAndDisturbanceMatrices(d, g);
  if (with_structure) detail::StoreStructure(d.structure, g);
}

Certificate RecheckCertificate(const GainFile& g, RecheckMethod method) {
  if (g.formulation == "switched") return RecheckSwitchedCertificate(g);
  Certificate cert;
  cert.margin_factor = g.certificate.margin_factor;
  auto fail = [&](const std::string& why) { return RefuseCertificate(why, &cert); };
  Formulation f;
  if (!FromString(g.formulation, &f)) return fail("unknown formulation '" + g.formulation + "'");
  const int n = static_cast<int>(g.P.rows());
  if (const std::string why = StoredGainProblem(g); !why.empty()) return fail(why);
  if (!(g.alpha > 0.0 && g.alpha < 1.0)) return fail("alpha outside (0, 1)");
  if (!(g.mu0 >= 0.0 && g.mu1 > 0.0 && g.mu2 >= 0.0 && g.epsilon >= 0.0 && g.gamma >= 0.0))
    return fail("a negative constant among mu0, mu1, mu2, epsilon, gamma");
  if (std::abs(g.mu - std::sqrt(g.mu0 * g.mu1 + g.mu2)) > 1e-9 * std::max(1.0, g.mu))
    return fail("mu differs from sqrt(mu0 mu1 + mu2)");
  ObserverProblem d;
  d.A = g.A;
  detail::CopyOutputAndDisturbanceMatrices(g, &d);
  d.gamma = g.gamma;
  if (f == Formulation::kMultiplier) {
    d.structure = detail::StoredStructureOf(g);
    if (g.multipliers.size() != g.d_free.cols()) return fail("one multiplier per free min node expected");
    if (g.multipliers.size() > 0 && g.multipliers.minCoeff() < 0.0) return fail("a negative multiplier");
  }
  try {
    d.Validate(f);
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  const int lmi_order = 2 * n + static_cast<int>(g.Bw.cols()) +
                        (f == Formulation::kMultiplier ? static_cast<int>(g.d_free.cols()) : n);
  if (method == RecheckMethod::kSparseCholesky ||
      (method == RecheckMethod::kAuto && lmi_order > kDenseRecheckMaxOrder))
    return RecheckSparse(g, f, std::move(d), cert);
  cert.method = "dense eigenvalues";
  const TheoremOneProgram t = BuildFixedMu0(d, f, g.alpha, g.mu0, 0.0);
  const CompiledLmiProgram c = t.program.Compile();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(c.problem.num_variables());
  const Eigen::MatrixXd P = 0.5 * (g.P + g.P.transpose());
  const Eigen::MatrixXd Y = P * g.L;  // Y := P L from the stored L and P
  c.SetValue(t.P, P, x);
  c.SetValue(t.Y, Y, x);
  SetStoredScalars(c, t, g, f, &x);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P, Eigen::EigenvaluesOnly);
  cert.p_min_eigenvalue = es.eigenvalues().minCoeff();
  cert.required_margin = cert.margin_factor * cert.p_min_eigenvalue;
  cert.holds = cert.p_min_eigenvalue > 0.0;
  const double decrease = MaxEigenvalue(c.LmiValue(t.decrease_block, x));
  cert.blocks.push_back({c.block_names[t.decrease_block], decrease});
  // LMI 2 (paper eq. l_inf_theorem2_2) is equivalent, for mu1 > 0 and mu2 >= 0, to its
  // Schur complement Z'Z / mu1 - P <= 0; checked in that form, which is homogeneous
  // under (P, mu1) -> (t P, mu1 / t) like the margin rule (docs/lmi-derivations.md).
  const double output = MaxEigenvalue(g.Z.transpose() * g.Z / g.mu1 - P);
  cert.blocks.push_back({"output (LMI 2, Schur form Z'Z/mu1 - P)", output});
  for (const Certificate::Block& b : cert.blocks)
    if (!(b.max_eigenvalue <= -cert.required_margin)) cert.holds = false;
  return cert;
}

void WriteGainFile(const GainFile& gains, const std::string& path) {
  const Certificate cert = RecheckCertificate(gains);
  if (!cert.holds) {
    std::string why;
    for (const Certificate::Block& b : cert.blocks) why += fmt::format(" {}: {:.3e};", b.name, b.max_eigenvalue);
    throw std::runtime_error(fmt::format(
        "refusing to write {}: the certificate recheck fails (required lambda_max <= {:.3e}):{}", path,
        -cert.required_margin, why));
  }
  GainFile copy = gains;
  copy.certificate = cert;
  model::WriteFileAtomically(path, model::EncodeGainJson(copy));
}

void WriteGainMat(const GainFile& gains, const std::string& path) {
  const Certificate cert = RecheckCertificate(gains);
  if (!cert.holds) throw std::runtime_error("refusing to write " + path + ": the certificate recheck fails");
  GainFile copy = gains;
  copy.certificate = cert;
  model::WriteFileAtomically(path, model::EncodeGainMat(copy));
}

}  // namespace rampart::design
