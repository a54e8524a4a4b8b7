// The gain-file reader's checks before allocation (include/rampart/model/gain_file.h;
// the round trip and the recheck are tests/design/gain_file_test.cc).
#include <unistd.h>

#include <filesystem>
#include <string>

#include <boost/test/unit_test.hpp>

#include "model/gain_file_message.h"

namespace fs = std::filesystem;

BOOST_AUTO_TEST_SUITE(gain_file_test)

// A matrix whose first row is long and whose other rows are empty: 700 KB of JSON for a
// 200,000 x 50,000 matrix (80 GB). Every row's shape is checked before the matrix is
// allocated, so the answer is the bad row (exit 2), not std::bad_alloc (exit 1).
BOOST_AUTO_TEST_CASE(ragged_matrix_refused_before_allocation) {
  std::string c = "[[0";
  for (int j = 1; j < 50000; ++j) c += ",0";
  c += "]";
  for (int i = 1; i < 200000; ++i) c += ",[]";
  c += "]";
  const fs::path path = fs::temp_directory_path() / ("rampart_gain_rows_" + std::to_string(::getpid()) + ".json");
  const std::string message = rampart::testing::GainFileReadMessage(
      path, R"({"format": "rampart-gains", "version": 1, "formulation": "derived", "C": )" + c + "}");
  BOOST_TEST(message.find("field 'C[2]': expected a row of 50000 numbers") != std::string::npos, message);
}

BOOST_AUTO_TEST_SUITE_END()
