// Whole-file reads, output-path checks, atomic outputs (include/rampart/io/file.h).
#include "rampart/io/file.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "rampart/io/input_error.h"

namespace rampart::io {
namespace {

namespace fs = std::filesystem;

// A name unique to this process and call, next to `target`.
fs::path TemporarySibling(const fs::path& target, const char* tag) {
  std::random_device rd;
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  for (int attempt = 0; attempt < 100; ++attempt) {
    fs::path candidate = parent / fmt::format(".{}.{}.{}.{:08x}", target.filename().string(), tag,
                                              static_cast<long>(::getpid()), rd());
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(candidate, ec))) return candidate;
  }
  throw std::runtime_error("cannot find a free temporary name next to " + target.string());
}

fs::path ParentOf(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

// The absolute, normalised form of `p`, with symbolic links resolved where they exist.
fs::path Resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  return WithoutTrailingSeparator(r);
}

// True when `inner` is `outer` or lies inside it (both resolved).
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

std::set<std::string> ReadManifest(const fs::path& file) {
  std::set<std::string> names;
  std::ifstream in(file, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    names.insert(line);
  }
  return names;
}

void WriteManifest(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    names.push_back(fs::relative(e.path(), dir).generic_string());
  std::sort(names.begin(), names.end());
  std::string text =
      "# Written by rampart. rampart replaces this directory only while every entry in it is "
      "listed below.\n";
  for (const std::string& n : names) text += n + "\n";
  WriteFileAtomically(dir / kManifestName, text);
}

// Empty when rampart may replace the existing directory `dir`; otherwise why not.
std::string WhyNotReplaceable(const fs::path& dir) {
  std::error_code ec;
  if (fs::is_empty(dir, ec)) return {};
  const fs::path manifest = dir / kManifestName;
  if (!fs::is_regular_file(fs::symlink_status(manifest, ec)))
    return fmt::format("an existing directory that rampart did not write (no {} in it)", kManifestName);
  const std::set<std::string> listed = ReadManifest(manifest);
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const std::string name = fs::relative(it->path(), dir).generic_string();
    if (name != kManifestName && !listed.count(name))
      return fmt::format("a directory holding '{}', which rampart did not write", name);
  }
  if (ec) return fmt::format("a directory that cannot be listed ({})", ec.message());
  return {};
}

void CheckWritableParent(const fs::path& path, std::string_view option, const char* what) {
  const fs::path parent = ParentOf(path);
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    throw InputError(path.string(), "", fmt::format("{} whose parent directory exists ({})", what, option),
                     "missing parent directory " + parent.string());
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    throw InputError(path.string(), "", fmt::format("{} in a writable directory ({})", what, option),
                     "parent directory " + parent.string() + " is not writable");
}

}  // namespace

std::string ReadFile(const fs::path& path, std::uintmax_t max_bytes, std::string_view what) {
  const std::string name = path.string();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (path.empty()) throw InputError("input", "", std::string(what), "an empty file name");
  if (!fs::exists(st)) throw InputError(name, "", std::string(what), "no such file");
  if (fs::is_directory(st)) throw InputError(name, "", std::string(what), "a directory");
  const std::string limit = fmt::format("at most {} bytes (the input size limit)", max_bytes);
  if (fs::is_regular_file(st)) {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec && size > max_bytes) throw InputError(name, "", limit, fmt::format("{} bytes", size));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name, "", std::string(what), "a file that cannot be opened");
  std::string text;
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof(buffer));
    const std::streamsize got = in.gcount();
    if (got <= 0) break;
    if (text.size() + static_cast<std::uintmax_t>(got) > max_bytes)
      throw InputError(name, "", limit, "more");
    text.append(buffer, static_cast<size_t>(got));
  }
  if (in.bad()) throw InputError(name, "", std::string(what), "a read error");
  return text;
}

fs::path WithoutTrailingSeparator(const fs::path& path) {
  std::string s = path.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return fs::path(s);
}

fs::path CheckOutputFile(const fs::path& path, std::string_view option) {
  const std::string s = path.string();
  const std::string opt(option);
  if (s.empty()) throw InputError(opt, "", "an output file path", "an empty path");
  if (s.back() == '/')
    throw InputError(s, "", fmt::format("a file path ({})", option), "a path ending in '/' (a directory)");
  const fs::path name = path.filename();
  if (name == "." || name == "..")
    throw InputError(s, "", fmt::format("a file path ({})", option), "a directory");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::is_directory(st))
    throw InputError(s, "", fmt::format("a file path ({})", option), "an existing directory");
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw InputError(s, "", fmt::format("a regular file or a new path ({})", option), "a special file");
  CheckWritableParent(path, option, "an output file");
  return path;
}

fs::path CheckOutputDirectory(const fs::path& path, std::string_view option) {
  const std::string opt(option);
  if (path.empty()) throw InputError(opt, "", "an output directory path", "an empty path");
  const fs::path p = WithoutTrailingSeparator(path);
  const std::string s = p.string();
  const std::string expected = fmt::format("a new output directory or one rampart wrote ({})", option);
  const fs::path resolved = Resolved(p);
  std::error_code ec;
  const fs::path cwd = Resolved(fs::current_path(ec));
  if (resolved == resolved.root_path())
    throw InputError(s, "", expected, "the root directory");
  if (IsWithin(cwd, resolved))
    throw InputError(s, "", expected,
                     resolved == cwd ? "the working directory" : "a directory holding the working directory");
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    const fs::path h = Resolved(home);
    if (IsWithin(h, resolved))
      throw InputError(s, "", expected,
                       resolved == h ? "the home directory" : "a directory holding the home directory");
  }
  const fs::file_status link = fs::symlink_status(p, ec);
  if (fs::is_symlink(link)) throw InputError(s, "", expected, "a symbolic link");
  if (fs::exists(link) && !fs::is_directory(link))
    throw InputError(s, "", "an output directory", "an existing file that is not a directory");
  if (fs::is_directory(link)) {
    const std::string why = WhyNotReplaceable(p);
    if (!why.empty()) throw InputError(s, "", expected, why);
  }
  CheckWritableParent(p, option, "an output directory");
  return p;
}

