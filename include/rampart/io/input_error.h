// Bad user input, for the io layer: `io::InputError` is `rampart::InputError` (the CLI
// maps it to exit 2). The class is still defined in include/rampart/model/input_error.h,
// a header with no model dependency: moving its text here recompiles every file of the
// project, which is left to a change of its own (docs/decisions.md).
#pragma once

#include "rampart/model/input_error.h"

namespace rampart::io {
using rampart::InputError;
}  // namespace rampart::io
