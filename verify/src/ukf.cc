// Merwe scaled-sigma-point UKF (docs/verification.md, "The UKF baseline"; seed
// paper section IV.B; Wan and van der Merwe 2000, additive-noise form).
#include "rampart/verify/ukf.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

namespace rampart::verify {

bool UnscentedKalmanFilter::Options::IsValid(int n, int p, std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error != nullptr) *error = message;
    return false;
  };
  if (n < 1) return fail(fmt::format("num_states must be >= 1, got {}", n));
  if (p < 1) return fail(fmt::format("num_outputs must be >= 1, got {}", p));
  if (!(alpha > 0.0) || !std::isfinite(alpha))
    return fail(fmt::format("alpha must be > 0, got {}", alpha));
  if (!std::isfinite(beta)) return fail("beta must be finite");
  if (!(n + kappa > 0.0) || !std::isfinite(kappa))
    return fail(fmt::format("n + kappa must be > 0 (n = {}), got kappa = {}", n, kappa));
  if (process_noise.size() == 0 && !(process_noise_variance >= 0.0 && std::isfinite(process_noise_variance)))
    return fail(fmt::format("process_noise_variance must be >= 0, got {}", process_noise_variance));
  if (measurement_noise.size() == 0 &&
      !(measurement_noise_variance > 0.0 && std::isfinite(measurement_noise_variance)))
    return fail(fmt::format("measurement_noise_variance must be > 0, got {}", measurement_noise_variance));
  if (!(initial_covariance_variance > 0.0) || !std::isfinite(initial_covariance_variance))
    return fail(fmt::format("initial_covariance_variance must be > 0, got {}", initial_covariance_variance));
  if (process_noise.size() != 0 && (process_noise.rows() != n || process_noise.cols() != n))
    return fail(fmt::format("process_noise must be {} x {}, got {} x {}", n, n, process_noise.rows(),
                            process_noise.cols()));
  if (measurement_noise.size() != 0 && (measurement_noise.rows() != p || measurement_noise.cols() != p))
    return fail(fmt::format("measurement_noise must be {} x {}, got {} x {}", p, p,
                            measurement_noise.rows(), measurement_noise.cols()));
  if (state_lower.size() != state_upper.size())
    return fail("state_lower and state_upper must have the same size");
  if (state_lower.size() != 0) {
    if (state_lower.size() != n) return fail(fmt::format("state bounds must have size {}", n));
    if ((state_lower.array() > state_upper.array()).any()) return fail("state_lower > state_upper");
  }
  if (!(initial_jitter_relative > 0.0)) return fail("initial_jitter_relative must be > 0");
  if (!(jitter_growth > 1.0)) return fail("jitter_growth must be > 1");
  if (max_jitter_attempts < 0) return fail("max_jitter_attempts must be >= 0");
  if (!(eigenvalue_floor_relative > 0.0)) return fail("eigenvalue_floor_relative must be > 0");
  return true;
}

std::string UnscentedKalmanFilter::Summary::BriefReport() const {
  return fmt::format(
      "UKF: {} corrections, {} predictions, {} Cholesky failures ({} jitter retries, {} eigenvalue "
      "repairs, max jitter {:.3e}), {} clamped components, {:.3f} s",
      corrections, predictions, cholesky_failures, jitter_retries, eigenvalue_repairs, max_jitter,
      clamped_components, seconds);
}

std::string UnscentedKalmanFilter::Summary::FullReport() const {
  return fmt::format(
      "Unscented Kalman filter summary\n"
      "  corrections            {}\n"
      "  predictions            {}\n"
      "  Cholesky failures      {}\n"
      "  jitter retries         {}\n"
      "  eigenvalue repairs     {}\n"
      "  max jitter             {:.6e}\n"
      "  non-finite resets      {}\n"
      "  clamped components     {}\n"
      "  time                   {:.6f} s\n",
      corrections, predictions, cholesky_failures, jitter_retries, eigenvalue_repairs, max_jitter,
      non_finite_resets, clamped_components, seconds);
}

