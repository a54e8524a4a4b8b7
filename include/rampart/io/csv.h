// The reader for every comma-separated file rampart reads from users (measurements,
// inputs, truth, flow-density samples; docs/file-formats.md), and the one set of
// time-column rules every time series follows.
//
// Format: lines starting with '#' are comments; a comment of the form
// "# units: name=unit, name=unit" declares column units (kept in `units`); the
// first other line is the header; every following non-empty line is a row with
// as many cells as the header. Cells are trimmed of blanks and of a trailing '\r'.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace rampart::io {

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

/// Reads a CSV file (ReadFile: size limit). Throws rampart::InputError when the file cannot
/// be read, has no header, a repeated column name or a row with the wrong number of cells
/// (naming its line).
CsvTable ReadCsvTable(const std::filesystem::path& path, const std::string& what = "a readable CSV file");
/// The same from text; `source` names it in messages.
CsvTable ParseCsvTable(const std::string& text, const std::string& source);

/// The time columns of a time series (docs/file-formats.md "Time columns"): `time_s`
/// (seconds, on the grid k T; a `# units:` entry for it must be `s`) and `step` (an
/// integer k >= 0). With both, `step` = `time_s` / T on every row.
struct TimeColumnRules {
  double period_s = 1.0;           ///< T, the scenario's time step [s]
  bool required = false;           ///< a `time_s` or `step` column must be present
  bool consecutive = false;        ///< row r must be step r (one row per step from 0)
  std::int64_t max_step = -1;      ///< the largest step accepted (the horizon); -1: none
  std::string horizon_name = "the horizon";  ///< names `max_step` in messages
};

/// The step of every row: from the time columns, or the row index when there are none
/// (and they are not required). Steps are strictly increasing. Checked before any
/// caller allocates per-step storage, so a far-off time stamp is refused here.
/// Throws rampart::InputError naming the file, the line and the column.
std::vector<std::int64_t> RowSteps(const CsvTable& table, const TimeColumnRules& rules);

}  // namespace rampart::io
