// Running other programs (netconvert, sumo, gnuplot, csdp) in one way: no shell, an
// argument vector, an optional working directory and redirections.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rampart::io {

/// Where a standard stream of the child goes.
enum class Stream {
  kInherit,      ///< this process's stream
  kDiscard,      ///< /dev/null
  kCapture,      ///< into RunResult::output (stdout and stderr share one buffer)
  kFile,         ///< a file (created or truncated), relative to the working directory
  kSameAsOutput  ///< stderr only: wherever stdout goes
};

struct RunOptions {
  std::filesystem::path working_directory;  ///< empty: this process's
  Stream output = Stream::kInherit;          ///< stdout
  Stream errors = Stream::kInherit;          ///< stderr
  std::filesystem::path output_file;         ///< for output == kFile
  std::filesystem::path error_file;          ///< for errors == kFile
};

struct RunResult {
  bool started = false;  ///< false: the program could not be executed (see `output`)
  int exit_code = -1;    ///< the exit status, or -1 when it did not exit normally
  int signal = 0;        ///< the terminating signal, if any
  std::string output;    ///< captured output; why it did not start when !started
  bool succeeded() const { return started && exit_code == 0; }
};

/// Runs `argv[0]` (searched on PATH when it holds no '/') with arguments `argv[1..]`
/// and waits for it. Never throws for a program that fails or is missing; throws
/// std::runtime_error only when the process cannot be created at all.
RunResult RunProgram(const std::vector<std::string>& argv, const RunOptions& options = {});

/// The executable `name` resolves to: itself when it holds a '/', else the first
/// match on PATH; nullopt when there is none.
std::optional<std::filesystem::path> FindOnPath(std::string_view name);

}  // namespace rampart::io
