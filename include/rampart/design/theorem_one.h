// Theorem 1 of the seed paper and its corrections, as LMI programs
// (docs/lmi-derivations.md has every derivation; docs/paper-notes.md sections 2 and 3).
//
// Error dynamics (paper eq. est_error_dynamics):
//   e[k+1] = (A - L C) e[k] + Delta f[k] + (Bw - L Dw) w[k],   z = Z e,
// Lyapunov function V = e' P e, Y = P L, Phi = P Bw - Y Dw. Every formulation
// certifies V[k+1] <= (1 - alpha) V[k] + alpha mu0 |w[k]|^2 and |z|^2 <= mu1 V + mu2 |w|^2,
// hence |z[k]|^2 <= mu1 (1 - alpha)^k V[0] + (mu0 mu1 + mu2) |w|_inf^2.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "rampart/design/lmi.h"

namespace rampart::design {

enum class Formulation {
  kPrinted,     ///< paper eq. l_inf_theorem2_1 exactly as printed (row 2: [P A - Y C, P - eps I, ...])
  kDerived,     ///< the S-procedure derivation of docs/paper-notes.md section 2 (Lipschitz, one eps)
  kMultiplier,  ///< one S-procedure multiplier per 2-branch min of the model (exact branch geometry)
};
std::string ToString(Formulation f);
/// Parses "printed", "derived", "multiplier"; returns false when unknown.
bool FromString(const std::string& name, Formulation* f);

/// The branch geometry of the model on a region, for the multiplier formulation.
/// xi = [e; dv] with dv (size F) the increments v(x) - v(xhat) of the free 2-branch
/// min nodes (every k-branch min split into a chain of 2-branch mins, nodes with one
/// allowed branch substituted). Then, exactly for every pair of states in the region,
///   e[k+1] = (a_eff - L C) e + d_free dv + (Bw - L Dw) w,
/// and each free node k satisfies (dv_k - da_k)(dv_k - db_k) <= 0, i.e.
///   (branch_a.row(k) xi) (branch_b.row(k) xi) <= 0.
struct MultiplierStructure {
  Eigen::MatrixXd a_eff;     ///< n x n
  Eigen::MatrixXd d_free;    ///< n x F
  Eigen::MatrixXd branch_a;  ///< F x (n + F): dv_k - da_k as a row over xi
  Eigen::MatrixXd branch_b;  ///< F x (n + F): dv_k - db_k
  std::vector<std::string> names;  ///< F names, "q_3: min(v_f rho_3, ...)"
  int num_free() const { return static_cast<int>(d_free.cols()); }
  /// Q_k = (a_k' b_k + b_k' a_k) / 2, (n + F) x (n + F).
  Eigen::MatrixXd Quadratic(int k) const;
};

/// A structured formulation (docs/lmi-derivations.md, "Structured formulations"): which
/// entries of P and of the gain variable are free; every other entry is zero. The LMIs and
/// the certificate are those of the dense formulation, restricted to these entries.
struct Sparsity {
  /// Free entries (i <= j, 0-based) of P; empty: P is dense.
  std::vector<std::pair<int, int>> p_upper;
  /// Free entries (state, sensor) of the n x p gain variable; empty: dense.
  std::vector<std::pair<int, int>> gain_entries;
  /// Dilated LMI 1 (de Oliveira, Bernussou, Geromel 1999): M = G [A - L C, ..] with a
  /// diagonal G and W = G L, and the (4, 4) block P - G - G' in place of -P. It implies
  /// the original LMI 1 at the same P and L, and L = G^-1 W has the pattern of W. Without
  /// dilation the gain variable is Y = P L (L = P^-1 Y is dense in general).
  bool dilated = false;
  bool active() const { return !p_upper.empty() || !gain_entries.empty() || dilated; }
};

/// The data of Theorem 1 (dimensions: n states, p sensors, q disturbances, nz outputs).
struct ObserverProblem {
  Eigen::MatrixXd A;   ///< n x n (Lipschitz formulations; the multiplier one uses structure.a_eff)
  Eigen::MatrixXd C;   ///< p x n
  Eigen::MatrixXd Bw;  ///< n x q
  Eigen::MatrixXd Dw;  ///< p x q
  Eigen::MatrixXd Z;   ///< nz x n
  double gamma = 0.0;  ///< Lipschitz constant of f - (A - I) x on the region
  MultiplierStructure structure;  ///< multiplier formulation only
  Sparsity sparsity;              ///< structured formulations; empty: dense

