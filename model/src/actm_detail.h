// Internal to rampart::model: what the ACTM's files (actm.cc, min_graph.cc, enclosure.cc)
// share, defined once so that the files can also be compiled as one unit.
#pragma once

#include <fmt/format.h>

#include <limits>
#include <string>

namespace rampart::model::actm_detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A number in the 6 significant digits of the min graph's branch descriptions.
inline std::string Num(double v) { return fmt::format("{:.6g}", v); }

}  // namespace rampart::model::actm_detail