void CheckDistinctOutputs(const std::vector<fs::path>& paths, const std::vector<std::string>& options) {
  for (size_t a = 0; a < paths.size(); ++a) {
    if (paths[a].empty()) continue;
    for (size_t b = 0; b < a; ++b) {
      if (paths[b].empty()) continue;
      const fs::path ra = Resolved(paths[a]), rb = Resolved(paths[b]);
      const std::string oa = a < options.size() ? options[a] : "output";
      const std::string ob = b < options.size() ? options[b] : "output";
      if (ra == rb)
        throw InputError(paths[a].string(), "", fmt::format("{} different from {}", oa, ob), "the same path");
      if (IsWithin(ra, rb) || IsWithin(rb, ra))
        throw InputError(paths[a].string(), "", fmt::format("{} outside {} ({})", oa, ob, paths[b].string()),
                         "a path inside it");
    }
  }
}

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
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
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  }
}

OutputTransaction::~OutputTransaction() { Abort(); }

void OutputTransaction::CheckNew(const fs::path& final_path, std::string_view option) {
  std::vector<fs::path> paths;
  std::vector<std::string> options;
  for (const Entry& e : entries_) {
    paths.push_back(e.final_path);
    options.push_back(e.option);
  }
  paths.push_back(final_path);
  options.emplace_back(option);
  CheckDistinctOutputs(paths, options);
}

fs::path OutputTransaction::StageFile(const fs::path& final_path, std::string_view option) {
  if (committed_) throw std::logic_error("OutputTransaction: staged after Commit()");
  const fs::path p = CheckOutputFile(final_path, option);
  CheckNew(p, option);
  Entry e{p, TemporarySibling(p, "tmp"), std::string(option), false};
  entries_.push_back(e);
  return e.staged;
}

void OutputTransaction::StageFile(const fs::path& final_path, std::string_view option, std::string_view contents) {
  const fs::path tmp = StageFile(final_path, option);
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + tmp.string());
}

fs::path OutputTransaction::StageDirectory(const fs::path& final_dir, std::string_view option) {
  if (committed_) throw std::logic_error("OutputTransaction: staged after Commit()");
  const fs::path p = CheckOutputDirectory(final_dir, option);
  CheckNew(p, option);
  Entry e{p, TemporarySibling(p, "partial"), std::string(option), true};
  fs::create_directory(e.staged);
  entries_.push_back(e);
  return e.staged;
}

void OutputTransaction::Commit() {
  if (committed_) throw std::logic_error("OutputTransaction: Commit() called twice");
  // The world may have changed during the work: check the directories again.
  for (const Entry& e : entries_) {
    if (e.directory) {
      CheckOutputDirectory(e.final_path, e.option);
      WriteManifest(e.staged);
    } else if (!fs::exists(e.staged)) {
      throw std::runtime_error("OutputTransaction: " + e.final_path.string() + " was staged but not written");
    }
  }
  struct Done {
    const Entry* entry;
    fs::path backup;  // empty: nothing was there
  };
  std::vector<Done> done;
  auto roll_back = [&]() {
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      std::error_code ec;
      fs::remove_all(it->entry->final_path, ec);
      if (!it->backup.empty()) fs::rename(it->backup, it->entry->final_path, ec);
    }
  };
  for (const Entry& e : entries_) {
    std::error_code ec;
    Done d{&e, {}};
    if (fs::exists(fs::symlink_status(e.final_path, ec))) {
      d.backup = TemporarySibling(e.final_path, "old");
      fs::rename(e.final_path, d.backup, ec);
      if (ec) {
        roll_back();
        throw std::runtime_error(fmt::format("cannot move {} aside: {}", e.final_path.string(), ec.message()));
      }
    }
    fs::rename(e.staged, e.final_path, ec);
    if (ec) {
      if (!d.backup.empty()) {
        std::error_code ignored;
        fs::rename(d.backup, e.final_path, ignored);
      }
      roll_back();
      throw std::runtime_error(
          fmt::format("cannot rename {} to {}: {}", e.staged.string(), e.final_path.string(), ec.message()));
    }
    done.push_back(d);
  }
  committed_ = true;
  for (const Done& d : done) {
    std::error_code ec;
    if (!d.backup.empty()) fs::remove_all(d.backup, ec);
  }
}

void OutputTransaction::Abort() noexcept {
  if (committed_) return;
  for (const Entry& e : entries_) {
    std::error_code ec;
    fs::remove_all(e.staged, ec);
  }
  entries_.clear();
}

void WriteDirectoryAtomically(const fs::path& final_dir, const std::function<void(const fs::path&)>& fill) {
  OutputTransaction transaction;
  const fs::path staged = transaction.StageDirectory(final_dir, "output directory");
  fill(staged);
  transaction.Commit();
}

}  // namespace rampart::io
