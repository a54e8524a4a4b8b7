// The estimation protocol of a scenario: what the estimators know and what disturbs
// the truth (docs/file-formats.md, "Scenario file", section "estimation";
// docs/case-study.md, "Estimation under an honest protocol").
//
// Without an "estimation" section a scenario is the seed paper's setting: the
// estimators are given the very inputs that generated the truth, the truth has no
// process disturbance and every sensor reads every step (sensors.noise_variance).
// With it, one run with seed s is
//   truth      x[k+1] = clamp_[0, rho_m]( F(x[k], u[k], beta[k]) + d[k] ),
//              u[k]: the generator (seed s) with f_out scaled by (1 + c z[k]) (capacity
//              fluctuations), beta[k] = beta (1 + v z'[k]), |d_i[k]| <= d_max uniform;
//   readings   the mean of C x + w over each sensor's period, w ~ N(0, sigma^2),
//              usable from the step after the period ends (model/multirate.h);
//   estimators u^[k] = u[k] (1 + b_j + s n_j[k]) for the measured demands ("measured"),
//              or the generator's mean profile ("nominal"); beta^ = beta[k] ("known") or
//              the scenario's constant beta ("nominal"); f_out^ = the nominal profile
//              (its bottleneck episodes, no fluctuation).
// Training runs use `training_seed`, test runs the scenario's `seed`; they must differ.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>


namespace rampart::model {

enum class InputKnowledge {
  kTrue,      ///< the generating inputs (the paper's setting)
  kMeasured,  ///< demands measured with a bias and noise
  kNominal,   ///< only the generator's mean profile (a historical profile)
};
enum class SplitKnowledge { kKnown, kNominal };
std::string ToString(InputKnowledge k);
std::string ToString(SplitKnowledge k);

struct EstimationProtocol {
  bool present = false;  ///< the scenario has an "estimation" section
  InputKnowledge inputs = InputKnowledge::kMeasured;
  double demand_noise_relative = 0.0;  ///< s: white noise std, relative to the true demand
  double demand_bias_relative = 0.0;   ///< b_j uniform in [-b, b], one per measured input
  SplitKnowledge split_ratios = SplitKnowledge::kKnown;
  double split_ratio_variation_relative = 0.0;  ///< v (AR(1) z', unit variance, clipped to +-3)
  double capacity_fluctuation_relative = 0.0;   ///< c (AR(1) z, unit variance, clipped to +-3)
  double process_disturbance_veh_per_m = 0.0;   ///< d_max
  double measurement_noise_std_veh_per_m = 0.0;  ///< sigma of one reading
  std::vector<double> sensor_periods_s;          ///< one per sensor (row order of C)
  std::uint64_t training_seed = 0;
};

}  // namespace rampart::model
