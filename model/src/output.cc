// Atomic file and directory output (include/rampart/model/output.h).
#include "rampart/model/output.h"

#include <fmt/format.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <stdexcept>
#include <system_error>

#include "rampart/model/input_error.h"

namespace rampart::model {
namespace {

namespace fs = std::filesystem;

// A name unique to this process and call, next to `target`.
fs::path TemporarySibling(const fs::path& target, const char* tag) {
  static_assert(sizeof(long) >= 4);
  std::random_device rd;
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::path candidate = parent / fmt::format(".{}.{}.{}.{:08x}", target.filename().string(), tag,
                                              static_cast<long>(::getpid()), rd());
    if (!fs::exists(candidate)) return candidate;
  }
  throw std::runtime_error("cannot find a free temporary name next to " + target.string());
}

}  // namespace

void WriteFileAtomically(const fs::path& path, const std::string& contents) {
  const fs::path tmp = TemporarySibling(path, "tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot open " + tmp.string() + " for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + tmp.string());
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " +
                             ec.message());
  }
}

void WriteDirectoryAtomically(const fs::path& final_dir,
                              const std::function<void(const fs::path&)>& fill) {
  const fs::path parent = final_dir.has_parent_path() ? final_dir.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw InputError(final_dir.string(), "", "an output directory whose parent exists",
                     "missing parent directory " + parent.string());
  if (fs::exists(final_dir) && !fs::is_directory(final_dir))
    throw InputError(final_dir.string(), "", "an output directory",
                     "an existing file that is not a directory");
  const fs::path tmp = TemporarySibling(final_dir, "partial");
  fs::create_directory(tmp);
  try {
    fill(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (fs::exists(final_dir)) fs::remove_all(final_dir, ec);
  fs::rename(tmp, final_dir, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + final_dir.string() + ": " +
                             ec.message());
  }
}

}  // namespace rampart::model
