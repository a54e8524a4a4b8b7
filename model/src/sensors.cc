// Sensors, measurements and the portable Gaussian generator.
#include "rampart/model/sensors.h"

#include <fmt/format.h>

#include <cmath>
#include <set>

#include "rampart/model/input_error.h"

namespace rampart::model {

double Random::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Box-Muller: u1 in (0, 1] so that log(u1) is finite.
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * M_PI * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

std::vector<int> SensorLayout::StateIndices(const Network& network) const {
  std::vector<int> out;
  out.reserve(NumSensors());
  for (int i : sections) out.push_back(i);
  for (int j : on_ramps) out.push_back(network.OnRampStateIndex(j));
  for (int l : off_ramps) out.push_back(network.OffRampStateIndex(l));
  return out;
}

Eigen::MatrixXd SensorLayout::OutputMatrix(const Network& network) const {
  const std::vector<int> idx = StateIndices(network);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(static_cast<int>(idx.size()), network.NumStates());
  for (size_t k = 0; k < idx.size(); ++k) c(static_cast<int>(k), idx[k]) = 1.0;
  return c;
}

std::string SensorLayout::SensorName(const Network& network, int k) const {
  const std::vector<int> idx = StateIndices(network);
  if (k < 0 || k >= static_cast<int>(idx.size())) return fmt::format("y{} (out of range)", k + 1);
  return fmt::format("y{} ({})", k + 1, network.StateName(idx[k]));
}

std::vector<int> SensorLayout::UnmeasuredStates(const Network& network) const {
  const std::vector<int> idx = StateIndices(network);
  const std::set<int> measured(idx.begin(), idx.end());
  std::vector<int> out;
  for (int j = 0; j < network.NumStates(); ++j)
    if (!measured.count(j)) out.push_back(j);
  return out;
}

void SensorLayout::Validate(const Network& network, const std::string& source) const {
  auto check = [&](const std::vector<int>& v, const char* field, int count, const char* what) {
    std::set<int> seen;
    for (size_t k = 0; k < v.size(); ++k) {
      const std::string name = fmt::format("sensors.{}[{}]", field, k + 1);
      if (v[k] < 0 || v[k] >= count)
        throw InputError(source, name,
                         count == 0
                             ? fmt::format("no {} sensor (the network has no {}s)", what, what)
                             : fmt::format("{} number in 1..{}", what, count),
                         std::to_string(v[k] + 1));
      if (!seen.insert(v[k]).second)
        throw InputError(source, name, fmt::format("each {} at most once", what),
                         fmt::format("{} {} repeated", what, v[k] + 1));
    }
  };
  check(sections, "sections", network.num_sections, "section");
  check(on_ramps, "on_ramps", network.NumOnRamps(), "on-ramp");
  check(off_ramps, "off_ramps", network.NumOffRamps(), "off-ramp");
}

MeasurementModel::MeasurementModel(const Network& network, SensorLayout layout,
                                   double noise_variance, std::uint64_t seed)
    : layout_(std::move(layout)), random_(seed) {
  layout_.Validate(network);
  if (!std::isfinite(noise_variance) || noise_variance < 0.0)
    throw InputError("sensors", "sensors.noise_variance", "a finite variance >= 0 [(veh/m)^2]",
                     fmt::format("{}", noise_variance));
  indices_ = layout_.StateIndices(network);
  c_ = layout_.OutputMatrix(network);
  noise_variance_ = noise_variance;
  noise_std_ = std::sqrt(noise_variance);
}

Eigen::MatrixXd MeasurementModel::noise_matrix() const {
  return Eigen::MatrixXd::Identity(num_sensors(), num_sensors());
}

void MeasurementModel::Measure(const Eigen::Ref<const Eigen::VectorXd>& x,
                               Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::VectorXd> w) {
  for (int k = 0; k < num_sensors(); ++k) {
    w[k] = noise_std_ * random_.Normal();
    y[k] = x[indices_[k]] + w[k];
  }
}

}  // namespace rampart::model
