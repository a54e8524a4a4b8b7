// network.capacity_veh_per_s through the program (docs/model.md, "Capacity per cell"):
// a scenario with a capacity per cell simulates, designs and its gain file passes
// check-gains (the embedded scenario carries the field); an impossible capacity exits 2
// naming the file and the element, with nothing written.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_sandbox.h"
#include "cli/small_scenario.h"

namespace {

using json = nlohmann::json;
using rampart::testing::Contains;
using rampart::testing::ExpectBadInput;
using rampart::testing::ReadText;
using rampart::testing::RunOk;
using rampart::testing::Sandbox;
using rampart::testing::WriteText;

// The small scenario with `capacity` as network.capacity_veh_per_s, written as `name`.
void WriteCapacityScenario(const Sandbox& box, const std::string& name, const json& capacity) {
  json j = json::parse(rampart::testing::kSmallScenario);
  j["network"]["capacity_veh_per_s"] = capacity;
  WriteText(box.dir / name, j.dump(1));
}

}  // namespace

BOOST_AUTO_TEST_SUITE(capacity_cli_test)

// Section 2 (the merge) at 0.5 veh/s, below v_f rho_c = 0.7193: the simulation lets
// no more than that through, the design certifies, check-gains rebuilds the same from the
// gain file's embedded scenario and refuses it once that scenario's capacity is edited.
BOOST_AUTO_TEST_CASE(capacity_scenario_simulates_designs_and_rechecks) {
  Sandbox box;
  WriteCapacityScenario(box, "cap.json", {0.7193, 0.5, 0.7193});
  RunOk(box, "simulate --scenario cap.json --out sim --quiet");
  RunOk(box, "design --scenario cap.json --formulation multiplier --region uncongested --out g.json");
  const json g = json::parse(ReadText(box.dir / "g.json"));
  BOOST_TEST(g["scenario"]["network"]["capacity_veh_per_s"] == json({0.7193, 0.5, 0.7193}));
  RunOk(box, "check-gains g.json");
  json edited = g;
  edited["scenario"]["network"]["capacity_veh_per_s"] = {0.7193, 0.3, 0.7193};
  WriteText(box.dir / "edited.json", edited.dump(1));
  const auto r = box.Run("check-gains edited.json");
  // Section 2's uncongested box ends at C_2 / v_f: derived 0.3 / v_f, stored 0.5 / v_f.
  BOOST_TEST(r.exit_code == 3, "check-gains: exit " << r.exit_code << "\n" << r.out << r.err);
  BOOST_TEST(Contains(r.out + r.err, "MISMATCH: region.upper[2]"), r.out << r.err);
}

BOOST_AUTO_TEST_CASE(impossible_capacity_exits_2_and_writes_nothing) {
  Sandbox box;
  WriteCapacityScenario(box, "zero.json", {0.7193, 0.0, 0.7193});
  WriteCapacityScenario(box, "above.json", {0.7193, 0.72, 0.7193});
  WriteCapacityScenario(box, "count.json", {0.7193, 0.5});
  WriteCapacityScenario(box, "nan.json", {0.7193, "NaN", 0.7193});
  ExpectBadInput(box, "simulate --scenario zero.json --out o", {"zero.json", "network.capacity_veh_per_s[2]"}, 4);
  ExpectBadInput(box, "simulate --scenario above.json --out o",
                 {"above.json", "network.capacity_veh_per_s[2]", "(0, lanes v_f rho_c]"}, 4);
  ExpectBadInput(box, "design --scenario count.json --formulation multiplier --region uncongested --out g.json",
                 {"count.json", "network.capacity_veh_per_s", "an array of 3"}, 4);
  ExpectBadInput(box, "simulate --scenario nan.json --out o", {"nan.json", "network.capacity_veh_per_s[2]"}, 4);
}

BOOST_AUTO_TEST_SUITE_END()
