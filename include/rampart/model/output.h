// Atomic output lives in the io layer (include/rampart/io/file.h): a reader never sees a
// half-written file, a failing command leaves nothing behind, and an output directory
// replaces only a directory rampart wrote itself.
#pragma once

#include "rampart/io/file.h"

namespace rampart::model {
using io::WriteDirectoryAtomically;
using io::WriteFileAtomically;
}  // namespace rampart::model
