// Theorem 1 (paper section III) as LMI programs. The derivations are in
// docs/lmi-derivations.md; each builder below cites the section it implements.
#include "rampart/design/theorem_one.h"

#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/io/enum_names.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;

MatrixXd Identity(int n) { return MatrixXd::Identity(n, n); }

/// LMI 1 of the multiplier formulation, docs/lmi-derivations.md, "multiplier",
/// xi = [e; dv; w], dv the free min increments:
///   [ (alpha-1)P - S_ee + extra   *             *            *   ]
///   [ -S_ve                     -S_vv           *            *   ]  <= 0,
///   [ 0                           0       minus_w_block      *   ]
///   [ Pm A_eff - Y C            Pm D_free      Phi          last ]
/// with S = sum_k tau_k Q_k, Q_k = sym(a_k' b_k) the branch constraint of node k; Pm = P and
/// last = -P, or Pm = G and last = P - G - G' when dilated. `extra_ee` is empty or n x n.
BlockLmi MultiplierBlocks(const ObserverProblem& d, double alpha, const AffineExpr& P, const AffineExpr& Pm,
                          const AffineExpr& Y, const AffineExpr& Phi, const AffineExpr& last,
                          const std::vector<Variable>& tau, const AffineExpr& minus_w_block,
                          const AffineExpr& extra_ee) {
  const int n = d.n(), q = d.q();
  const MultiplierStructure& s = d.structure;
  const int F = s.num_free();
  BlockLmi lmi("decrease (LMI 1, multiplier)", {n, F, q, n});
  AffineExpr s_ee(n, n), s_ve(F, n), s_vv(F, F);
  for (int k = 0; k < F; ++k) {
    const MatrixXd Q = s.Quadratic(k);
    s_ee += AffineExpr::ScalarTimes(tau[k], Q.topLeftCorner(n, n));
    s_ve += AffineExpr::ScalarTimes(tau[k], Q.bottomLeftCorner(F, n));
    s_vv += AffineExpr::ScalarTimes(tau[k], Q.bottomRightCorner(F, F));
  }
  AffineExpr ee = (alpha - 1.0) * P - s_ee;
  if (extra_ee.rows() == n) ee += extra_ee;
  lmi.Set(0, 0, ee);
  if (F > 0) {
    lmi.Set(1, 0, -s_ve);
    lmi.Set(1, 1, -s_vv);
    lmi.Set(3, 1, Pm * s.d_free);
  }
  lmi.Set(2, 2, minus_w_block);
  lmi.Set(3, 0, Pm * s.a_eff - Y * d.C);
  lmi.Set(3, 2, Phi);
  lmi.Set(3, 3, last);
  return lmi;
}

