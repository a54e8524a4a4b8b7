// Shared pieces of the libFuzzer harnesses (docs/reliability.md, "Fuzzing"). A harness
// feeds its input to one reader; the reader may accept it or reject it with the
// exception its header documents for bad input. Anything else (another exception, a
// crash, a sanitizer report, a leak, a timeout, more memory than -rss_limit_mb) is a
// finding: the exception escapes LLVMFuzzerTestOneInput and libFuzzer stops on it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace rampart::fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// A per-process scratch directory, created on first use. Readers that take a path read
/// the input from a file in it.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("rampart_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// Writes `text` to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, const std::string& text) {
  const std::filesystem::path p = ScratchDir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
  return p.string();
}

}  // namespace rampart::fuzz
