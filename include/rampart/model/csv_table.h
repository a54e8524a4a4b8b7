// A small reader for the comma-separated files rampart reads from users
// (measurements, inputs, flow-density samples; docs/file-formats.md).
//
// Format: lines starting with '#' are comments; a comment of the form
// "# units: name=unit, name=unit" declares column units (kept in `units`); the
// first other line is the header; every following non-empty line is a row with
// as many cells as the header. Cells are trimmed of blanks and of a trailing '\r'.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rampart::model {

struct CsvTable {
  std::string source;                  ///< the file path, for messages
  std::vector<std::string> header;     ///< column names as written
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line_numbers;       ///< 1-based file line of each row
  std::map<std::string, std::string> units;  ///< from "# units:" comments, column -> unit

  /// Index of a column, or -1.
  int Column(const std::string& name) const;
  /// The cell as a number: empty, "nan", "NaN", "NA" give NaN; anything else that is not a
  /// whole number throws rampart::InputError naming the file, the line and the column.
  double Number(int row, int column) const;
};

/// Reads a CSV file. Throws rampart::InputError when the file cannot be read, has no
/// header, a repeated column name or a row with the wrong number of cells (naming its line).
CsvTable ReadCsvTable(const std::string& path);
/// The same from text; `source` names it in messages.
CsvTable ParseCsvTable(const std::string& text, const std::string& source);

}  // namespace rampart::model
