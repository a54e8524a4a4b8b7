// Fuzzes the time-series readers of `rampart estimate` and `rampart compare`
// (docs/file-formats.md, "Measurement CSV") against the paper's case study: the first byte
// picks the reader, the rest is the file. 0: measurements (verify::ReadMeasurementCsv,
// with and without the range check); 1: inputs over 3 steps (ReadInputCsvWithUnits);
// 2: a truth (ReadStatesCsv). Accepted: the data, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/replay.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  if (size == 0) return 0;
  const std::string text = rampart::fuzz::Text(data + 1, size - 1);
  const rampart::model::Network& net = scenario.network;
  try {
    switch (data[0] % 3) {
      case 0: {
        const std::string path = rampart::fuzz::WriteScratch("measurements.csv", text);
        rampart::verify::MeasurementReadOptions options;
        options.range_check = (data[0] & 0x80) == 0;
        (void)rampart::verify::ReadMeasurementCsv(path, net, scenario.sensors, options);
        break;
      }
      case 1: {
        const std::string path = rampart::fuzz::WriteScratch("inputs.csv", text);
        (void)rampart::verify::ReadInputCsvWithUnits(path, net, 3, scenario.split_ratio, scenario.xi);
        break;
      }
      default: {
        const std::string path = rampart::fuzz::WriteScratch("states.csv", text);
        (void)rampart::verify::ReadStatesCsv(path, net);
        break;
      }
    }
  } catch (const rampart::InputError&) {
  }
  return 0;
}
