// Internal to rampart::verify: small helpers several files of the library use, defined
// once (so that the files can also be compiled as one unit).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace rampart::verify::detail {

/// The entries of v, for a JSON array.
inline std::vector<double> ToVector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace rampart::verify::detail
