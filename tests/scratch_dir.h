// A scratch directory under the system's temporary folder: empty when made, removed at
// the end of the scope. Shared by the tests of every module that write files.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace rampart::testing {

struct ScratchDir {
  std::filesystem::path dir;
  /// `tag` names the directory (with the process id and a counter, so that cases and
  /// parallel test runs do not share one).
  explicit ScratchDir(const std::string& tag) {
    static int counter = 0;
    dir = std::filesystem::temp_directory_path() /
          ("rampart_test_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  /// Writes `text` as dir / name and returns that path.
  std::filesystem::path Write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  }
};

}  // namespace rampart::testing
