// Fuzzes the scenario reader (rampart::model::ParseScenario, docs/file-formats.md,
// "Scenario file"). Accepted: a scenario, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const rampart::model::Scenario s =
        rampart::model::ParseScenario(rampart::fuzz::Text(data, size), "fuzz.json", rampart::fuzz::ScratchDir());
    (void)s;
  } catch (const rampart::InputError&) {
  }
  return 0;
}
