// Projection onto a box in the metric of a positive definite matrix P
// (docs/verification.md, "The projected observer").
//
//   Pi(xi) = argmin_{lower <= v <= upper} (v - xi)' P (v - xi).
//
// It is the projection onto a closed convex set in the inner product <a, b>_P = a' P b,
// hence non-expansive towards every point of the box:
//   |y - Pi(xi)|_P <= |y - xi|_P   for every y with lower <= y <= upper,
// which is what lets a certificate on V(e) = e' P e carry over to an observer whose
// estimate is projected (the clamp, the Euclidean projection, does not have this
// property in the P-norm unless P is diagonal).
#pragma once

#include <Eigen/Core>

namespace rampart::verify {

class PNormBoxProjector {
 public:
  /// `P` n x n symmetric positive definite; `lower <= upper`, size n. Throws
  /// std::invalid_argument on wrong sizes, an empty box or a P without a Cholesky factor.
  PNormBoxProjector(const Eigen::Ref<const Eigen::MatrixXd>& P, const Eigen::Ref<const Eigen::VectorXd>& lower,
                    const Eigen::Ref<const Eigen::VectorXd>& upper);

  /// Replaces `v` (size n) by Pi(v). Returns false, leaving `v` untouched, when v is
  /// already in the box. Primal active-set method started from the clamp: each
  /// iteration solves the problem on the free coordinates exactly (Cholesky of the
  /// free block of P) and either stops at a blocking bound or releases the bound with
  /// the most negative multiplier; it ends when the KKT conditions hold (multipliers
  /// >= -1e-13 |P| |v - xi|). No allocation (workspaces are members, so one projector
  /// per thread).
  bool Project(Eigen::Ref<Eigen::VectorXd> v);

  /// Active-set iterations of the last Project call (0 when v was in the box).
  int last_iterations() const { return last_iterations_; }
  int size() const { return static_cast<int>(lower_.size()); }

 private:
  Eigen::MatrixXd P_;
  Eigen::VectorXd lower_, upper_;
  double p_scale_ = 0.0;  // max |P_ij|
  // Workspaces.
  Eigen::MatrixXd block_;
  Eigen::VectorXd xi_, target_, rhs_, gradient_;
  Eigen::VectorXi free_, status_;  // status: 0 free, -1 at lower, +1 at upper
  int last_iterations_ = 0;
};

}  // namespace rampart::verify