/// LMI 1, the decrease condition V[k+1] - (1 - alpha) V[k] - alpha mu0 |w|^2 <= 0 after
/// the S-procedure and a Schur complement. `alpha_mu0` is the (w, w) block
/// -alpha mu0 I_q (a constant for fixed mu0, a variable term when normalised).
///
/// Dilated (Sparsity::dilated, docs/lmi-derivations.md "Structured formulations"): the rows
/// M = P [A - L C, ...] become G [A - L C, ...] with W = G L in place of Y, and the (4, 4)
/// block -P becomes P - G - G'. Since G' P^-1 G >= G + G' - P, it implies the original.
BlockLmi DecreaseLmi(const ObserverProblem& d, Formulation f, double alpha, const Variable& P,
                     const Variable& Y, const Variable& eps, const std::vector<Variable>& tau,
                     const AffineExpr& minus_alpha_mu0_I, const Variable* G = nullptr) {
  const int n = d.n(), q = d.q();
  const MatrixXd I = Identity(n);
  const double gamma2 = d.gamma * d.gamma;
  const Variable& Pm = G ? *G : P;  // the factor of the rows M
  const AffineExpr Phi = Pm * d.Bw - Y * d.Dw;  // Phi = P Bw - Y Dw (G Bw - W Dw)
  const AffineExpr last = G ? AffineExpr(P) - 2.0 * AffineExpr(*G) : -AffineExpr(P);
  switch (f) {
    case Formulation::kPrinted: {
      if (G) throw InputError("observer problem", "sparsity", "the derived or multiplier formulation for local gains (the printed one has no dilated form)");
      // Paper eq. (l_inf_theorem2_1), exactly as printed:
      //   [ (alpha-1)P + eps gamma^2 I      *            *           *  ]
      //   [ P A - Y C                    P - eps I       *           *  ]
      //   [ 0                            Phi'       -alpha mu0 I     *  ]  <= 0
      //   [ P A - Y C                      0           Phi          -P  ]
      BlockLmi lmi("decrease (LMI 1, as printed)", {n, n, q, n});
      lmi.Set(0, 0, (alpha - 1.0) * P + eps * (gamma2 * I));
      lmi.Set(1, 0, P * d.A - Y * d.C);
      lmi.Set(1, 1, P - eps * I);
      lmi.Set(2, 1, Phi.Transpose());
      lmi.Set(2, 2, minus_alpha_mu0_I);
      lmi.Set(3, 0, P * d.A - Y * d.C);
      lmi.Set(3, 2, Phi);
      lmi.Set(3, 3, -P);
      return lmi;
    }
    case Formulation::kDerived: {
      // docs/paper-notes.md section 2 (docs/lmi-derivations.md, "derived"), xi = [e; Delta f; w]:
      //   [ (alpha-1)P + eps gamma^2 I     0          0           *  ]
      //   [ 0                           -eps I        0           *  ]  <= 0
      //   [ 0                              0    -alpha mu0 I      *  ]
      //   [ P A - Y C                      P         Phi         -P  ]
      BlockLmi lmi("decrease (LMI 1, derived)", {n, n, q, n});
      lmi.Set(0, 0, (alpha - 1.0) * P + eps * (gamma2 * I));
      lmi.Set(1, 1, -eps * I);
      lmi.Set(2, 2, minus_alpha_mu0_I);
      lmi.Set(3, 0, Pm * d.A - Y * d.C);
      lmi.Set(3, 1, AffineExpr(Pm));
      lmi.Set(3, 2, Phi);
      lmi.Set(3, 3, last);
      return lmi;
    }
    case Formulation::kMultiplier:
      return MultiplierBlocks(d, alpha, P, Pm, Y, Phi, last, tau, minus_alpha_mu0_I, AffineExpr());
  }
  throw std::logic_error("unknown formulation");
}

/// LMI 2, paper eq. (l_inf_theorem2_2): |z|^2 <= mu1 V + mu2 |w|^2,
///   [ -P   *       *      ]
///   [  0  -mu2 I   *      ]  <= 0.
///   [  Z   0   -mu1 I     ]
/// `p_margin` (n x n) is added to the P block only: the margin m tr(P)/n I there keeps
/// the LMI homogeneous under the scaling (P, mu1) -> (t P, mu1 / t) of docs/paper-notes.md section 2.
BlockLmi OutputLmi(const ObserverProblem& d, const Variable& P, const Variable& mu2,
                   const AffineExpr& minus_mu1_I, const AffineExpr& p_margin) {
  const int n = d.n(), q = d.q(), nz = static_cast<int>(d.Z.rows());
  BlockLmi lmi("output (LMI 2)", {n, q, nz});
  lmi.Set(0, 0, -AffineExpr(P) + p_margin);
  lmi.Set(1, 1, -mu2 * Identity(q));
  lmi.Set(2, 0, AffineExpr::Constant(d.Z));
  lmi.Set(2, 2, minus_mu1_I);
  return lmi;
}

/// The homogeneous strictness margin m tr(P)/n I (>= m lambda_min(P) I); for a structured
/// formulation m tau I with the extra LMI P <= tau I (AddMarginScale), since tr(P) I would
/// couple every diagonal entry of P to every row of the LMI and make the Schur complement of
/// the chordal conversion dense (docs/lmi-derivations.md, "Structured formulations").
AffineExpr Margin(const TheoremOneProgram& t, int size, double m) {
  if (t.margin_scale.id >= 0) return AffineExpr::ScalarTimes(t.margin_scale, m * Identity(size));
  return AffineExpr::TraceTimes(t.P, (m / t.P.rows) * Identity(t.P.rows), Identity(size));
}

