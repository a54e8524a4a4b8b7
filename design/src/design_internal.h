// Constants shared by the design library's source files. Private to the library. One
// definition, so that the files can also be compiled together as one unity translation unit.
#pragma once

#include <limits>

namespace rampart::design::design_detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace rampart::design::design_detail
