// Helpers for the io layer's tests: the shared scratch directory (../scratch_dir.h), and
// the message of the InputError a call throws.
#pragma once

#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "rampart/io/input_error.h"
#include "../scratch_dir.h"

namespace rampart::testing {

inline void Write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

inline std::string Read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline int CountEntries(const std::filesystem::path& dir) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++n;
  }
  return n;
}

/// The message of the rampart::InputError `f` throws; fails the test if it throws
/// nothing or something else.
inline std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const rampart::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    BOOST_ERROR("expected an InputError, got: " << e.what());
    return {};
  }
  BOOST_ERROR("expected an InputError, nothing was thrown");
  return {};
}

inline bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace rampart::testing
