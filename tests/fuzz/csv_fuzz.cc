// Fuzzes the CSV readers against the paper's case study (docs/file-formats.md): the first
// byte picks the reader, the rest is the file. 0: rampart::model::ParseCsvTable and every
// cell as a number; 1: measurement CSV; 2: input CSV (20 steps); 3: states CSV; 4:
// flow-density samples. Accepted: the data, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/model/calibration.h"
#include "rampart/model/csv_table.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/replay.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  if (size == 0) return 0;
  const std::string text = rampart::fuzz::Text(data + 1, size - 1);
  const rampart::model::Network& net = scenario.network;
  try {
    switch (data[0] % 5) {
      case 0: {
        const rampart::model::CsvTable t = rampart::model::ParseCsvTable(text, "fuzz.csv");
        for (int r = 0; r < static_cast<int>(t.rows.size()); ++r)
          for (int c = 0; c < static_cast<int>(t.header.size()); ++c) (void)t.Number(r, c);
        break;
      }
      case 1: {
        const std::string path = rampart::fuzz::WriteScratch("measurements.csv", text);
        (void)rampart::verify::ReadMeasurementCsv(path, net, scenario.sensors, {});
        break;
      }
      case 2: {
        const std::string path = rampart::fuzz::WriteScratch("inputs.csv", text);
        (void)rampart::verify::ReadInputCsvWithUnits(path, net, 20, scenario.split_ratio, scenario.xi);
        break;
      }
      case 3: {
        const std::string path = rampart::fuzz::WriteScratch("states.csv", text);
        (void)rampart::verify::ReadStatesCsv(path, net);
        break;
      }
      default: {
        const std::string path = rampart::fuzz::WriteScratch("fd.csv", text);
        (void)rampart::model::ReadFlowDensityCsv(path);
        break;
      }
    }
  } catch (const rampart::InputError&) {
  }
  return 0;
}
