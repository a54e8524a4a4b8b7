// Error metrics of the seed paper, section IV.B (docs/verification.md).
#pragma once

#include <Eigen/Core>

namespace rampart::verify {

/// Per-state root mean square error, size n:
///   rms_i = sqrt( (1 / k_f) sum_{k=1..k_f} e_i[k]^2 ),
/// where `errors` is n x k_f and column k - 1 holds e[k] = x[k] - xhat[k].
/// Throws std::invalid_argument when `errors` has no column.
Eigen::VectorXd PerStateRms(const Eigen::Ref<const Eigen::MatrixXd>& errors);

/// The paper's RMSE (its eq. in section IV.B): a sum over states of the per-state
/// RMS, sum_i rms_i, not the root of a mean over all states. Same input as PerStateRms.
double PaperRmse(const Eigen::Ref<const Eigen::MatrixXd>& errors);

}  // namespace rampart::verify
