// Internal: the per-iteration log of the interior-point solver (reporting.cc). Not a
// public header.
#pragma once

#include <string>

#include "rampart/sdp/solver.h"

namespace rampart::sdp::internal {

/// The column titles of the log (the table CSDP prints).
const char* LogHeader();
/// One row of the log under LogHeader().
std::string FormatLogRow(const IterationLog& row);

}  // namespace rampart::sdp::internal
