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
#include <system_error>

namespace rampart::fuzz {

inline std::string Text(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// A per-process scratch directory, created on first use and removed at exit. Readers that
/// take a path read the input from a file in it. It is in /dev/shm (memory) when that
/// exists: on a disk file system, rewriting the same file on every execution costs a
/// flush to disk per execution (ext4 writes a truncated and rewritten file back on close),
/// which made the file-reading harnesses wait on the disk for most of their time.
inline const std::filesystem::path& ScratchDir() {
  struct Scratch {
    std::filesystem::path dir;
    Scratch() {
      std::error_code ec;
      const std::filesystem::path shm = "/dev/shm";
      const std::filesystem::path base =
          std::filesystem::is_directory(shm, ec) && ::access(shm.c_str(), W_OK) == 0
              ? shm
              : std::filesystem::temp_directory_path();
      dir = base / ("rampart_fuzz_" + std::to_string(::getpid()));
      std::filesystem::create_directories(dir);
    }
    ~Scratch() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  };
  static const Scratch scratch;
  return scratch.dir;
}

/// Writes `text` to ScratchDir()/name and returns the path.
inline std::string WriteScratch(const std::string& name, const std::string& text) {
  const std::filesystem::path p = ScratchDir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
  return p.string();
}

}  // namespace rampart::fuzz
