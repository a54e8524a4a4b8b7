// The unscented Kalman filter baseline of the seed paper, section IV.B
// (docs/verification.md, "The UKF baseline").
//
// Additive-noise UKF with Merwe scaled sigma points (Wan and van der Merwe 2000):
//   lambda = alpha^2 (n + kappa) - n,  c = sqrt(n + lambda),
//   X_0 = x,  X_i = x + c S_i,  X_(n+i) = x - c S_i,  S S' = P (Cholesky),
//   Wm_0 = lambda / (n + lambda),  Wc_0 = Wm_0 + 1 - alpha^2 + beta,
//   Wm_i = Wc_i = 1 / (2 (n + lambda)),  i = 1 .. 2n.
// With the paper's alpha = 0.01, kappa = -4 and n = 30, n + lambda = 0.0026 and
// Wm_0 = -1.15e4: the covariance is a difference of large terms and can lose
// definiteness. The filter never aborts on that: it symmetrises, adds a growing
// multiple of the identity (jitter) until the Cholesky factorisation succeeds,
// falls back to clipping eigenvalues, and counts every such event in its Summary.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace rampart::verify {

/// UKF for x[k+1] = F(x[k]) + q[k], y[k] = C x[k] + r[k], q ~ N(0, Q), r ~ N(0, R).
class UnscentedKalmanFilter {
 public:
  struct Options {
    double alpha = 0.01;  ///< sigma-point spread (the paper's 0.01)
    double beta = 2.0;    ///< prior knowledge of the distribution, 2 for a Gaussian (the paper's)
    double kappa = -4.0;  ///< secondary scaling (the paper's -4)
    /// Q = process_noise_variance I (n x n) unless process_noise is non-empty.
    double process_noise_variance = 1e-3;
    /// R = measurement_noise_variance I (p x p) unless measurement_noise is non-empty.
    double measurement_noise_variance = 1e-3;
    /// P0 = initial_covariance_variance I (n x n).
    double initial_covariance_variance = 1e-4;
    Eigen::MatrixXd process_noise;      ///< optional full Q, n x n, symmetric PSD
    Eigen::MatrixXd measurement_noise;  ///< optional full R, p x p, symmetric PD
    /// Box the estimate is kept in (densities in [0, rho_m]); empty means no clamp.
    Eigen::VectorXd state_lower, state_upper;
    /// Also project the sigma points onto the box before propagating them through F.
    bool clamp_sigma_points = false;
    /// First jitter is initial_jitter_relative * max(mean |diag P|, 1e-300); each
    /// retry multiplies it by jitter_growth; after max_jitter_attempts retries the
    /// eigenvalues are clipped from below at the eigenvalue floor.
    double initial_jitter_relative = 1e-12;
    double jitter_growth = 10.0;
    int max_jitter_attempts = 8;
    /// Eigenvalue floor of the last-resort repair, relative to max(mean |diag P|, 1e-300).
    double eigenvalue_floor_relative = 1e-9;

    /// False (and a message) when a value is impossible for n states and p outputs.
    bool IsValid(int num_states, int num_outputs, std::string* error) const;
  };

  struct Summary {
    int64_t corrections = 0;            ///< Correct() calls
    int64_t predictions = 0;            ///< Predict() calls
    int64_t cholesky_failures = 0;      ///< factorisations that failed at first try
    int64_t jitter_retries = 0;         ///< factorisations retried with jitter
    int64_t eigenvalue_repairs = 0;     ///< covariances repaired by eigenvalue clipping
    double max_jitter = 0.0;            ///< largest jitter added [state units^2]
    int64_t clamped_components = 0;     ///< estimate components moved into the box
    int64_t non_finite_resets = 0;      ///< covariances reset to P0 after NaN/Inf
    double seconds = 0.0;               ///< wall time in Correct() and Predict()
    std::string BriefReport() const;
    std::string FullReport() const;
  };

  /// x_next = F(x), both of size n; called 2n + 1 times per Predict().
  using ProcessFunction = std::function<void(const Eigen::Ref<const Eigen::VectorXd>& x,
                                             Eigen::Ref<Eigen::VectorXd> x_next)>;

  /// C is p x n (the linear measurement of the paper). Throws std::invalid_argument
  /// when the options are not valid for these dimensions.
  UnscentedKalmanFilter(const Eigen::Ref<const Eigen::MatrixXd>& C, Options options);

  /// Sets x = x0 (size n, clamped into the box) and P = P0.
  void Initialize(const Eigen::Ref<const Eigen::VectorXd>& x0);
  /// Sets x = x0 and P = P0 (n x n) explicitly.
  void Initialize(const Eigen::Ref<const Eigen::VectorXd>& x0,
                  const Eigen::Ref<const Eigen::MatrixXd>& P0);

  /// Measurement update with y (size p): x[k|k], P[k|k] from x[k|k-1], P[k|k-1].
  void Correct(const Eigen::Ref<const Eigen::VectorXd>& y);
  /// Time update through F: x[k+1|k], P[k+1|k]. No allocation besides F's own.
  void Predict(const ProcessFunction& process);

  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  const Summary& summary() const { return summary_; }
  int num_states() const { return n_; }
  int num_outputs() const { return p_; }
  /// The weights (size 2n + 1) and the spread c = sqrt(n + lambda).
  const Eigen::VectorXd& mean_weights() const { return wm_; }
  const Eigen::VectorXd& covariance_weights() const { return wc_; }
  double spread() const { return spread_; }

 private:
  /// Lower Cholesky factor of P_ into chol_, repairing P_ in place when needed.
  void FactorCovariance();
  /// Symmetrises M, then factors it into llt, adding jitter or clipping eigenvalues
  /// (and writing the repaired matrix back into M) when the factorisation fails.
  /// `repair` is a workspace of M's size; `fallback` replaces a non-finite M.
  void GuardedFactor(Eigen::MatrixXd& M, Eigen::LLT<Eigen::MatrixXd>& llt, Eigen::MatrixXd& repair,
                     const Eigen::MatrixXd& fallback);
  void MakeSigmaPoints();
  void Clamp(Eigen::Ref<Eigen::VectorXd> x);

  int n_ = 0, p_ = 0;
  Options options_;
  Eigen::MatrixXd C_, Q_, R_, P0_;
  Eigen::VectorXd wm_, wc_;
  double spread_ = 0.0;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  // Workspaces, allocated once.
  Eigen::MatrixXd chol_, sigma_, propagated_, deviations_, weighted_, ysigma_, ydev_;
  Eigen::MatrixXd pyy_, pxy_, gain_transposed_, repair_, repair_y_;
  Eigen::VectorXd ymean_, innovation_, column_;
  Eigen::LLT<Eigen::MatrixXd> llt_, llt_y_;
  Summary summary_;
};

}  // namespace rampart::verify
