// Fuzzes the gain-file reader (rampart::design::ReadGainFile, docs/file-formats.md,
// "Gain file") and what every run does next with a file it read: parse the embedded
// scenario (design::EmbeddedScenario) and check the sizes against it
// (design::CheckFits). The LMI recheck is not run: its cost is the design's, not a
// parser's. Accepted: a gain file, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/gain_loader.h"
#include "rampart/model/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rampart::fuzz::WriteScratch("gains.json", rampart::fuzz::Text(data, size));
  try {
    const rampart::design::GainFile g = rampart::design::ReadGainFile(path);
    const rampart::model::Scenario scenario = rampart::design::EmbeddedScenario(g, path);
    rampart::design::CheckFits(g, scenario, path, false);
  } catch (const rampart::InputError&) {
  }
  return 0;
}
