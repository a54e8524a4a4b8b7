// `rampart design`, `certify` and `check-gains` through the program (RAMPART_CLI): the
// refusal path (infeasible design: exit 3, no gain file; tampered file: exit 3), a
// certified design that check-gains accepts, and bad input (exit 2).
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "../scratch_dir.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int code = -1;
  std::string out;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Run Cli(const std::string& args, const fs::path& dir) {
  const char* cli = std::getenv("RAMPART_CLI");
  BOOST_REQUIRE_MESSAGE(cli != nullptr, "RAMPART_CLI is not set (run through ctest)");
  const fs::path log = dir / "out.txt";
  const std::string cmd = std::string("'") + cli + "' " + args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  Run r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(log);
  return r;
}

/// The external solver when installed (a cross-check of our own), else ours.
std::string Backend() { return std::system("test -x /usr/bin/csdp") == 0 ? " --backend csdp" : ""; }

using rampart::testing::ScratchDir;

}  // namespace

BOOST_AUTO_TEST_SUITE(design_cli_test)

// docs/paper-notes.md section 3: the paper's case study with A = I (13 sensors, 30 states) has no gain.
BOOST_AUTO_TEST_CASE(infeasible_design_writes_no_file_and_exits_3) {
  const ScratchDir scratch("design_cli_infeasible");
  const fs::path& dir = scratch.dir;
  const fs::path gains = dir / "gains.json";
  const Run r = Cli("design --formulation derived --witness-samples 2000 --out '" + gains.string() + "'", dir);
  BOOST_CHECK_MESSAGE(r.code == 3, r.out);
  BOOST_CHECK(!fs::exists(gains));
  BOOST_CHECK_MESSAGE(r.out.find("A = I") != std::string::npos, r.out);
  BOOST_CHECK_MESSAGE(r.out.find("no gain file written") != std::string::npos, r.out);
}

BOOST_AUTO_TEST_CASE(certified_design_checks_and_tampering_fails) {
  const ScratchDir scratch("design_cli_certified");
  const fs::path& dir = scratch.dir;
  const fs::path gains = dir / "gains.json";
  const Run r = Cli("certify --region uncongested" + Backend() + " --out '" + gains.string() + "'", dir);
  BOOST_REQUIRE_MESSAGE(r.code == 0, r.out);
  BOOST_REQUIRE(fs::exists(gains));
  const Run ok = Cli("check-gains '" + gains.string() + "'", dir);
  BOOST_CHECK_MESSAGE(ok.code == 0, ok.out);
  BOOST_CHECK(ok.out.find("certificate HOLDS") != std::string::npos);

  nlohmann::json j = nlohmann::json::parse(Slurp(gains));
  BOOST_CHECK_EQUAL(j["format"], "rampart-gains");
  BOOST_CHECK_EQUAL(j["formulation"], "multiplier");
  BOOST_CHECK_EQUAL(j["L"].size(), 30u);
  BOOST_CHECK_EQUAL(j["L"][0].size(), 13u);
  j["L"][0][0] = j["L"][0][0].get<double>() + 1.0;
  const fs::path tampered = dir / "tampered.json";
  std::ofstream(tampered) << j.dump();
  const Run bad = Cli("check-gains '" + tampered.string() + "'", dir);
  BOOST_CHECK_MESSAGE(bad.code == 3, bad.out);
  // L changed alone no longer matches the stored Y = P L: refused before the LMIs.
  BOOST_CHECK_MESSAGE(bad.out.find("MISMATCH: Y[") != std::string::npos, bad.out);
  BOOST_CHECK(bad.out.find("certificate REFUSED") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(bad_input_exits_2) {
  const ScratchDir scratch("design_cli_bad");
  const fs::path& dir = scratch.dir;
  const Run missing = Cli("check-gains '" + (dir / "nope.json").string() + "'", dir);
  BOOST_CHECK_MESSAGE(missing.code == 2, missing.out);
  std::ofstream(dir / "broken.json") << "{\"format\": \"something else\"}";
  const Run broken = Cli("check-gains '" + (dir / "broken.json").string() + "'", dir);
  BOOST_CHECK_MESSAGE(broken.code == 2, broken.out);
  const Run sensors = Cli("design --sensors s2,s99 --out '" + (dir / "g.json").string() + "'", dir);
  BOOST_CHECK_MESSAGE(sensors.code == 2, sensors.out);
  BOOST_CHECK(sensors.out.find("s99") != std::string::npos);
  BOOST_CHECK(!fs::exists(dir / "g.json"));
}

BOOST_AUTO_TEST_SUITE_END()
