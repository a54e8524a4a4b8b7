// CSV reader for user files and the time-column rules (include/rampart/io/csv.h).
#include "rampart/io/csv.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>
#include <string_view>

#include <fmt/format.h>

#include "rampart/io/file.h"
#include "rampart/io/input_error.h"

namespace rampart::io {
namespace {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (char c : line) {
    if (c == ',') {
      cells.push_back(Trim(cell));
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(Trim(cell));
  return cells;
}

// "# units: a=veh/h, b = % " -> units[a] = "veh/h", units[b] = "%".
void ParseUnits(const std::string& comment, const std::string& source, int line,
                std::map<std::string, std::string>* units) {
  std::string body = Trim(comment.substr(1));
  const std::string key = "units:";
  if (body.compare(0, key.size(), key) != 0) return;
  body = body.substr(key.size());
  for (const std::string& item : Split(body)) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw InputError(source, fmt::format("line {} (units)", line), "'column=unit'",
                       "'" + item + "'");
    (*units)[Trim(item.substr(0, eq))] = Trim(item.substr(eq + 1));
  }
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (size_t c = 0; c < header.size(); ++c)
    if (header[c] == name) return static_cast<int>(c);
  return -1;
}

double CsvTable::Number(int row, int column) const {
  const std::string& s = rows[row][column];
  if (s.empty() || s == "nan" || s == "NaN" || s == "NAN" || s == "NA" || s == "-nan")
    return std::numeric_limits<double>::quiet_NaN();
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE)
    throw InputError(source, fmt::format("line {}, column '{}'", line_numbers[row], header[column]),
                     "a number", "'" + s + "'");
  return v;
}

CsvTable ParseCsvTable(const std::string& text, const std::string& source) {
  CsvTable t;
  t.source = source;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++number;
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) continue;
    if (trimmed[0] == '#') {
      ParseUnits(trimmed, source, number, &t.units);
      continue;
    }
    std::vector<std::string> cells = Split(trimmed);
    if (!have_header) {
      // The names seen so far in a set: a pairwise check is quadratic in the number of
      // columns, and a 64 KiB header holds tens of thousands of names.
      std::set<std::string_view> names;
      for (size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].empty())
          throw InputError(source, fmt::format("line {} (header)", number),
                           fmt::format("a name for column {}", c + 1), "an empty name");
        if (!names.insert(cells[c]).second)
          throw InputError(source, fmt::format("line {} (header)", number),
                           "unique column names", "'" + cells[c] + "' twice");
      }
      t.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != t.header.size())
      throw InputError(source, fmt::format("line {}", number),
                       fmt::format("{} cells (as in the header)", t.header.size()),
                       std::to_string(cells.size()));
    t.rows.push_back(std::move(cells));
    t.line_numbers.push_back(number);
  }
  if (!have_header) throw InputError(source, "header", "a header line", "an empty file");
  return t;
}

CsvTable ReadCsvTable(const std::filesystem::path& path, const std::string& what) {
  return ParseCsvTable(ReadFile(path, kDefaultMaxFileBytes, what), path.string());
}

std::vector<std::int64_t> RowSteps(const CsvTable& t, const TimeColumnRules& rules) {
  const std::string& path = t.source;
  const double T = rules.period_s;
  const int time_col = t.Column("time_s");
  const int step_col = t.Column("step");
  if (rules.required && time_col < 0 && step_col < 0)
    throw InputError(path, "header", "a 'time_s' or 'step' column", "neither");
  if (time_col >= 0 && t.units.count("time_s") && t.units.at("time_s") != "s")
    throw InputError(path, "units of 'time_s'", "s", "'" + t.units.at("time_s") + "'");
  // The largest step a double time stamp can name exactly, and the horizon.
  const double limit = rules.max_step >= 0 ? static_cast<double>(rules.max_step) : 9.0e15;
  std::vector<std::int64_t> steps(t.rows.size());
  std::int64_t previous = -1;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const int row = static_cast<int>(r);
    const std::string line = fmt::format("line {}", t.line_numbers[r]);
    std::int64_t step = static_cast<std::int64_t>(r);
    if (time_col >= 0) {
      const double time = t.Number(row, time_col);
      const double k = time / T;
      const double kr = std::round(k);
      if (!std::isfinite(time) || time < 0.0 || std::fabs(k - kr) > 1e-6 * std::max(1.0, std::fabs(kr)))
        throw InputError(path, line + ", column 'time_s'",
                         fmt::format("a time on the scenario's step grid k T (T = {} s)", T), t.rows[r][time_col]);
      if (kr > limit)
        throw InputError(path, line + ", column 'time_s'",
                         fmt::format("a time within {} ({} steps of {} s, {} s)", rules.horizon_name, limit, T,
                                     limit * T),
                         t.rows[r][time_col] + " s");
      step = static_cast<std::int64_t>(kr);
      if (step_col >= 0) {
        const double s = t.Number(row, step_col);
        if (s != static_cast<double>(step))
          throw InputError(path, line + ", column 'step'", fmt::format("step {} (time_s / T)", step),
                           t.rows[r][step_col]);
      }
    } else if (step_col >= 0) {
      const double s = t.Number(row, step_col);
      if (!(s >= 0.0) || s != std::floor(s))
        throw InputError(path, line + ", column 'step'", "an integer step >= 0", t.rows[r][step_col]);
      if (s > limit)
        throw InputError(path, line + ", column 'step'",
                         fmt::format("a step within {} (at most {})", rules.horizon_name, limit), t.rows[r][step_col]);
      step = static_cast<std::int64_t>(s);
    }
    if (rules.consecutive && step != static_cast<std::int64_t>(r))
      throw InputError(path, line + (time_col >= 0 ? ", column 'time_s'" : ", column 'step'"),
                       fmt::format("step {} at {} s (row {} is step {})", r, static_cast<double>(r) * T, r + 1, r),
                       time_col >= 0 ? t.rows[r][time_col] + " s" : "step " + t.rows[r][step_col]);
    if (step <= previous)
      throw InputError(path, line,
                       fmt::format("a time after the previous row's {} s (rows in increasing time)",
                                   static_cast<double>(previous) * T),
                       fmt::format("{} s", static_cast<double>(step) * T));
    previous = step;
    steps[r] = step;
  }
  return steps;
}

}  // namespace rampart::io