UnscentedKalmanFilter::UnscentedKalmanFilter(const Eigen::Ref<const Eigen::MatrixXd>& C,
                                             Options options)
    : n_(static_cast<int>(C.cols())),
      p_(static_cast<int>(C.rows())),
      options_(std::move(options)),
      C_(C),
      // Sized in place: LLT(Index) leaves m_info uninitialised, which assigning a
      // preallocated temporary would read (UBSan).
      llt_(n_),
      llt_y_(p_) {
  std::string error;
  if (!options_.IsValid(n_, p_, &error)) throw std::invalid_argument("UKF options: " + error);
  Q_ = options_.process_noise.size() != 0
           ? options_.process_noise
           : Eigen::MatrixXd(options_.process_noise_variance * Eigen::MatrixXd::Identity(n_, n_));
  R_ = options_.measurement_noise.size() != 0
           ? options_.measurement_noise
           : Eigen::MatrixXd(options_.measurement_noise_variance * Eigen::MatrixXd::Identity(p_, p_));
  P0_ = options_.initial_covariance_variance * Eigen::MatrixXd::Identity(n_, n_);
  // n + lambda = alpha^2 (n + kappa), computed directly: lambda itself is -n + O(alpha^2).
  const double n_plus_lambda = options_.alpha * options_.alpha * (n_ + options_.kappa);
  const int num_sigma = 2 * n_ + 1;
  wm_.setConstant(num_sigma, 0.5 / n_plus_lambda);
  wc_ = wm_;
  wm_(0) = 1.0 - n_ / n_plus_lambda;  // lambda / (n + lambda)
  wc_(0) = wm_(0) + 1.0 - options_.alpha * options_.alpha + options_.beta;
  spread_ = std::sqrt(n_plus_lambda);
  x_.setZero(n_);
  P_ = P0_;
  // The workspace, allocated once here (no allocation in Correct and Predict), by shape.
  for (Eigen::MatrixXd* m : {&chol_, &repair_}) m->setZero(n_, n_);
  for (Eigen::MatrixXd* m : {&repair_y_, &pyy_}) m->setZero(p_, p_);
  for (Eigen::MatrixXd* m : {&sigma_, &propagated_, &deviations_, &weighted_}) m->setZero(n_, num_sigma);
  for (Eigen::MatrixXd* m : {&ysigma_, &ydev_}) m->setZero(p_, num_sigma);
  pxy_.setZero(n_, p_);
  gain_transposed_.setZero(p_, n_);
  for (Eigen::VectorXd* v : {&ymean_, &innovation_}) v->setZero(p_);
  column_.setZero(n_);
}

void UnscentedKalmanFilter::Initialize(const Eigen::Ref<const Eigen::VectorXd>& x0) {
  Initialize(x0, P0_);
}

void UnscentedKalmanFilter::Initialize(const Eigen::Ref<const Eigen::VectorXd>& x0,
                                       const Eigen::Ref<const Eigen::MatrixXd>& P0) {
  if (x0.size() != n_) throw std::invalid_argument(fmt::format("UKF x0 must have size {}", n_));
  if (P0.rows() != n_ || P0.cols() != n_)
    throw std::invalid_argument(fmt::format("UKF P0 must be {} x {}", n_, n_));
  x_ = x0;
  Clamp(x_);
  P_ = P0;
  summary_ = Summary();
}

void UnscentedKalmanFilter::Clamp(Eigen::Ref<Eigen::VectorXd> x) {
  if (options_.state_lower.size() == 0) return;
  for (int i = 0; i < n_; ++i) {
    const double lo = options_.state_lower(i), hi = options_.state_upper(i);
    if (x(i) < lo) {
      x(i) = lo;
      ++summary_.clamped_components;
    } else if (x(i) > hi) {
      x(i) = hi;
      ++summary_.clamped_components;
    } else if (!std::isfinite(x(i))) {
      x(i) = 0.5 * (lo + hi);
      ++summary_.clamped_components;
    }
  }
}

void UnscentedKalmanFilter::GuardedFactor(Eigen::MatrixXd& M, Eigen::LLT<Eigen::MatrixXd>& llt,
                                          Eigen::MatrixXd& repair, const Eigen::MatrixXd& fallback) {
  // Symmetrise: the weighted sums are symmetric only up to rounding.
  repair = M.transpose();
  M += repair;
  M *= 0.5;
  if (!M.allFinite()) {
    ++summary_.non_finite_resets;
    M = fallback;
  }
  llt.compute(M);
  if (llt.info() == Eigen::Success) return;
  ++summary_.cholesky_failures;
  const double scale = std::max(M.diagonal().cwiseAbs().mean(), 1e-300);
  double jitter = options_.initial_jitter_relative * scale;
  for (int attempt = 0; attempt < options_.max_jitter_attempts; ++attempt) {
    ++summary_.jitter_retries;
    repair = M;
    repair.diagonal().array() += jitter;
    llt.compute(repair);
    if (llt.info() == Eigen::Success) {
      M = repair;
      summary_.max_jitter = std::max(summary_.max_jitter, jitter);
      return;
    }
    jitter *= options_.jitter_growth;
  }
  // Last resort: the nearest matrix (Frobenius norm) with eigenvalues >= floor.
  ++summary_.eigenvalue_repairs;
  const double floor = options_.eigenvalue_floor_relative * scale;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
  const Eigen::VectorXd clipped = eig.eigenvalues().cwiseMax(floor);
  M = eig.eigenvectors() * clipped.asDiagonal() * eig.eigenvectors().transpose();
  repair = M.transpose();
  M += repair;
  M *= 0.5;
  llt.compute(M);
  if (llt.info() != Eigen::Success) {
    // Cannot happen for a finite symmetric matrix with eigenvalues >= floor > 0 up to
    // rounding; keep the filter alive with a scaled identity all the same.
    M = Eigen::MatrixXd::Identity(M.rows(), M.cols()) * scale;
    llt.compute(M);
  }
}

