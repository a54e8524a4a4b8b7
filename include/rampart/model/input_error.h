// rampart::InputError, defined in the io layer (include/rampart/io/input_error.h).
#pragma once

#include "rampart/io/input_error.h"
