// `rampart scenario corridor` through the program: the file it writes loads, the paper
// preset is the case study, and bad input exits 2 without leaving a file.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <string>

#include "cli/cli_sandbox.h"
#include "rampart/model/scenario.h"

namespace fs = std::filesystem;

namespace {
using rampart::testing::Contains;
using rampart::testing::Sandbox;
}  // namespace

BOOST_AUTO_TEST_SUITE(scenario_cli_test)

BOOST_AUTO_TEST_CASE(corridor_file_loads_and_simulates) {
  Sandbox box;
  const auto r = RunOk(box, "scenario corridor --sections 100 --ramp-every 3 --sensor-every 4 --out c.json");
  BOOST_TEST(Contains(r.out, "n = 166 states"), r.out);
  const rampart::model::Scenario s = rampart::model::LoadScenario((box.dir / "c.json").string());
  BOOST_TEST(s.network.NumStates() == 166);
  BOOST_TEST(s.sensors.NumSensors() == 91);
  const auto sim = box.Run("simulate --scenario c.json --steps 20 --out sim --quiet");
  BOOST_TEST(sim.exit_code == 0, sim.err);
}

BOOST_AUTO_TEST_CASE(paper_preset) {
  Sandbox box;
  const auto r = RunOk(box, "scenario corridor --preset paper --out p.json");
  const rampart::model::Scenario s = rampart::model::LoadScenario((box.dir / "p.json").string());
  const rampart::model::Scenario d = rampart::model::DefaultScenario();
  BOOST_TEST(s.sensors.NumSensors() == d.sensors.NumSensors());
  BOOST_TEST(s.network.NumStates() == d.network.NumStates());
  const auto bad = box.Run("scenario corridor --preset paper --sections 20 --out q.json");
  BOOST_TEST(bad.exit_code == 2);
  BOOST_TEST(Contains(bad.err, "--sections"), bad.err);
  BOOST_TEST(!fs::exists(box.dir / "q.json"));
}

BOOST_AUTO_TEST_CASE(bad_input_writes_nothing) {
  Sandbox box;
  for (const std::string args : {"--sections 0", "--sections 10 --lane-drop 4",
                                 "--sections 10 --ramp-sensors some", "--preset motorway"}) {
    const auto r = box.Run("scenario corridor " + args + " --out c.json");
    BOOST_TEST(r.exit_code == 2, args << ": exit " << r.exit_code << " " << r.err);
    BOOST_TEST(!fs::exists(box.dir / "c.json"), args);
  }
  BOOST_TEST(box.Entries() == 0);
}

BOOST_AUTO_TEST_SUITE_END()
