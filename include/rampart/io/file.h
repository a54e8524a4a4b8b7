// Files in and out, in one place (docs/file-formats.md "Limits and output paths"):
// a whole-file reader with a size limit, an atomic file writer, output-path checks
// made before any work, and a transaction that commits several outputs (files and
// directories) together or none of them.
//
// Output directories: rampart replaces a directory only when it wrote it itself. Each
// directory it writes holds a manifest (kManifestName) listing every entry; an existing
// directory is replaced only when it is empty or when every entry in it is listed in
// its manifest. Anything else (a user's folder, `.`, `..`, `/`, the home directory or
// a folder holding the working directory) is refused with an InputError before any
// work is done.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace rampart::io {

/// The largest input file read by default: 256 MiB.
inline constexpr std::uintmax_t kDefaultMaxFileBytes = std::uintmax_t{256} << 20;

/// The manifest file rampart writes into every output directory.
inline constexpr const char* kManifestName = ".rampart-manifest";

/// Reads a whole file. Throws InputError naming `path` when it does not exist, is a
/// directory, cannot be opened or read, or holds more than `max_bytes` bytes (a file
/// such as /dev/zero that reports no size is read up to the limit, never beyond).
/// `what` describes the expected file in messages ("a scenario file (JSON)").
std::string ReadFile(const std::filesystem::path& path,
                     std::uintmax_t max_bytes = kDefaultMaxFileBytes,
                     std::string_view what = "a readable file");

/// `path` without trailing separators ("t/m/" -> "t/m"); "/" stays "/".
std::filesystem::path WithoutTrailingSeparator(const std::filesystem::path& path);

/// Checks an output file path before any work: refuses an empty path, a path ending
/// in a separator, ".", "..", an existing directory, a missing parent directory and
/// an unwritable parent. `option` names the option in messages ("--out"). Returns
/// the path. Throws InputError.
std::filesystem::path CheckOutputFile(const std::filesystem::path& path, std::string_view option);

/// Checks an output directory path before any work: refuses an empty path, ".", "..",
/// "/", the home directory, any directory holding the working directory, an existing
/// file that is not a directory, an existing directory rampart did not write (see the
/// header comment), a missing or unwritable parent. A trailing separator is ignored.
/// Returns the path without trailing separators. Throws InputError.
std::filesystem::path CheckOutputDirectory(const std::filesystem::path& path,
                                           std::string_view option);

/// Throws InputError when two of `paths` name the same file (as `option`s, in order).
void CheckDistinctOutputs(const std::vector<std::filesystem::path>& paths,
                          const std::vector<std::string>& options);

/// Writes `contents` to `path` through a temporary file in the same directory
/// followed by a rename (atomic on POSIX). Throws std::runtime_error on I/O failure.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// Several outputs committed together or none. Each Stage call prepares an output
/// beside its final place (a temporary sibling); Commit() moves every staged output
/// into place, putting back what was there if a move fails. A transaction destroyed
/// without Commit() removes everything it staged, so a failing command leaves
/// nothing behind. Every final path is checked when staged (CheckOutputFile or
/// CheckOutputDirectory, and distinct from the others), so stage every output before
/// the long work starts.
class OutputTransaction {
 public:
  OutputTransaction() = default;
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  /// Stages a file: returns the temporary path to write it to (the caller writes it,
  /// for example with a library that takes a path).
  std::filesystem::path StageFile(const std::filesystem::path& final_path,
                                  std::string_view option = "output");
  /// Stages a file with these contents.
  void StageFile(const std::filesystem::path& final_path, std::string_view option,
                 std::string_view contents);
  /// Stages a directory: creates and returns an empty temporary directory to fill.
  /// Commit() writes its manifest.
  std::filesystem::path StageDirectory(const std::filesystem::path& final_dir,
                                       std::string_view option = "output directory");
  /// Moves every staged output into place, replacing what is there (an existing
  /// directory only if CheckOutputDirectory still accepts it). Throws
  /// std::runtime_error (and puts everything back) when a move fails.
  void Commit();
  /// Removes everything staged (also done by the destructor).
  void Abort() noexcept;

 private:
  struct Entry {
    std::filesystem::path final_path;
    std::filesystem::path staged;
    std::string option;
    bool directory = false;
  };
  void CheckNew(const std::filesystem::path& final_path, std::string_view option);
  std::vector<Entry> entries_;
  bool committed_ = false;
};

/// Builds an output directory atomically: checks `final_dir` (CheckOutputDirectory),
/// fills a fresh temporary directory beside it with `fill`, then commits it in place
/// of `final_dir`. If `fill` throws, nothing is left behind and an existing
/// `final_dir` is untouched.
void WriteDirectoryAtomically(const std::filesystem::path& final_dir,
                              const std::function<void(const std::filesystem::path&)>& fill);

}  // namespace rampart::io