  int n() const { return static_cast<int>(C.cols()); }
  int p() const { return static_cast<int>(C.rows()); }
  int q() const { return static_cast<int>(Bw.cols()); }
  /// Throws rampart::InputError (source "observer problem") on inconsistent sizes.
  void Validate(Formulation f) const;
};

/// LMI 1 of the multiplier formulation (docs/lmi-derivations.md, "multiplier"): the
/// decrease V[k+1] <= (1 - alpha) V[k] + (w-block terms) after the S-procedure, with
/// `minus_w_block` the (w, w) block (-alpha mu0 I_q, or -beta I_q for the switched form)
/// and `extra_ee` (empty, or n x n) added to the (e, e) block (-gamma I for a growth slack).
/// `alpha` may be <= 0 (growth allowed: the switched formulation, docs/lmi-derivations.md).
/// `P` and `Y` are variables, or constants (the rates of further classes for a given gain).
BlockLmi MultiplierDecreaseLmi(const ObserverProblem& d, double alpha, const AffineExpr& P, const AffineExpr& Y,
                               const std::vector<Variable>& tau, const AffineExpr& minus_w_block,
                               const AffineExpr& extra_ee);

/// The variables of a compiled Theorem 1 program.
struct TheoremOneProgram {
  LmiProgram program;
  Formulation formulation = Formulation::kDerived;
  bool normalised = false;
  double alpha = 0.0;
  double mu0 = 0.0;     ///< fixed mu0 (not normalised)
  Variable P, Y, eps, mu0_var, mu1, mu2;
  /// Dilated (sparsity.dilated): the diagonal G; Y is then W = G L.
  Variable G;
  bool dilated = false;
  /// Structured formulations: the margin is m tau I with P <= tau I (SDP block 2) instead
  /// of m tr(P)/n I; id -1 otherwise.
  Variable margin_scale;
  std::optional<BlockLmi> margin_lmi;  ///< pending until the program's LMIs are added
  std::vector<Variable> tau;
  int decrease_block = 0;  ///< SDP block index of LMI 1
  int output_block = 1;    ///< SDP block index of LMI 2
};

/// The normalised problem (docs/paper-notes.md section 2, "Scale"): mu1 = 1, so P' = mu1 P,
///   min mu0' + mu2  s.t.  LMI1(P', Y', eps', mu0') + m tr(P')/n I <= 0,
///                         LMI2(P', mu2, mu1 = 1) + diag(m tr(P')/n I, 0, 0) <= 0,  eps', tau' >= 0,
/// with m = solve_margin_factor (tr(P)/n >= lambda_min(P), so the margin is at least
/// m lambda_min(P), homogeneous, and survives the rescaling to the user's mu1).
TheoremOneProgram BuildNormalised(const ObserverProblem& d, Formulation f, double alpha,
                                  double solve_margin_factor);

/// The paper's convex subproblem for fixed alpha and mu0: min mu0 mu1 + mu2 over
/// P, Y, eps, mu1, mu2 (and tau), same margins. With solve_margin_factor = 0 this is
/// also the program the certificate recheck evaluates at stored numbers.
TheoremOneProgram BuildFixedMu0(const ObserverProblem& d, Formulation f, double alpha, double mu0,
                                double solve_margin_factor);

}  // namespace rampart::design
