// Fuzzes the region reader (rampart::design::MakeRegion on a file, docs/file-formats.md,
// "Region file") against the paper's case study, with the nominal step inputs the design
// uses for it (design::MakeDesignContext: step 1 of the profile, the scenario's split
// ratios and xi; the paper's profile has one of each). The reader, design/src/region_file.cc,
// is compiled into the harness (tests/fuzz/CMakeLists.txt), which links rampart::model only.
// Accepted: a region, or rampart::InputError.
#include "fuzz_support.h"
#include "rampart/design/design.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

namespace {

struct RegionFuzzFixture {
  rampart::model::Scenario scenario = rampart::model::DefaultScenario();
  rampart::model::ActmModel model{scenario.network};
  rampart::model::StepInputs inputs = [this] {
    rampart::model::StepInputs u = scenario.BuildInputProfile().At(0);
    u.beta = scenario.split_ratio;
    u.xi = scenario.xi;
    return u;
  }();
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const RegionFuzzFixture fixture;
  const std::string path = rampart::fuzz::WriteScratch("region.json", rampart::fuzz::Text(data, size));
  try {
    const rampart::model::Region r = rampart::design::MakeRegion(path, fixture.model, fixture.inputs);
    (void)r;
  } catch (const rampart::InputError&) {
  }
  return 0;
}
