// CSV reader for user files (include/rampart/model/csv_table.h).
#include "rampart/model/csv_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "rampart/model/input_error.h"

namespace rampart::model {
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
      for (size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].empty())
          throw InputError(source, fmt::format("line {} (header)", number),
                           fmt::format("a name for column {}", c + 1), "an empty name");
        for (size_t d = 0; d < c; ++d)
          if (cells[d] == cells[c])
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

CsvTable ReadCsvTable(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "a readable file", "cannot open it");
  std::ostringstream s;
  s << in.rdbuf();
  return ParseCsvTable(s.str(), path);
}

}  // namespace rampart::model