/// tau with P <= tau I (tau >= lambda_max(P) >= tr(P)/n), for structured formulations.
void AddMarginScale(TheoremOneProgram* t, const ObserverProblem& d, double m) {
  if (!d.sparsity.active() || !(m > 0.0)) return;
  t->margin_scale = t->program.AddScalar("tau_margin");
  BlockLmi bound("margin scale (P <= tau I)", {d.n()});
  bound.Set(0, 0, AffineExpr(t->P) - t->margin_scale * Identity(d.n()));
  t->margin_lmi = std::move(bound);
}

void AddCommon(TheoremOneProgram* t, const ObserverProblem& d, Formulation f) {
  LmiProgram& prog = t->program;
  const Sparsity& sp = d.sparsity;
  t->P = sp.p_upper.empty() ? prog.AddSymmetric("P", d.n()) : prog.AddSymmetricPattern("P", d.n(), sp.p_upper);
  t->dilated = sp.dilated;
  if (sp.dilated) {
    std::vector<std::pair<int, int>> diagonal;
    for (int i = 0; i < d.n(); ++i) diagonal.emplace_back(i, i);
    t->G = prog.AddSymmetricPattern("G", d.n(), std::move(diagonal));
  }
  const char* gain_name = sp.dilated ? "W" : "Y";
  t->Y = sp.gain_entries.empty() ? prog.AddFull(gain_name, d.n(), d.p())
                                 : prog.AddFullPattern(gain_name, d.n(), d.p(), sp.gain_entries);
  if (f != Formulation::kMultiplier) {
    t->eps = prog.AddScalar("epsilon");
  } else {
    for (int k = 0; k < d.structure.num_free(); ++k)
      t->tau.push_back(prog.AddScalar(fmt::format("tau_{}", k + 1)));
  }
}

void AddSigns(TheoremOneProgram* t, Formulation f) {
  if (f != Formulation::kMultiplier) t->program.AddNonnegative(t->eps);
  for (const Variable& v : t->tau) t->program.AddNonnegative(v);
}

}  // namespace

BlockLmi MultiplierDecreaseLmi(const ObserverProblem& d, double alpha, const AffineExpr& P, const AffineExpr& Y,
                               const std::vector<Variable>& tau, const AffineExpr& minus_w_block,
                               const AffineExpr& extra_ee) {
  // docs/lmi-derivations.md, "multiplier" (MultiplierBlocks, with Pm = P and last = -P).
  return MultiplierBlocks(d, alpha, P, P, Y, P * d.Bw - Y * d.Dw, -P, tau, minus_w_block, extra_ee);
}

constexpr io::EnumName<Formulation> kFormulationNames[] = {
    {Formulation::kPrinted, "printed"}, {Formulation::kDerived, "derived"},
    {Formulation::kMultiplier, "multiplier"}};

std::string ToString(Formulation f) { return io::NameOf(f, kFormulationNames); }

bool FromString(const std::string& name, Formulation* f) { return io::ValueOf(name, kFormulationNames, f); }

Eigen::MatrixXd MultiplierStructure::Quadratic(int k) const {
  const Eigen::VectorXd a = branch_a.row(k).transpose(), b = branch_b.row(k).transpose();
  return 0.5 * (a * b.transpose() + b * a.transpose());
}

void ObserverProblem::Validate(Formulation f) const {
  const std::string src = "observer problem";
  const int n_ = n();
  auto need = [&](bool ok, const std::string& field, const std::string& what) {
    if (!ok) throw InputError(src, field, what);
  };
  need(n_ > 0 && p() > 0, "C", "a nonempty p x n matrix");
  need(A.rows() == n_ && A.cols() == n_, "A", fmt::format("{} x {}", n_, n_));
  need(Bw.rows() == n_ && Bw.cols() > 0, "Bw", fmt::format("{} x q", n_));
  need(Dw.rows() == p() && Dw.cols() == q(), "Dw", fmt::format("{} x {}", p(), q()));
  need(Z.cols() == n_ && Z.rows() > 0, "Z", fmt::format("nz x {}", n_));
  need(std::isfinite(gamma) && gamma >= 0.0, "gamma", "a finite number >= 0");
  if (f == Formulation::kMultiplier) {
    const int F = structure.num_free();
    need(structure.a_eff.rows() == n_ && structure.a_eff.cols() == n_, "structure.a_eff",
         fmt::format("{} x {}", n_, n_));
    need(structure.d_free.rows() == n_, "structure.d_free", fmt::format("{} rows", n_));
    need(structure.branch_a.rows() == F && structure.branch_a.cols() == n_ + F &&
             structure.branch_b.rows() == F && structure.branch_b.cols() == n_ + F,
         "structure.branch_a/branch_b", fmt::format("{} x {}", F, n_ + F));
  }
}