void UnscentedKalmanFilter::FactorCovariance() {
  GuardedFactor(P_, llt_, repair_, P0_);
  chol_ = llt_.matrixL();
}

void UnscentedKalmanFilter::MakeSigmaPoints() {
  FactorCovariance();
  sigma_.col(0) = x_;
  for (int i = 0; i < n_; ++i) {
    sigma_.col(1 + i) = x_ + spread_ * chol_.col(i);
    sigma_.col(1 + n_ + i) = x_ - spread_ * chol_.col(i);
  }
}

void UnscentedKalmanFilter::Correct(const Eigen::Ref<const Eigen::VectorXd>& y) {
  const auto start = std::chrono::steady_clock::now();
  if (y.size() != p_) throw std::invalid_argument(fmt::format("UKF y must have size {}", p_));
  MakeSigmaPoints();
  ysigma_.noalias() = C_ * sigma_;
  // Means in deviation form, X0 + sum_i W_i (X_i - X0) (the weights sum to one):
  // avoids cancelling terms of size |Wm_0| = 1.15e4 in the paper's setting.
  const int num_sigma = 2 * n_ + 1;
  ymean_.setZero();
  for (int i = 1; i < num_sigma; ++i) ymean_ += wm_(i) * (ysigma_.col(i) - ysigma_.col(0));
  ymean_ += ysigma_.col(0);
  ydev_ = ysigma_.colwise() - ymean_;
  deviations_ = sigma_.colwise() - x_;
  weighted_.topRows(p_) = ydev_ * wc_.asDiagonal();  // reuse the first p rows
  pyy_.noalias() = weighted_.topRows(p_) * ydev_.transpose();
  pyy_ += R_;
  pxy_.noalias() = deviations_ * weighted_.topRows(p_).transpose();
  GuardedFactor(pyy_, llt_y_, repair_y_, R_);
  // K' = Pyy^-1 Pxy';  x += K (y - yhat);  P -= K Pyy K' = Pxy K'.
  gain_transposed_ = pxy_.transpose();
  llt_y_.solveInPlace(gain_transposed_);
  innovation_ = y - ymean_;
  x_.noalias() += gain_transposed_.transpose() * innovation_;
  P_.noalias() -= pxy_ * gain_transposed_;
  Clamp(x_);
  ++summary_.corrections;
  summary_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void UnscentedKalmanFilter::Predict(const ProcessFunction& process) {
  const auto start = std::chrono::steady_clock::now();
  MakeSigmaPoints();
  const int num_sigma = 2 * n_ + 1;
  if (options_.clamp_sigma_points && options_.state_lower.size() != 0) {
    // Project the sigma points onto the box before propagation: F is then only
    // evaluated at physical densities (a constrained UKF by sigma-point projection).
    for (int i = 0; i < num_sigma; ++i) {
      sigma_.col(i) = sigma_.col(i).cwiseMax(options_.state_lower).cwiseMin(options_.state_upper);
    }
  }
  for (int i = 0; i < num_sigma; ++i) process(sigma_.col(i), propagated_.col(i));
  column_.setZero();
  for (int i = 1; i < num_sigma; ++i) column_ += wm_(i) * (propagated_.col(i) - propagated_.col(0));
  x_ = propagated_.col(0) + column_;
  deviations_ = propagated_.colwise() - x_;
  weighted_ = deviations_ * wc_.asDiagonal();
  P_.noalias() = weighted_ * deviations_.transpose();
  P_ += Q_;
  Clamp(x_);
  ++summary_.predictions;
  summary_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace rampart::verify
