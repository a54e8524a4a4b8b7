// Fuzzes the gain-file reader (rampart::design::ReadGainFile, docs/file-formats.md,
// "Gain file"). Accepted: a gain file, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = rampart::fuzz::WriteScratch("gains.json", rampart::fuzz::Text(data, size));
  try {
    const rampart::design::GainFile g = rampart::design::ReadGainFile(path);
    (void)g;
  } catch (const rampart::InputError&) {
  }
  return 0;
}
