// The CSV table reader lives in the io layer (include/rampart/io/csv.h).
#pragma once

#include "rampart/io/csv.h"

namespace rampart::model {
using io::CsvTable;
using io::ParseCsvTable;
using io::ReadCsvTable;
}  // namespace rampart::model
