// Fuzzes the region reader (rampart::design::MakeRegion on a file, docs/file-formats.md,
// "Region file") against the paper's case study. Accepted: a region, or
// rampart::InputError.
#include "fuzz_support.h"
#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

namespace {

struct Fixture {
  rampart::design::DesignContext context = rampart::design::MakeDesignContext(rampart::model::DefaultScenario());
  rampart::model::ActmModel model{context.scenario.network};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Fixture fixture;
  const std::string path = rampart::fuzz::WriteScratch("region.json", rampart::fuzz::Text(data, size));
  try {
    const rampart::model::Region r = rampart::design::MakeRegion(path, fixture.model, fixture.context.inputs);
    (void)r;
  } catch (const rampart::InputError&) {
  }
  return 0;
}
