// Fuzzes the CSV readers of the model library (docs/file-formats.md) against the paper's
// case study: the first byte picks the reader, the rest is the file. 0: the table reader
// (rampart::io::ParseCsvTable, every cell as a number) and the time-column rules
// (io::RowSteps, the rules picked by the second byte); 1: an input profile of 3 steps
// (model::ReadInputProfileCsv); 2: flow-density samples (model::ReadFlowDensityCsv).
// Accepted: the data, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/io/csv.h"
#include "rampart/model/calibration.h"
#include "rampart/model/input_error.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  if (size < 2) return 0;
  const std::string text = rampart::fuzz::Text(data + 2, size - 2);
  try {
    switch (data[0] % 3) {
      case 0: {
        const rampart::io::CsvTable t = rampart::io::ParseCsvTable(text, "fuzz.csv");
        for (int r = 0; r < static_cast<int>(t.rows.size()); ++r)
          for (int c = 0; c < static_cast<int>(t.header.size()); ++c) (void)t.Number(r, c);
        rampart::io::TimeColumnRules rules;
        rules.period_s = (data[1] & 1) ? 0.5 : 1.0;
        rules.required = (data[1] & 2) != 0;
        rules.consecutive = (data[1] & 4) != 0;
        rules.max_step = (data[1] & 8) ? 1000 : -1;
        (void)rampart::io::RowSteps(t, rules);
        break;
      }
      case 1: {
        const std::string path = rampart::fuzz::WriteScratch("inputs.csv", text);
        (void)rampart::model::ReadInputProfileCsv(path, scenario.network, 3, scenario.split_ratio, scenario.xi);
        break;
      }
      default: {
        const std::string path = rampart::fuzz::WriteScratch("fd.csv", text);
        (void)rampart::model::ReadFlowDensityCsv(path, 1.0 + (data[1] % 4));
        break;
      }
    }
  } catch (const rampart::InputError&) {
  }
  return 0;
}
