// Atomic output: a reader never sees a half-written file, and a command that
// fails on bad input leaves no partial output directory behind.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace rampart::model {

/// Writes `contents` to `path` through a temporary file in the same directory
/// followed by a rename (atomic on POSIX). Throws std::runtime_error on I/O failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents);

/// Builds an output directory atomically: creates a fresh temporary directory next
/// to `final_dir`, calls `fill(temporary_dir)`, then renames it to `final_dir`.
/// If `fill` throws, the temporary directory is removed and the exception is
/// rethrown, so nothing is left behind. An existing `final_dir` is replaced only
/// after `fill` succeeded (the old one is removed just before the rename).
/// Throws rampart::InputError when `final_dir` exists and is not a directory, or
/// when its parent does not exist.
void WriteDirectoryAtomically(const std::filesystem::path& final_dir,
                              const std::function<void(const std::filesystem::path&)>& fill);

}  // namespace rampart::model
