// SDPA sparse format reader and writer (include/rampart/sdp/sdpa_io.h).
#include "rampart/sdp/sdpa_io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "rampart/io/file.h"
#include "rampart/io/input_error.h"

namespace rampart::sdp {
namespace {

/// Line-oriented tokenizer that knows the current 1-based line number.
class Lines {
 public:
  Lines(const std::string& text, std::string name) : text_(text), name_(std::move(name)) {}

  /// Next line that is not blank; false at end of input.
  bool Next(std::string* line) {
    while (pos_ < text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == std::string::npos) end = text_.size();
      *line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_number_;
      if (line->find_first_not_of(" \t\r\f\v") != std::string::npos) return true;
    }
    return false;
  }
  int line_number() const { return line_number_; }
  [[noreturn]] void Fail(const std::string& what) const {
    throw SdpaFormatError(fmt::format("{}:{}: expected {}", name_, line_number_, what));
  }
  [[noreturn]] void FailAtEnd(const std::string& what) const {
    throw SdpaFormatError(
        fmt::format("{}:{}: expected {}, found end of file", name_, line_number_, what));
  }

 private:
  const std::string& text_;
  std::string name_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

/// Header separators: SDPLIB files write "{1.0, 2.0}" and "(3, -4)".
std::string StripPunctuation(std::string s) {
  for (char& ch : s) {
    if (ch == '{' || ch == '}' || ch == '(' || ch == ')' || ch == ',' || ch == '\r') ch = ' ';
  }
  return s;
}

bool ParseDouble(const std::string& token, double* value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && errno != ERANGE && std::isfinite(*value);
}

bool ParseInt(const std::string& token, long* value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *value = std::strtol(token.c_str(), &end, 10);
  if (end == token.c_str() + token.size() && errno == 0) return true;
  // Accept integral doubles such as "2.0" (some generators write them).
  double d;
  if (ParseDouble(token, &d) && d == std::floor(d) && std::fabs(d) < 1e9) {
    *value = static_cast<long>(d);
    return true;
  }
  return false;
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

/// The block sizes (negative: a diagonal block) after the header; their orders add up to at
/// most the file's length (docs/file-formats.md, "SDPA limits").
void ReadBlockSizes(Lines* lines, std::string* line, long nblocks, long max_count, long bytes,
                    Problem* problem_out) {
  Problem& problem = *problem_out;
  problem.blocks.resize(nblocks);
  long read = 0, total = 0;
  while (read < nblocks) {
    if (!lines->Next(line)) lines->FailAtEnd(fmt::format("{} block sizes", nblocks));
    for (const std::string& t : Tokens(StripPunctuation(*line))) {
      if (read == nblocks) break;  // the rest of the line is a comment
      long s;
      if (!ParseInt(t, &s) || s == 0) {
        lines->Fail(fmt::format("block size {} (a non-zero integer), found \"{}\"", read + 1, t));
      }
      if (s < -max_count || s > max_count) {
        lines->Fail(fmt::format("block size {} in -{}..{} (the file has {} bytes), found {}", read + 1,
                               max_count, max_count, bytes, t));
      }
      const long order = s < 0 ? -s : s;
      total += order;
      if (total > bytes) {
        lines->Fail(fmt::format("block sizes adding up to at most {} (the file's length in bytes: every row "
                               "needs an entry), found {} by block {}",
                               bytes, total, read + 1));
      }
      problem.blocks[read].type = s < 0 ? BlockType::kDiagonal : BlockType::kSymmetric;
      problem.blocks[read].size = static_cast<int>(order);
      ++read;
    }
  }
}

/// The objective c (it may span lines; text after m numbers is a comment).
void ReadObjective(Lines* lines, std::string* line, long m, Problem* problem_out) {
  Problem& problem = *problem_out;
  problem.c.resize(m);
  long read = 0;
  while (read < m) {
    if (!lines->Next(line)) lines->FailAtEnd(fmt::format("{} objective coefficients", m));
    for (const std::string& t : Tokens(StripPunctuation(*line))) {
      if (read == m) break;
      double v;
      if (!ParseDouble(t, &v)) {
        lines->Fail(fmt::format("objective coefficient c_{} (a finite number), found \"{}\"",
                               read + 1, t));
      }
      problem.c[read++] = v;
    }
  }
}

/// The entry lines "matno blkno i j value" to the end of the file (1-based, below the
/// diagonal transposed, one entry per position).
void ReadEntries(Lines* lines, std::string* line, long m, long nblocks, Problem* problem_out) {
  Problem& problem = *problem_out;
  problem.constraint_matrices.assign(m + 1, {});
  std::map<std::tuple<long, long, long, long>, int> first_line;
  while (lines->Next(line)) {
    const std::vector<std::string> t = Tokens(*line);
    if (t.size() < 5) {
      lines->Fail(fmt::format("an entry \"matno blkno i j value\" (5 fields), found {} fields",
                             t.size()));
    }
    long matno, blkno, i, j;
    double value;
    if (!ParseInt(t[0], &matno) || matno < 0 || matno > m) {
      lines->Fail(fmt::format("matrix number in 0..{}, found \"{}\"", m, t[0]));
    }
    if (!ParseInt(t[1], &blkno) || blkno < 1 || blkno > nblocks) {
      lines->Fail(fmt::format("block number in 1..{}, found \"{}\"", nblocks, t[1]));
    }
    const BlockStructure& s = problem.blocks[blkno - 1];
    if (!ParseInt(t[2], &i) || i < 1 || i > s.size) {
      lines->Fail(fmt::format("row index in 1..{} for block {}, found \"{}\"", s.size, blkno, t[2]));
    }
    if (!ParseInt(t[3], &j) || j < 1 || j > s.size) {
      lines->Fail(
          fmt::format("column index in 1..{} for block {}, found \"{}\"", s.size, blkno, t[3]));
    }
    if (!ParseDouble(t[4], &value)) {
      lines->Fail(fmt::format("a finite entry value, found \"{}\"", t[4]));
    }
    if (s.type == BlockType::kDiagonal && i != j) {
      lines->Fail(fmt::format("i == j in diagonal block {}, found ({}, {})", blkno, i, j));
    }
    if (i > j) std::swap(i, j);
    auto [it, inserted] =
        first_line.emplace(std::make_tuple(matno, blkno, i, j), lines->line_number());
    if (!inserted) {
      lines->Fail(fmt::format("one entry per position, found F_{} block {} ({}, {}) already "
                             "given at line {}",
                             matno, blkno, i, j, it->second));
    }
    problem.constraint_matrices[matno].push_back(
        Entry{static_cast<int>(blkno - 1), static_cast<int>(i - 1), static_cast<int>(j - 1), value});
  }
}

// The rule the header bounds rest on, checked: every row of every block is in some
// entry line (X = sum F_i x_i - F_0 would otherwise have a zero row for every x, and a
// file could pass the bounds only by padding its comments; docs/file-formats.md).
void CheckEveryRowTouched(const Problem& problem, const std::string& name, const Lines& lines) {
  std::vector<std::vector<char>> touched(problem.blocks.size());
  for (size_t b = 0; b < problem.blocks.size(); ++b) touched[b].assign(problem.blocks[b].size, 0);
  for (const std::vector<Entry>& matrix : problem.constraint_matrices) {
    for (const Entry& e : matrix) touched[e.block][e.row] = touched[e.block][e.col] = 1;
  }
  for (size_t b = 0; b < touched.size(); ++b) {
    const auto row = std::find(touched[b].begin(), touched[b].end(), 0);
    if (row != touched[b].end()) {
      throw SdpaFormatError(fmt::format(
          "{}:{}: expected every row of a block in some entry (X would have a zero row), found "
          "block {} row {} in none",
          name, lines.line_number(), b + 1, row - touched[b].begin() + 1));
    }
  }
}

}  // namespace

Problem ParseSdpa(const std::string& text, const std::string& name) {
  Lines lines(text, name);
  std::string line;
  // Comments: only before the first data line.
  for (;;) {
    if (!lines.Next(&line)) lines.FailAtEnd("the number of variables m");
    const size_t first = line.find_first_not_of(" \t");
    if (line[first] == '"' || line[first] == '*') continue;
    break;
  }
  auto leading_int = [&](const std::string& what, long min_value) {
    const std::vector<std::string> tokens = Tokens(StripPunctuation(line));
    long v;
    if (tokens.empty() || !ParseInt(tokens[0], &v) || v < min_value) {
      lines.Fail(fmt::format("{} (an integer >= {}), found \"{}\"", what, min_value,
                             tokens.empty() ? std::string() : tokens[0]));
    }
    return v;
  };
  // Sizes are checked against the file's own length before anything is allocated:
  // every objective coefficient and block size takes at least two bytes (a digit and a
  // separator), and every row of a block must appear in an entry line ("0 1 1 1 1\n",
  // at least 10 bytes, touches at most two rows), so the block sizes add up to at most
  // the file's length (docs/file-formats.md, "SDPA limits").
  const long bytes = static_cast<long>(text.size());
  const long max_count = std::min<long>(std::numeric_limits<int>::max() - 1, (bytes + 1) / 2);
  auto bounded = [&](long v, const std::string& what) {
    if (v > max_count) {
      lines.Fail(fmt::format("{} at most {} (two bytes per number in a file of {} bytes), found {}", what,
                             max_count, bytes, v));
    }
    return v;
  };
  const long m = bounded(leading_int("the number of variables m", 0), "the number of variables m");
  if (!lines.Next(&line)) lines.FailAtEnd("the number of blocks");
  const long nblocks = bounded(leading_int("the number of blocks", 1), "the number of blocks");

  Problem problem;
  ReadBlockSizes(&lines, &line, nblocks, max_count, bytes, &problem);
  ReadObjective(&lines, &line, m, &problem);
  ReadEntries(&lines, &line, m, nblocks, &problem);
  CheckEveryRowTouched(problem, name, lines);
  std::string error;
  if (!problem.IsValid(&error)) {
    throw SdpaFormatError(fmt::format("{}:{}: expected a valid problem: {}", name,
                                      lines.line_number(), error));
  }
  return problem;
}

Problem ReadSdpa(const std::string& path) {
  // io::ReadFile: a missing file, a directory and a file over the size limit (or an
  // endless device such as /dev/zero) are refused before parsing.
  std::string text;
  try {
    text = io::ReadFile(path, io::kDefaultMaxFileBytes, "a readable file");
  } catch (const io::InputError& e) {
    throw SdpaFormatError(fmt::format("{}:0: {}", path, e.detail()));
  }
  return ParseSdpa(text, path);
}

std::string FormatSdpa(const Problem& problem) {
  std::string error;
  if (!problem.IsValid(&error)) throw std::invalid_argument("FormatSdpa: " + error);
  std::string out;
  const int m = problem.num_variables();
  out += fmt::format("{}\n{}\n", m, problem.blocks.size());
  for (size_t b = 0; b < problem.blocks.size(); ++b) {
    const BlockStructure& s = problem.blocks[b];
    out += fmt::format("{}{}", b == 0 ? "" : " ",
                       s.type == BlockType::kDiagonal ? -s.size : s.size);
  }
  out += "\n";
  char buf[64];
  for (int i = 0; i < m; ++i) {
    std::snprintf(buf, sizeof(buf), "%s%.17g", i == 0 ? "" : " ", problem.c[i]);
    out += buf;
  }
  out += "\n";
  for (int k = 0; k <= m; ++k) {
    for (const Entry& e : problem.constraint_matrices[k]) {
      std::snprintf(buf, sizeof(buf), "%.17g", e.value);
      out += fmt::format("{} {} {} {} {}\n", k, e.block + 1, e.row + 1, e.col + 1, buf);
    }
  }
  return out;
}

void WriteSdpa(const Problem& problem, const std::string& path) {
  const std::string text = FormatSdpa(problem);
  io::WriteFileAtomically(path, text);
}

}  // namespace rampart::sdp
