// Fuzzes `rampart sumo convert` (rampart::model::ConvertSumoOutputs): its SUMO XML
// scanner and the bridge.json reader. The input is bridge.json, edgedata.xml and
// detectors.xml separated by lines "@@@"; each part is written into a scratch SUMO
// folder and converted into a scratch output folder. Accepted: a conversion, or
// rampart::InputError.
#include <filesystem>

#include "fuzz_support.h"
#include "rampart/model/input_error.h"
#include "rampart/model/sumo.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  static const fs::path sumo_dir = rampart::fuzz::ScratchDir() / "sumo";
  static const fs::path out_dir = rampart::fuzz::ScratchDir() / "out";
  fs::create_directories(sumo_dir);
  fs::create_directories(out_dir);
  const std::string text = rampart::fuzz::Text(data, size);
  const char* names[] = {"bridge.json", "edgedata.xml", "detectors.xml"};
  std::string parts[3];
  for (size_t part = 0, begin = 0; part < 3; ++part) {
    const size_t end = part < 2 ? text.find("\n@@@\n", begin) : std::string::npos;
    parts[part] = text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (end == std::string::npos) break;
    begin = end + 5;
  }
  for (int part = 0; part < 3; ++part) rampart::fuzz::WriteScratch(std::string("sumo/") + names[part], parts[part]);
  try {
    (void)rampart::model::ConvertSumoOutputs(sumo_dir, out_dir, {});
  } catch (const rampart::InputError&) {
  }
  return 0;
}
