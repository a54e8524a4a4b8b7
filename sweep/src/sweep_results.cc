// Sweep results file (append + fsync, resume, sorted rewrite) and the thread engine
// (docs/sweeps.md "Restart", docs/file-formats.md "sweep results").
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/sweep/sweep.h"

namespace rampart::sweep {
namespace {

// Columns whose values are text (a CSV cell of these is never read as a number).
bool IsTextColumn(const std::string& c) {
  static const std::set<std::string> text = {"key",     "status",    "scenario",  "layout", "region",
                                             "formulation", "witnesses", "gain_file", "message", "gains"};
  return text.count(c) > 0;
}

std::string CsvCell(const nlohmann::ordered_json& v) {
  if (v.is_null()) return "";
  const std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '\n' || c == '\r') {
      q += ' ';
      continue;
    }
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cells.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cells.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

void WriteAll(int fd, const std::string& text, const std::string& path) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t k = ::write(fd, text.data() + done, text.size() - done);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) throw std::runtime_error(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
    done += static_cast<size_t>(k);
  }
  if (::fsync(fd) != 0) throw std::runtime_error(fmt::format("{}: fsync failed: {}", path, std::strerror(errno)));
}

}  // namespace

SweepResults::SweepResults(const std::string& path, const SweepSpec& spec)
    : path_(path), columns_(spec.Columns()), rows_(spec.items.size()) {
  csv_ = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  std::string header;
  if (csv_) {
    for (size_t c = 0; c < columns_.size(); ++c) header += (c ? "," : "") + columns_[c];
    header += "\n";
  }
  std::string text;
  if (std::ifstream in{path, std::ios::binary}) {
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  // A kill mid-write leaves a line without its newline: it is not a row.
  const size_t last_newline = text.rfind('\n');
  text = last_newline == std::string::npos ? std::string() : text.substr(0, last_newline + 1);
  std::istringstream lines(text);
  std::string line;
  bool first = true;
  while (std::getline(lines, line)) {
    if (first && csv_) {
      first = false;
      if (line + "\n" != header)
        throw InputError(path, "header", "the columns of a " + ToString(spec.task) + " sweep (" + header.substr(0, header.size() - 1) + ")", line);
      continue;
    }
    first = false;
    if (line.empty()) continue;
    nlohmann::ordered_json row;
    if (csv_) {
      const std::vector<std::string> cells = SplitCsvLine(line);
      if (cells.size() != columns_.size())
        throw InputError(path, "row", fmt::format("{} cells", columns_.size()), std::to_string(cells.size()));
      for (size_t c = 0; c < columns_.size(); ++c) {
        if (IsTextColumn(columns_[c])) {
          row[columns_[c]] = cells[c];
        } else if (cells[c].empty()) {
          row[columns_[c]] = nullptr;
        } else {
          row[columns_[c]] = nlohmann::ordered_json::parse(cells[c], nullptr, false);
          if (row[columns_[c]].is_discarded()) row[columns_[c]] = cells[c];
        }
      }
    } else {
      row = nlohmann::ordered_json::parse(line, nullptr, false);
      if (row.is_discarded() || !row.is_object()) throw InputError(path, "row", "a JSON object per line", line);
    }
    if (!row.contains("item") || !row["item"].is_number_integer() || !row.contains("key"))
      throw InputError(path, "item", "a row with an item index and key", line);
    const int index = row["item"].get<int>();
    if (index < 0 || index >= static_cast<int>(spec.items.size()) || row["key"] != spec.items[index].Key())
      throw InputError(path, fmt::format("item {}", index),
                       "rows of the same spec (this results file belongs to another spec or another version of "
                       "it: remove it or choose another output)");
    if (done_.insert(index).second) rows_[index] = row;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path, "", std::string("cannot open the results file: ") + std::strerror(errno));
  // Drop the partial line (if any), then append.
  if (::ftruncate(fd_, static_cast<off_t>(text.size())) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)
    throw std::runtime_error(path + ": cannot truncate the partial last line");
  if (text.empty() && csv_) WriteAll(fd_, header, path_);
}

std::string SweepResults::FormatLine(const nlohmann::ordered_json& row) const {
  if (!csv_) return row.dump() + "\n";
  std::string line;
  for (size_t c = 0; c < columns_.size(); ++c) {
    if (c) line += ',';
    line += CsvCell(row.contains(columns_[c]) ? row[columns_[c]] : nlohmann::ordered_json());
  }
  return line + "\n";
}

void SweepResults::Append(const nlohmann::ordered_json& row) {
  const int index = row.at("item").get<int>();
  const std::string line = FormatLine(row);
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ < 0) throw std::runtime_error(path_ + ": results file already finalized");
  if (done_.count(index)) return;
  WriteAll(fd_, line, path_);
  done_.insert(index);
  rows_[index] = row;
}

void SweepResults::Finalize() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string text;
  if (csv_) {
    for (size_t c = 0; c < columns_.size(); ++c) text += (c ? "," : "") + columns_[c];
    text += "\n";
  }
  for (const auto& row : rows_)
    if (row) text += FormatLine(*row);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  model::WriteFileAtomically(path_, text);
}

std::vector<nlohmann::ordered_json> SweepResults::Rows() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<nlohmann::ordered_json> out;
  for (const auto& row : rows_)
    if (row) out.push_back(*row);
  return out;
}

std::string ProgressLine(int done, int total, const nlohmann::ordered_json& row) {
  const auto text = [&](const char* key) {
    return row.contains(key) && row[key].is_string() ? row[key].get<std::string>() : std::string();
  };
  const double seconds = row.contains("seconds") && row["seconds"].is_number() ? row["seconds"].get<double>() : 0.0;
  std::string line = fmt::format("sweep: {}/{} done: item {} {} ({:.2f} s)", done, total,
                                 row.contains("item") ? row["item"].dump() : "?", text("status"), seconds);
  if (text("status") == "error") line += ": " + text("message");
  return line;
}

EngineReport RunItemsOnThreads(const std::vector<int>& pending, const ItemRunner& run, const RowSink& sink,
                               const EngineOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  EngineReport report;
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min<int>(threads, static_cast<int>(pending.size())));
  report.workers = threads;
  std::atomic<size_t> next{0};
  std::atomic<bool> out_of_time{false};
  std::mutex sink_mutex;
  std::string failure;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  auto work = [&] {
    for (;;) {
      if (options.max_time_seconds > 0 && elapsed() > options.max_time_seconds) {
        out_of_time = true;
        return;
      }
      const size_t k = next.fetch_add(1);
      if (k >= pending.size()) return;
      const nlohmann::ordered_json row = run(pending[k]);
      std::lock_guard<std::mutex> lock(sink_mutex);
      if (!failure.empty()) return;
      try {
        sink(pending[k], row);
      } catch (const std::exception& e) {
        // The results file cannot be written: stop, the rows written so far are kept.
        failure = e.what();
        next = pending.size();
        return;
      }
      ++report.completed;
      if (options.progress) std::cerr << ProgressLine(report.completed, static_cast<int>(pending.size()), row) << "\n";
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (!failure.empty()) throw std::runtime_error(failure);
  report.time_limit_reached = out_of_time && report.completed < static_cast<int>(pending.size());
  report.seconds = elapsed();
  return report;
}

}  // namespace rampart::sweep
