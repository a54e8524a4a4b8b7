// RMSE as the seed paper defines it (section IV.B; docs/verification.md).
#include "rampart/verify/metrics.h"

#include <cmath>
#include <stdexcept>

namespace rampart::verify {

Eigen::VectorXd PerStateRms(const Eigen::Ref<const Eigen::MatrixXd>& errors) {
  if (errors.cols() == 0) throw std::invalid_argument("RMSE of an empty trajectory (k_f = 0)");
  const double k_f = static_cast<double>(errors.cols());
  return (errors.array().square().rowwise().sum() / k_f).sqrt().matrix();
}

double PaperRmse(const Eigen::Ref<const Eigen::MatrixXd>& errors) { return PerStateRms(errors).sum(); }

}  // namespace rampart::verify
