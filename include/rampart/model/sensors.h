// Sensors and measurements: y = C x + D_w w (paper section III, docs/paper-notes.md section 1).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/random.h"

namespace rampart::model {

/// Which cells carry a density sensor. Indices are 0-based: a section index, the
/// k-th on-ramp (in section order), the k-th off-ramp. Files use 1-based numbers.
struct SensorLayout {
  std::vector<int> sections;
  std::vector<int> on_ramps;
  std::vector<int> off_ramps;

  /// p = number of sensors.
  int NumSensors() const {
    return static_cast<int>(sections.size() + on_ramps.size() + off_ramps.size());
  }
  /// The state index measured by each sensor, in the order sections, on-ramps,
  /// off-ramps (size p): row k of C is e_{StateIndices()[k]}'.
  std::vector<int> StateIndices(const Network& network) const;
  /// C: p x n, unit rows.
  Eigen::MatrixXd OutputMatrix(const Network& network) const;
  /// 1-based name of sensor k, e.g. "y4 (on-ramp 2, section 2)".
  std::string SensorName(const Network& network, int k) const;
  /// States with no sensor (0-based, increasing).
  std::vector<int> UnmeasuredStates(const Network& network) const;
  /// Throws rampart::InputError naming `source` and the field ("sensors.sections[2]")
  /// for an index out of range or a repeated sensor.
  void Validate(const Network& network, const std::string& source = "sensors") const;
};

/// y[k] = C x[k] + D_w w[k] with D_w = I_p and w[k] ~ N(0, r I_p), independent over
/// k, from a seeded portable generator (random.h): the same seed gives the same noise.
class MeasurementModel {
 public:
  /// Throws rampart::InputError for a bad layout or a negative / non-finite r.
  MeasurementModel(const Network& network, SensorLayout layout, double noise_variance,
                   std::uint64_t seed);

  const SensorLayout& layout() const { return layout_; }
  int num_sensors() const { return static_cast<int>(indices_.size()); }
  double noise_variance() const { return noise_variance_; }
  /// C, p x n.
  const Eigen::MatrixXd& output_matrix() const { return c_; }
  /// D_w = I_p.
  Eigen::MatrixXd noise_matrix() const;
  /// Draws w (size p) and sets y = C x + w (size p). No allocation.
  void Measure(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y,
               Eigen::Ref<Eigen::VectorXd> w);

 private:
  SensorLayout layout_;
  std::vector<int> indices_;
  Eigen::MatrixXd c_;
  double noise_variance_ = 0.0;
  double noise_std_ = 0.0;
  Random random_;
};

}  // namespace rampart::model
