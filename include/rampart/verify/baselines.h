// The estimators a traffic engineer would otherwise run, on the same causal readings
// and inputs as the observer (docs/verification.md, "Baselines").
//
// Every estimator here takes readings y (p x (K + 1), NaN where a sensor has no new
// reading; column k is usable in the step from k to k + 1, model/multirate.h) and
// returns estimates n x (K + 1) with column k the estimate of x[k] made from readings
// of columns 0..k - 1, the same information the observer's xhat[k] has.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"

namespace rampart::verify {

/// The sensors' cells and the network, shared by the data-driven baselines.
struct SensorGeometry {
  std::vector<int> sensor_states;  ///< state index of each sensor (row of C)
  /// Per sensor: how long before its column's time a reading represents (the middle
  /// of its interval: (P + 1) T / 2 for a P-step aggregate); empty means 0.
  std::vector<double> reading_lag_s;
};

/// Linear interpolation in space between the nearest measured sections upstream and
/// downstream, on densities per lane, of each detector's latest reading (held until
/// the next arrives); sections outside the detectors take the nearest one. Ramps take
/// their own detector's latest reading, or the open-loop model (`open_loop`, n x (K+1))
/// when unmeasured. Before a detector's first reading: `x0`.
Eigen::MatrixXd InterpolateDetectors(const model::Network& network, const SensorGeometry& g,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y,
                                     const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                     const Eigen::Ref<const Eigen::VectorXd>& x0);

/// Each section takes the latest reading (per lane) of the nearest detector at or
/// upstream of it (the nearest downstream one when none is upstream); ramps as above.
Eigen::MatrixXd HoldUpstreamDetector(const model::Network& network, const SensorGeometry& g,
                                     const Eigen::Ref<const Eigen::MatrixXd>& y,
                                     const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                     const Eigen::Ref<const Eigen::VectorXd>& x0);

/// The adaptive smoothing method (Treiber and Helbing 2002, "Reconstructing the
/// spatio-temporal traffic dynamics from stationary detector data", Cooper@Rostock 1;
/// Treiber, Kesting and Wilson 2011), causal: a reading enters the estimate of time t
/// only once it is usable. Each section's density (per lane) is
///   z = w z_cong + (1 - w) z_free,  w = (1 + tanh((V_c - min(V_free, V_cong)) / dV)) / 2,
///   z_c(x, t) = sum_j phi_c z_j / sum_j phi_c,
///   phi_c = exp(-|x - x_j| / sigma - |t - t_j - (x - x_j) / c| / tau),
/// over readings j (position x_j, time t_j = the middle of its interval), c = c_free
/// or c_cong; speeds V from the densities by the triangular diagram of the network.
struct AdaptiveSmoothingOptions {
  double sigma_m = 600.0;                   ///< published 0.6 km
  double tau_s = 66.0;                      ///< published 1.1 min
  double c_free_m_per_s = 80.0 / 3.6;       ///< published 80 km/h
  double c_cong_m_per_s = -15.0 / 3.6;      ///< published -15 km/h
  double v_crossover_m_per_s = 60.0 / 3.6;  ///< V_c, published 60 km/h
  double v_width_m_per_s = 20.0 / 3.6;      ///< dV, published 20 km/h
  double cutoff = 4.0;                      ///< kernel truncated beyond 4 sigma / 4 tau
  bool IsValid(std::string* error) const;
};
Eigen::MatrixXd AdaptiveSmoothing(const model::Network& network, const SensorGeometry& g,
                                  const Eigen::Ref<const Eigen::MatrixXd>& y,
                                  const Eigen::Ref<const Eigen::MatrixXd>& open_loop,
                                  const Eigen::Ref<const Eigen::VectorXd>& x0,
                                  const AdaptiveSmoothingOptions& options);

/// Stochastic ensemble Kalman filter with perturbed observations (Evensen 2003; the
/// traffic form of Work et al. 2010 on densities):
///   forecast  X_e <- clamp(F(X_e, u[k]) + q_e), q_e ~ N(0, Q);
///   analysis  (at a step with readings, on the valid rows S)
///             A = inflation (X - mean X),  X <- mean + A,
///             K = A (H A)' ((H A)(H A)' + (N - 1) R_S)^-1,
///             X_e <- clamp(X_e + K (y_S + r_e - H X_e)), r_e ~ N(0, R_S).
/// The estimate is the ensemble mean. Seeded (model/random.h): the same seed gives the
/// same run.
struct EnsembleKalmanOptions {
  int ensemble_size = 50;
  double inflation = 1.02;  ///< multiplicative, on the anomalies before each analysis
  double process_noise_variance = 1e-6;      ///< Q = q I
  double measurement_noise_variance = 1e-6;  ///< R = r I
  double initial_spread_variance = 1e-4;     ///< the initial ensemble: x0 + N(0, s I)
  std::uint64_t seed = 1;
  /// False with a message for an ensemble size < 2, inflation < 1, a negative variance.
  bool IsValid(std::string* error) const;
};
struct EnsembleKalmanRun {
  Eigen::MatrixXd estimates;  ///< n x (K + 1)
  std::int64_t analyses = 0;  ///< steps with at least one reading
  double seconds = 0.0;
};
EnsembleKalmanRun RunEnsembleKalman(const model::ActmModel& model, const EnsembleKalmanOptions& options,
                                    const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                                    const Eigen::Ref<const Eigen::MatrixXd>& y,
                                    const Eigen::Ref<const Eigen::VectorXd>& x0);

}  // namespace rampart::verify