namespace {

/// What both builders open with: the checked data, the common variables (AddCommon), then
/// the builder's own scalar (`first`: mu0' or mu1) and mu2, in that order (it fixes the
/// SDP's variable order).
TheoremOneProgram StartTheoremOne(const ObserverProblem& d, Formulation f, double alpha, bool normalised,
                                  double mu0) {
  d.Validate(f);
  TheoremOneProgram t;
  t.formulation = f;
  t.normalised = normalised;
  t.alpha = alpha;
  t.mu0 = mu0;
  AddCommon(&t, d, f);
  Variable& first = normalised ? t.mu0_var : t.mu1;
  first = t.program.AddScalar(normalised ? "mu0'" : "mu1");
  t.mu2 = t.program.AddScalar("mu2");
  return t;
}

/// What both builders close with: the decrease and output LMIs, the margin scale's LMI and
/// the signs.
void AddTheoremOneLmis(TheoremOneProgram* t, Formulation f, BlockLmi decrease, BlockLmi output) {
  t->program.AddLmi(std::move(decrease));
  t->program.AddLmi(std::move(output));
  if (t->margin_lmi) t->program.AddLmi(std::move(*t->margin_lmi));
  AddSigns(t, f);
}

}  // namespace

TheoremOneProgram BuildNormalised(const ObserverProblem& d, Formulation f, double alpha,
                                  double solve_margin_factor) {
  TheoremOneProgram t = StartTheoremOne(d, f, alpha, true, 0.0);
  BlockLmi decrease = DecreaseLmi(d, f, alpha, t.P, t.Y, t.eps, t.tau, -alpha * t.mu0_var * Identity(d.q()),
                                  t.dilated ? &t.G : nullptr);
  AddMarginScale(&t, d, solve_margin_factor);
  decrease.AddToWhole(Margin(t, decrease.size(), solve_margin_factor));
  // LMI 2 at mu1 = 1 in its Schur form (docs/lmi-derivations.md, "Scale"): with the
  // constant -I block, [-P 0 Z'; 0 -mu2 I 0; Z 0 -I] <= 0 holds iff Z'Z - P <= 0 and
  // mu2 >= 0, so the solver gets an n x n block and mu2 a sign constraint.
  BlockLmi output("output (LMI 2, Schur form at mu1 = 1)", {d.n()});
  output.Set(0, 0, AffineExpr::Constant(d.Z.transpose() * d.Z) - AffineExpr(t.P) +
                       Margin(t, d.n(), solve_margin_factor));
  AddTheoremOneLmis(&t, f, std::move(decrease), std::move(output));
  t.program.AddNonnegative(t.mu2);
  t.program.AddObjective(t.mu0_var, 1.0);  // mu^2 = mu0' + mu2
  t.program.AddObjective(t.mu2, 1.0);
  return t;
}

TheoremOneProgram BuildFixedMu0(const ObserverProblem& d, Formulation f, double alpha, double mu0,
                                double solve_margin_factor) {
  TheoremOneProgram t = StartTheoremOne(d, f, alpha, false, mu0);
  BlockLmi decrease =
      DecreaseLmi(d, f, alpha, t.P, t.Y, t.eps, t.tau, AffineExpr::Identity(d.q(), -alpha * mu0),
                  t.dilated ? &t.G : nullptr);
  AddMarginScale(&t, d, solve_margin_factor);
  const int nz = static_cast<int>(d.Z.rows());
  BlockLmi output = OutputLmi(d, t.P, t.mu2, -(t.mu1 * Identity(nz)), Margin(t, d.n(), solve_margin_factor));
  if (solve_margin_factor > 0.0) decrease.AddToWhole(Margin(t, decrease.size(), solve_margin_factor));
  AddTheoremOneLmis(&t, f, std::move(decrease), std::move(output));
  t.program.AddObjective(t.mu1, mu0);  // mu0 mu1 + mu2
  t.program.AddObjective(t.mu2, 1.0);
  return t;
}

}  // namespace rampart::design
