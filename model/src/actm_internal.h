// Small helpers shared by the ACTM's source files (actm.cc, enclosure.cc, min_graph.cc).
// Private to the model library. One definition, so that the files can also be compiled
// together as one unity translation unit.
#pragma once

#include <fmt/format.h>

#include <limits>
#include <string>

namespace rampart::model::actm_detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A number as error messages print it.
inline std::string Num(double v) { return fmt::format("{:.6g}", v); }

}  // namespace rampart::model::actm_detail
