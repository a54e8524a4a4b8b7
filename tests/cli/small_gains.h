// A small certified gain file for CLI tests: the 3-section scenario small.json and
// `rampart design --formulation multiplier --region uncongested --out gains.json` on it,
// plus edited copies of that file (tampering, bad values).
#pragma once

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_sandbox.h"
#include "cli/small_scenario.h"

namespace rampart::testing {

inline void WriteSmallScenario(const Sandbox& box, const std::string& name = "small.json") {
  WriteText(box.dir / name, kSmallScenario);
}

/// small.json and its certified gain file gains.json in the sandbox.
inline void MakeGains(const Sandbox& box) {
  WriteSmallScenario(box);
  const CliResult r =
      box.Run("design --scenario small.json --formulation multiplier --region uncongested --out gains.json");
  BOOST_TEST_REQUIRE(r.exit_code == 0, "design: exit " << r.exit_code << "\n" << r.out << r.err);
  BOOST_TEST_REQUIRE(box.Exists("gains.json"));
}

/// gains.json after `edit`, written as `name`.
template <class Edit>
void WriteEditedGains(const Sandbox& box, const std::string& name, Edit edit) {
  nlohmann::json g = nlohmann::json::parse(ReadText(box.dir / "gains.json"));
  edit(g);
  WriteText(box.dir / name, g.dump(1));
}

}  // namespace rampart::testing
