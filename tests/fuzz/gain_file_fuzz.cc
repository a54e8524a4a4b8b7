// Fuzzes the gain-file reader (rampart::model::ReadGainFile, docs/file-formats.md,
// "Gain file") and what every run does next with a file it read: parse the embedded
// scenario (model::EmbeddedScenario) and check the sizes against it (model::CheckFits).
// The LMI recheck is not run: its cost is the design's, not a parser's. Accepted: a gain
// file, or rampart::InputError. Links rampart::model only.
#include "fuzz_support.h"
#include "rampart/model/gain_file.h"
#include "rampart/model/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rampart::fuzz::WriteScratch("gains.json", rampart::fuzz::Text(data, size));
  try {
    const rampart::model::GainFile g = rampart::model::ReadGainFile(path);
    const rampart::model::Scenario scenario = rampart::model::EmbeddedScenario(g, path);
    rampart::model::CheckFits(g, scenario, path, false);
  } catch (const rampart::InputError&) {
  }
  return 0;
}
